#!/usr/bin/env python3
"""Regenerates the figures of docs/reproduction.md from runs of the
repository's scenarios, at each scenario's own seed and step count:

  docs/figures/fig_1_9.png     high_uncertainty_2: paths over the a priori map
                               (first 500 steps) and uncertainty against time
  docs/figures/fig_1_10.png    high_uncertainty_5: the same, first 200 steps
  docs/figures/fig_1_11.png    low_uncertainty: paths over the target prior
                               (100, 100 and 200 steps, as the chapter shows)
                               and target search gain against time
  docs/figures/zamboni.png     high_uncertainty_5, standard variant: one
                               vehicle's first 500 steps of the zamboni
                               pattern over its lane centre lines
  docs/figures/fig_1_13.png    swarm_async: (a) snapshots, (b) inter-member
                               distances
  docs/figures/swarm_formation.png   swarm_formation: the mobile V formation
  docs/figures/search_engage.png     search_engage: the E1 variants with and
                               without EC1, paths, targets and engagements
  docs/figures/robustness.png        robustness: uncertainty against time,
                               mean of 20 seeds, with and without the losses
                               and the blackout

Needs the Python package with its plot extra:

  pip install "./crates/coop-py[plot]"
  python scripts/figures.py            # from the repository root
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import coop
import coop.plot as cp

ROOT = Path(__file__).resolve().parents[1]


def scenario(name: str) -> coop.Scenario:
    return coop.load(str(ROOT / "scenarios" / f"{name}.toml"))


def search(name: str, steps, title: str) -> "cp.Figure":
    s = scenario(name)
    r = coop.run(s)
    return cp.search_figure(r, steps=steps, title=f"{title} ({s.name}, seed {r.seed}, {r.steps} steps)")


def swarm(name: str, title: str, until=None) -> "cp.Figure":
    s = scenario(name)
    r = coop.run(s)
    variant = r.variants[0]
    conv = r[variant].final.get("convergence_step")
    if until is None and isinstance(conv, int):
        until = min(r.steps, 2 * conv + 20)
    return cp.swarm_figure(
        r, variant, until=until, title=f"{title} ({s.name}, {variant}, seed {r.seed})"
    )


def zamboni(name: str, vehicle: int, steps: int) -> "cp.Figure":
    import matplotlib.pyplot as plt

    s = scenario(name)
    r = coop.run(s, steps=steps)
    xy = r["standard"].trajectories[vehicle]
    width, height = s.get("region.width"), s.get("region.height")
    count, swath = s.get("vehicles.count"), s.get("vehicles.swath")
    x0, x1 = width * vehicle / count, width * (vehicle + 1) / count
    lanes = max(1, -(-(x1 - x0) // swath))
    fig, ax = plt.subplots(figsize=(4.2, 7))
    for i in range(int(lanes)):
        x = x0 + (x1 - x0) * (i + 0.5) / lanes
        ax.axvline(x, color="0.75", linestyle="--", linewidth=0.8)
    ax.axvspan(x0, x1, color="0.95", zorder=-1)
    ax.plot(xy[:, 0], xy[:, 1], linewidth=1.2, color="C0")
    ax.plot(xy[0, 0], xy[0, 1], "o", color="C3", label="start")
    ax.set_xlim(max(0, x0 - 25), min(width, x1 + 25))
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_title(f"zamboni, vehicle {vehicle}, first {steps} steps\n({s.name}, seed {r.seed}; dashed: lane centres)",
                 fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return fig


def engage(name: str, seed: int) -> "cp.Figure":
    import matplotlib.pyplot as plt

    s = scenario(name)
    r = coop.run(s, seed=seed)
    width, height = s.get("region.width"), s.get("region.height")
    variants = ["se1_e1", "se1_e1_ec1"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.4))
    for ax, name_ in zip(axes, variants):
        v = r[name_]
        f = v.final
        for i, xy in enumerate(v.trajectories):
            ax.plot(xy[:, 0], xy[:, 1], linewidth=0.8, color=f"C{i}", label=f"A{i + 1}")
            ax.plot(xy[0, 0], xy[0, 1], "o", color=f"C{i}", markersize=3)
        tracks = v.target_tracks[:, 0]
        pr = v.arrays["target_priority"]
        seen = v.arrays["target_detected_step"] >= 0
        sc = ax.scatter(tracks[:, 0], tracks[:, 1], c=pr, cmap="autumn_r", vmin=1, vmax=3,
                        s=70, marker="s", edgecolors=["k" if d else "0.6" for d in seen], linewidths=1.2, zorder=3)
        for step, vehicle, _, target in v.engagements:
            i = int(vehicle)
            x, y = v.trajectories[i, int(step)]
            ax.plot(x, y, "x", color=f"C{i}", markersize=11, markeredgewidth=2.5, zorder=4)
        ax.set_xlim(0, width)
        ax.set_ylim(0, height)
        ax.set_aspect("equal")
        ax.set_title(
            f"{name_}: engaged {f['targets_engaged']}, duplicates {f['duplicate_engagements']}, "
            f"lost {f['vehicles_lost']}", fontsize=9)
    axes[0].legend(loc="upper left", fontsize=7, ncol=5)
    fig.colorbar(sc, ax=axes, shrink=0.7, label="target priority (black edge: detected)")
    fig.suptitle(f"{s.name}, seed {seed}: paths, targets and engagements (x)", fontsize=10)
    return fig


def robustness(name: str, seeds: int) -> "cp.Figure":
    import matplotlib.pyplot as plt
    import numpy as np

    s = scenario(name)
    plain = coop.load(str(ROOT / "scenarios" / f"{name}.toml"), {"losses.at": [], "comms.blackouts": []})
    runs = {"with losses and blackout": s, "without": plain}
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for style, (label, sc) in zip(["-", ":"], runs.items()):
        curves = {}
        for seed in range(seeds):
            r = coop.run(sc, seed=seed)
            for v in r.variants:
                curves.setdefault(v, []).append(r[v].series["uncertainty_pct"])
        for i, (v, cs) in enumerate(curves.items()):
            mean = np.mean(cs, axis=0)
            ax.plot(np.arange(len(mean)), mean, style, color=f"C{i}", label=f"{v}, {label}")
    for step in [500, 1000]:
        ax.axvline(step, color="0.5", linewidth=0.8)
    ax.axvspan(1200, 1400, color="0.9", zorder=-1, label="blackout")
    ax.set_xlabel("step")
    ax.set_ylabel("uncertainty (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7)
    ax.set_title(f"{s.name}: vehicles lost at 500 and 1000 (lines), mean of {seeds} seeds", fontsize=9)
    fig.tight_layout()
    return fig


FIGURES = {
    "fig_1_9": lambda: search(
        "high_uncertainty_2", 500, "Fig. 1.9: two vehicles, first 500 steps of the paths"
    ),
    "fig_1_10": lambda: search(
        "high_uncertainty_5", 200, "Fig. 1.10: five vehicles, first 200 steps of the paths"
    ),
    "fig_1_11": lambda: search(
        "low_uncertainty",
        {"cooperative": 100, "weakly_cooperative": 100, "non_cooperative": 200},
        "Fig. 1.11: five vehicles, three targets",
    ),
    "zamboni": lambda: zamboni("high_uncertainty_5", 2, 500),
    "fig_1_13": lambda: swarm("swarm_async", "Fig. 1.13: 10-member asynchronous swarm"),
    "swarm_formation": lambda: swarm("swarm_formation", "Mobile leader, V formation"),
    "search_engage": lambda: engage("search_engage", 1),
    "robustness": lambda: robustness("robustness", 20),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="output folder")
    ap.add_argument("--dpi", type=int, default=80, help="resolution (default: 80)")
    ap.add_argument("only", nargs="*", metavar="NAME", help=f"figures to make: {', '.join(FIGURES)} (default: all)")
    args = ap.parse_args(argv)
    unknown = [n for n in args.only if n not in FIGURES]
    if unknown:
        ap.error(f"unknown figure {', '.join(unknown)}; the figures are {', '.join(FIGURES)}")
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.only or FIGURES:
        t = time.perf_counter()
        fig = FIGURES[name]()
        path = args.out / f"{name}.png"
        fig.savefig(path, dpi=args.dpi)
        kib = path.stat().st_size / 1024
        print(f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}: "
              f"{kib:.0f} KiB, {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
