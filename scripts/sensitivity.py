#!/usr/bin/env python3
"""The sensitivity study of docs/reproduction.md: footprint (speed, swath)
and the S2 triangle's length for the high-uncertainty studies, and the S2
length and start for the low-uncertainty study. Standard library only.

Usage: python3 scripts/sensitivity.py {hu|lu} [COOP_BINARY]
(default binary: target/release/coop; build it with
`cargo build --release -p coop-cli`).
"""
import json
import statistics as st
import subprocess
import sys

COOP = sys.argv[2] if len(sys.argv) > 2 else "target/release/coop"


def sweep(scenario, sets, seeds, metric):
    args = [COOP, "sweep", scenario, "--seeds", seeds, "--json"]
    for s in sets:
        args += ["--set", s]
    out = json.loads(subprocess.run(args, capture_output=True, check=True, text=True).stdout)
    by = {}
    for r in out["rows"]:
        by.setdefault(r["variant"], {})[r["seed"]] = r[metric]
    return by


def report(label, by, lower_is_better):
    names = list(by)
    seeds = list(by[names[0]])
    ok = sum(
        all((a < b) if lower_is_better else (a > b) for a, b in zip(v, v[1:]))
        for v in ([by[n][s] for n in names] for s in seeds)
    )
    cells = " / ".join(f"{st.mean(by[n].values()):.1f} ± {st.stdev(by[n].values()):.1f}" for n in names)
    print(f"| {label} | {cells} | {ok}/{len(seeds)} |", flush=True)


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "hu"
    if mode == "hu":
        for n in (2, 5):
            scenario = f"scenarios/high_uncertainty_{n}.toml"
            print(f"\n{scenario}: uncertainty % after 2000 steps, cooperative / standard / random, 20 seeds")
            print("| speed, swath, S2 length | coop / standard / random | seeds in order |\n|---|---|---|")
            for v, w in [(2, 8), (4, 4), (2, 6), (1, 12), (2, 4)]:
                for length in (10, 20, 30, 45):
                    sets = [f"vehicles.speed={v}", f"vehicles.swath={w}", f"planner.ahead_length={length}"]
                    report(f"{v}, {w}, {length}", sweep(scenario, sets, "0..20", "uncertainty_pct"), True)
    else:
        scenario = "scenarios/low_uncertainty.toml"
        corner = "vehicles.start=[[10,10,45],[15,10,45],[20,10,45],[10,15,45],[10,20,45]]"
        print(f"\n{scenario}: target gain % after 200 steps, cooperative / weak / non-cooperative, 30 seeds")
        print("| S2 length, start | coop / weak / non | seeds in order |\n|---|---|---|")
        for length in (20, 30, 45, 60, 80):
            for start, extra in (("bottom middle", []), ("lower-left corner", [corner])):
                sets = [f"planner.ahead_length={length}"] + extra
                report(f"{length}, {start}", sweep(scenario, sets, "0..30", "target_gain_pct"), False)


if __name__ == "__main__":
    main()
