#!/usr/bin/env python3
"""The tables of docs/reproduction.md that compare the cooperative planner
with the standard patterns, restated on the published zamboni pattern:

  hu      Figs. 1.9 and 1.10 over 30 seeds with both standard patterns
          (zamboni, and the lawnmower added with --set), order counts
  starts  each strategy's sensitivity to the start positions (20 seeds)
  lu      Fig. 1.11 over 300 seeds: means, the three-way and pairwise
          order counts, and the histogram docs/figures/fig_1_11_hist.png
          (needs matplotlib; the tables do not)
  common  one S2 length for both studies (20, 30 and 45)

Usage: python3 scripts/baseline_study.py {hu|starts|lu|common|all} [COOP_BINARY]
(default binary: target/release/coop; build it with
`cargo build --release -p coop-cli`). Prints Markdown tables.
"""
import json
import statistics as st
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import sensitivity  # noqa: E402  (its sweep runs the binary)
COOP = sys.argv[2] if len(sys.argv) > 2 else str(ROOT / "target/release/coop")
LAWNMOWER = 'variants.lawnmower.strategy="lawnmower"'


def sweep(scenario, sets, seeds, metric):
    sensitivity.COOP = COOP
    return sensitivity.sweep(str(ROOT / "scenarios" / scenario), sets, seeds, metric)


def cell(xs):
    xs = list(xs)
    return f"{st.mean(xs):.2f} ± {st.stdev(xs):.2f}"


def in_order(by, names, lower_is_better):
    seeds = list(by[names[0]])
    better = (lambda a, b: a < b) if lower_is_better else (lambda a, b: a > b)
    return sum(all(better(by[a][s], by[b][s]) for a, b in zip(names, names[1:])) for s in seeds), len(seeds)


def hu():
    for n, fig in ((2, "1.9"), (5, "1.10")):
        scenario = f"high_uncertainty_{n}.toml"
        by = sweep(scenario, [LAWNMOWER], "0..30", "uncertainty_pct")
        print(f"\nFig. {fig} ({scenario}), uncertainty % after 2000 steps, 30 seeds\n")
        print("| cooperative | standard (zamboni) | lawnmower | random |\n|---|---|---|---|")
        print("| " + " | ".join(cell(by[v].values()) for v in ("cooperative", "standard", "lawnmower", "random")) + " |")
        print()
        for names in (
            ("cooperative", "standard", "random"),
            ("cooperative", "standard"),
            ("standard", "random"),
            ("cooperative", "lawnmower"),
            ("standard", "lawnmower"),
        ):
            ok, total = in_order(by, names, True)
            print(f"- {' < '.join(names)}: {ok} of {total} seeds")


def starts():
    # Start layouts (x, y, heading in degrees), for n vehicles.
    layouts = {
        "shipped (lower-left / bottom edge)": None,
        "bottom edge, evenly spread, heading north": lambda n: [
            (200 * (i + 0.5) / n, 15, 90) for i in range(n)
        ],
        "left edge, heading east": lambda n: [(15, 200 * (i + 0.5) / n, 0) for i in range(n)],
        "lower-left corner, heading north-east": lambda n: [
            (15 + 4 * i, 15 + 4 * i, 45) for i in range(n)
        ],
        "region centre, headings spread": lambda n: [
            (100, 100, 360 * i / n) for i in range(n)
        ],
    }
    for n, fig in ((2, "1.9"), (5, "1.10")):
        scenario = f"high_uncertainty_{n}.toml"
        print(f"\nFig. {fig} ({scenario}), uncertainty % after 2000 steps by start layout, 20 seeds\n")
        print("| start | cooperative | standard (zamboni) | lawnmower | random |\n|---|---|---|---|---|")
        for label, layout in layouts.items():
            sets = [LAWNMOWER]
            if layout is not None:
                sets.append("vehicles.start=" + json.dumps([list(p) for p in layout(n)]))
            by = sweep(scenario, sets, "0..20", "uncertainty_pct")
            cells = " | ".join(cell(by[v].values()) for v in ("cooperative", "standard", "lawnmower", "random"))
            print(f"| {label} | {cells} |", flush=True)


LU = ("cooperative", "weakly_cooperative", "non_cooperative")


def lu():
    by = sweep("low_uncertainty.toml", [], "0..300", "target_gain_pct")
    print("\nFig. 1.11 (low_uncertainty.toml), target gain % after 200 steps, 300 seeds\n")
    print("| cooperative | weakly cooperative | non-cooperative |\n|---|---|---|")
    print("| " + " | ".join(cell(by[v].values()) for v in LU) + " |")
    print()
    for names in (LU, LU[:2], LU[1:], (LU[0], LU[2])):
        ok, total = in_order(by, names, False)
        print(f"- {' > '.join(names)}: {ok} of {total} seeds")
    low = {v: sum(x < 40 for x in by[v].values()) for v in LU}
    print(f"- runs ending under 40 % (one target's share is about 33 %): {low}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(matplotlib not installed: no histogram)", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(7, 4))
    bins = [20 + 2.5 * i for i in range(33)]
    for v in LU:
        xs = list(by[v].values())
        ax.hist(xs, bins=bins, histtype="step", linewidth=1.6, label=f"{v} (mean {st.mean(xs):.1f})")
    ax.set_xlabel("target search gain after 200 steps (%)")
    ax.set_ylabel("seeds")
    ax.set_title("Fig. 1.11 over 300 seeds (low_uncertainty, seeds 0-299)")
    ax.legend()
    fig.tight_layout()
    out = ROOT / "docs/figures/fig_1_11_hist.png"
    fig.savefig(out, dpi=110)
    print(f"\nwrote {out.relative_to(ROOT)}", file=sys.stderr)


def common():
    print("\nOne S2 length for both studies: cooperative / standard (zamboni) / random uncertainty %,")
    print("and cooperative / weak / non-cooperative target gain %; 30 seeds\n")
    print("| S2 length | Fig. 1.9 | Fig. 1.10 | Fig. 1.11 |\n|---|---|---|---|")
    for length in (20, 30, 45):
        sets = [f"planner.ahead_length={length}"]
        cols = []
        for scenario, names, metric in (
            ("high_uncertainty_2.toml", ("cooperative", "standard", "random"), "uncertainty_pct"),
            ("high_uncertainty_5.toml", ("cooperative", "standard", "random"), "uncertainty_pct"),
            ("low_uncertainty.toml", LU, "target_gain_pct"),
        ):
            by = sweep(scenario, sets, "0..30", metric)
            cols.append(" / ".join(f"{st.mean(by[v].values()):.1f}" for v in names))
        print(f"| {length} | " + " | ".join(cols) + " |", flush=True)


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "all"
    steps = {"hu": hu, "starts": starts, "lu": lu, "common": common}
    if mode == "all":
        for f in steps.values():
            f()
    elif mode in steps:
        steps[mode]()
    else:
        print(__doc__, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
