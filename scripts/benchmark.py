"""The benchmark: which search strategy wins where, and how far each is from
the best possible (the coverage bound, `coop bound`).

For each setting (the chapter's studies and a few harder ones) every
strategy flies the same seeds; the table gives each one's mean and
standard deviation, its paired wins against the best published pattern
(the best of zamboni, lawnmower and the zamboni re-dividing after losses on that setting), its gap to the
bound, and its cost per vehicle-step (one thread). One figure per
setting. docs/benchmark.md holds the output of a run.

    python scripts/benchmark.py [--seeds 20] [--only fig_1_9,lossy] [--figures docs/figures]
        [--rollouts rollout_zamboni,rollout_planner --rollout-seeds 5] [--json FILE]
        [--merge EARLIER.json ...]

Needs the coop wheel (and matplotlib for the figures); `coop bound` is
run through the `coop` command (COOP_BIN, else `coop` on PATH, else
target/release/coop).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import time
from pathlib import Path

import coop

ROOT = Path(__file__).resolve().parents[1]

# name: (scenario, overrides, steps or None, metric, lower is better, seeds or None)
SETTINGS = {
    "fig_1_9": ("high_uncertainty_2.toml", {}, None, "uncertainty_pct", True, None),
    "fig_1_10": ("high_uncertainty_5.toml", {}, None, "uncertainty_pct", True, None),
    "fig_1_11": ("low_uncertainty.toml", {}, None, "target_gain_pct", False, 300),
    "robustness": ("robustness.toml", {}, None, "uncertainty_pct", True, None),
    "lossy": ("high_uncertainty_5.toml", {"comms.loss": 0.3, "comms.delay": 3}, None, "uncertainty_pct", True, None),
    "large_team": ("large_team.toml", {}, None, "uncertainty_pct", True, 3),
}

PATTERNS = ("zamboni", "lawnmower", "zamboni_redivide")

# Multiagent rollout (`strategy = "rollout"`), each over its base. A horizon
# to the run's end costs O(steps^2) a run, so these fly fewer seeds
# (--rollout-seeds, the first ones of the others'), their wins paired on
# those seeds and their cost the process's CPU time.
ROLLOUTS = {
    "rollout_zamboni": '{ base = "zamboni", knowledge = "team" }',
    "rollout_zamboni_own": '{ base = "zamboni", knowledge = "own" }',
    "rollout_planner": '{ base = "planner", knowledge = "team" }',
    "rollout_planner_own": '{ base = "planner", knowledge = "own" }',
    "rollout_coverage": '{ base = "coverage", knowledge = "team" }',
    "rollout_coverage_own": '{ base = "coverage", knowledge = "own" }',
}


def strategies(text: str) -> dict:
    """The benchmark's variants, each a TOML table: every strategy with the
    scenario's planner weights, the planner without C1 (w3 = 0, w1 and w2
    rescaled to sum to 1), and the zamboni re-dividing after losses."""
    m = re.search(r"^weights\s*=\s*\[([^\]]*)\]", text, re.M)
    w1, w2, _ = (float(x) for x in m.group(1).split(",")) if m else (0.3125, 0.375, 0.3125)
    plain = {v: f'[variants.{v}]\nstrategy = "{v}"\n' for v in ("random", "greedy", "lawnmower", "zamboni", "coverage", "planner")}
    plain["planner_no_c1"] = f'[variants.planner_no_c1]\nstrategy = "planner"\nweights = [{w1 / (w1 + w2)!r}, {w2 / (w1 + w2)!r}, 0.0]\n'
    # The fair pattern: its survivors re-divide the region after a loss
    # (the same as the zamboni where no vehicle is lost).
    plain["zamboni_redivide"] = '[variants.zamboni_redivide]\nstrategy = "zamboni"\nredivide = true\n'
    return plain


def without_variants(text: str) -> str:
    """The scenario text less its `[variants.*]` tables (and the scenario-
    level planner weights' per-variant overrides with them)."""
    out, skip = [], False
    for line in text.splitlines():
        if line.startswith("["):
            skip = line.startswith("[variants.")
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"


def coop_bin() -> str:
    for c in (os.environ.get("COOP_BIN"), shutil.which("coop"), str(ROOT / "target/release/coop")):
        if c and Path(c).exists():
            return c
    raise SystemExit("coop bound needs the coop command: set COOP_BIN, or build it (cargo build --release -p coop-cli)")


def bound(path: Path, overrides: dict, steps: int) -> dict:
    args = [coop_bin(), "bound", str(path), "--steps", str(steps), "--json"]
    for k, v in overrides.items():
        args += ["--set", f"{k}={json.dumps(v)}"]
    return json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)


def run_setting(name: str, seeds: int, rollouts: list, rollout_seeds: int) -> dict:
    file, overrides, steps, metric, lower, n = SETTINGS[name]
    seeds = n or seeds
    path = ROOT / "scenarios" / file
    base, tables = without_variants(path.read_text()), strategies(path.read_text())
    scenario = coop.load(base + "\n" + "".join(tables.values()), overrides=overrides or None)
    vehicles = int(scenario.get("vehicles.count"))
    steps = steps or scenario.steps
    rows = list(coop.sweep(scenario, range(seeds), steps=steps))
    values: dict = {}
    for r in rows:
        values.setdefault(r["variant"], {})[r["seed"]] = r[metric]
    b = bound(path, overrides, steps)
    best_pattern = min(PATTERNS, key=lambda p: statistics.mean(values[p].values()) * (1 if lower else -1))
    # Cost: each strategy alone on one thread, two seeds.
    cost = {}
    for v in values:
        alone = coop.load(base + "\n" + tables[v], overrides=overrides or None)
        t = time.perf_counter()
        coop.sweep(alone, range(2), steps=steps, threads=1)
        cost[v] = (time.perf_counter() - t) / (2 * steps * vehicles)
    # The rollouts: fewer seeds, timed by the CPU time of the process.
    rollout_n = {}
    for v in rollouts:
        k = min(rollout_seeds, seeds)
        table_ = f'[variants.{v}]\nstrategy = "rollout"\nrollout = {ROLLOUTS[v]}\n'
        tables[v] = table_
        alone = coop.load(base + "\n" + table_, overrides=overrides or None)
        t = time.process_time()
        for r in coop.sweep(alone, range(k), steps=steps):
            values.setdefault(v, {})[r["seed"]] = r[metric]
        cost[v] = (time.process_time() - t) / (k * steps * vehicles)
        rollout_n[v] = k
    out = {"setting": name, "scenario": file, "overrides": overrides, "steps": steps, "seeds": seeds, "metric": metric, "lower_is_better": lower, "bound": b.get(metric), "best_pattern": best_pattern, "strategies": {}}
    for v, by_seed in values.items():
        k = rollout_n.get(v, seeds)
        xs = [by_seed[s] for s in range(k)]
        ref = [values[best_pattern][s] for s in range(k)]
        wins = sum((x < y) if lower else (x > y) for x, y in zip(xs, ref))
        mean = statistics.mean(xs)
        out["strategies"][v] = {
            "mean": mean,
            "sd": statistics.stdev(xs) if len(xs) > 1 else 0.0,
            "wins_vs_best_pattern": wins,
            "gap_to_bound": (mean - out["bound"]) if lower else (out["bound"] - mean),
            "us_per_vehicle_step": 1e6 * cost[v],
            "seeds": k,
        }
    return out


def table(r: dict) -> str:
    lines = [
        f"**{r['setting']}**: `{r['scenario']}`{' with ' + ', '.join(f'`{k} = {v}`' for k, v in r['overrides'].items()) if r['overrides'] else ''}, "
        f"{r['steps']} steps, {r['seeds']} seeds, `{r['metric']}` ({'lower' if r['lower_is_better'] else 'higher'} is better); "
        f"bound {r['bound']:.2f}; best pattern `{r['best_pattern']}`.",
        "",
        f"| strategy | {r['metric']} (mean ± sd) | wins vs {r['best_pattern']} | gap to the bound | µs per vehicle-step |",
        "|---|---|---|---|---|",
    ]
    order = sorted(r["strategies"], key=lambda v: r["strategies"][v]["mean"] * (1 if r["lower_is_better"] else -1))
    for v in order:
        s = r["strategies"][v]
        k = s.get("seeds", r["seeds"])
        mark = " (earlier run)" if s.get("carried") else ""
        lines.append(f"| {v}{mark} | {s['mean']:.2f} ± {s['sd']:.2f} | {s['wins_vs_best_pattern']} of {k} | {s['gap_to_bound']:.2f} | {s['us_per_vehicle_step']:.2f} |")
    return "\n".join(lines)


def figure(r: dict, folder: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = sorted(r["strategies"], key=lambda v: r["strategies"][v]["mean"] * (1 if r["lower_is_better"] else -1))
    # One bar a strategy, the best at the top; rollouts (fewer seeds) darker.
    fig, ax = plt.subplots(figsize=(6.4, 0.32 * len(names) + 1.2))
    ys = list(range(len(names)))[::-1]
    colours = ["#44679a" if v.startswith("rollout") else "#7a9cc6" for v in names]
    ax.barh(ys, [r["strategies"][v]["mean"] for v in names], xerr=[r["strategies"][v]["sd"] for v in names], color=colours)
    ax.set_yticks(ys, names, fontsize=8)
    ax.axvline(r["bound"], color="black", linestyle="--", label="coverage bound")
    ax.set_xlabel(r["metric"])
    ax.set_title(f"{r['setting']}: {r['scenario']}, {r['steps']} steps", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    folder.mkdir(parents=True, exist_ok=True)
    fig.savefig(folder / f"benchmark_{r['setting']}.png", dpi=110)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--only", default=None, help="comma-separated settings: " + ", ".join(SETTINGS))
    p.add_argument("--figures", default="docs/figures")
    p.add_argument("--json", default=None)
    p.add_argument("--rollouts", default="", help="comma-separated rollout rows: " + ", ".join(ROLLOUTS) + " (none by default)")
    p.add_argument("--rollout-seeds", type=int, default=5)
    p.add_argument(
        "--merge",
        nargs="*",
        default=[],
        help="earlier --json outputs: their rows this run does not fly (earlier rollouts) are added to its tables, marked",
    )
    a = p.parse_args()
    earlier: dict = {}
    for f in a.merge:
        for r in json.loads(Path(f).read_text()):
            earlier.setdefault(r["setting"], {}).update(r["strategies"])
    rollouts = [x for x in a.rollouts.split(",") if x]
    names = a.only.split(",") if a.only else list(SETTINGS)
    results = []
    for n in names:
        t = time.perf_counter()
        r = run_setting(n, a.seeds, rollouts, a.rollout_seeds)
        for v, row in earlier.get(n, {}).items():
            if v not in r["strategies"]:
                r["strategies"][v] = dict(row, carried=True)
        results.append(r)
        print(table(r))
        print(f"\n({time.perf_counter() - t:.0f} s)\n", flush=True)
        if a.figures:
            figure(r, ROOT / a.figures)
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
