"""The search-and-rescue study of docs/framework.md ("A shipped study"):
scenarios/sar_drift.toml's strategies over 20 seeds, with and without the
drift prediction (`targets.predict`), and optionally a multiagent rollout
over map-aware coverage on fewer seeds (`--rollout-seeds`). Prints the
table and writes docs/figures/sar_drift.png.

    python scripts/sar_study.py [--seeds 20] [--rollout-seeds 0]
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import coop

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "sar_drift.toml"
METRICS = ("targets_detected", "first_detection_step", "target_gain_pct", "targets_engaged", "recharges")


def rows(seeds, predict: bool, extra: dict | None = None) -> dict:
    over = {"targets.predict": predict, **(extra or {})}
    out: dict = {}
    for r in coop.sweep(coop.load(str(SCENARIO), over), seeds):
        out.setdefault(r["variant"], []).append(r)
    return out


def summary(rs: list) -> dict:
    s = {}
    for m in METRICS:
        xs = [r[m] for r in rs if r[m] is not None]
        s[m] = (statistics.mean(xs), len(xs)) if xs else (float("nan"), 0)
    return s


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--rollout-seeds", type=int, default=0)
    p.add_argument("--figure", default="docs/figures/sar_drift.png")
    a = p.parse_args()
    seeds = range(a.seeds)
    table = {}
    for predict in (False, True):
        for v, rs in rows(seeds, predict).items():
            table.setdefault(v, {})[predict] = (summary(rs), len(rs))
        if a.rollout_seeds:
            extra = {
                "variants.rollout_coverage.strategy": "rollout",
                "variants.rollout_coverage.rollout": {"base": "coverage", "knowledge": "team"},
            }
            got = rows(range(a.rollout_seeds), predict, extra)
            table.setdefault("rollout_coverage", {})[predict] = (summary(got["rollout_coverage"]), a.rollout_seeds)
    print("| variant | seeds | targets found (of 3), without / with prediction | first detection step | target gain, % | targets engaged | recharges |")
    print("|---|---|---|---|---|---|---|")
    for v, by in table.items():
        (s0, n), (s1, _) = by[False], by[True]
        def pair(m, f="{:.2f}"):
            a_, b_ = s0[m], s1[m]
            extra = "" if a_[1] == n and b_[1] == n else f" (found on {a_[1]} / {b_[1]} seeds)"
            return f"{f.format(a_[0])} / {f.format(b_[0])}{extra}"
        print(
            f"| {v} | {n} | {pair('targets_detected')} | {pair('first_detection_step', '{:.0f}')} | "
            f"{pair('target_gain_pct', '{:.1f}')} | {pair('targets_engaged')} | {pair('recharges', '{:.1f}')} |"
        )
    if a.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = list(table)
        fig, (area_ax, ax) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [1, 1.4]})
        # Seed 0 of map-aware coverage with prediction: its paths over the
        # final target-prior map, the coast and the rig's zone.
        import coop.plot as cp

        r = coop.run(coop.load(str(SCENARIO), {"targets.predict": True}))
        cp.trajectories(r, "coverage", ax=area_ax, title="coverage, seed 0: paths, coast and no-fly zone")
        area_ax.title.set_fontsize(8)
        w = 0.38
        for k, (predict, colour) in enumerate([(False, "#c6a27a"), (True, "#7a9cc6")]):
            ax.bar([i + (k - 0.5) * w for i in range(len(names))], [table[v][predict][0]["targets_detected"][0] for v in names], w, color=colour, label="predicted" if predict else "searched where last seen")
        ax.set_xticks(range(len(names)), names)
        ax.set_ylabel("targets found (of 3)")
        ax.set_title("sar_drift.toml: people found in 30 minutes")
        ax.legend(fontsize=7)
        fig.tight_layout()
        out = ROOT / a.figure
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
