#!/usr/bin/env python3
"""The RBF map against the grid (docs/framework.md, "RBF-network maps"): for
the Fig. 1.9 and Fig. 1.10 scenarios over seeds 0..N (default 20), each
variant's final uncertainty on either map kind, and, for the variants whose
paths do not read the map (the zamboni and random search fly the same
paths on both kinds, so their maps learnt from the same visits), how far
the network's learnt certainty is from the grid's: the RMS and largest
difference per cell, and the mean of grid minus network. Extra arguments
are --set overrides applied to the RBF runs, e.g.

  python scripts/rbf_study.py
  python scripts/rbf_study.py map.rbf.spacing=1.0
"""

from __future__ import annotations

import argparse
import statistics as st
import time

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib
from pathlib import Path

import numpy as np

import coop

ROOT = Path(__file__).resolve().parents[1]


def mean_sd(xs) -> str:
    return f"{st.mean(xs):.2f} ± {st.stdev(xs):.2f}" if len(xs) > 1 else f"{xs[0]:.2f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20, help="seeds 0..N (default: 20)")
    ap.add_argument("set", nargs="*", metavar="KEY=VALUE", help="--set overrides for the RBF runs")
    args = ap.parse_args(argv)
    extra = {}
    for kv in args.set:
        key, value = kv.split("=", 1)
        try:
            extra[key] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            extra[key] = value
    for name in ["high_uncertainty_2", "high_uncertainty_5"]:
        path = str(ROOT / "scenarios" / f"{name}.toml")
        kinds = {"grid": coop.load(path), "rbf": coop.load(path, {"map.kind": "rbf", **extra})}
        unc: dict = {}
        diff: dict = {}
        secs = {k: 0.0 for k in kinds}
        for seed in range(args.seeds):
            runs = {}
            for kind, s in kinds.items():
                t0 = time.perf_counter()
                runs[kind] = coop.run(s, seed=seed, threads=1)
                secs[kind] += time.perf_counter() - t0
            for v in runs["grid"].variants:
                for kind, r in runs.items():
                    unc.setdefault((v, kind), []).append(r[v].final["uncertainty_pct"])
                g, b = runs["grid"][v], runs["rbf"][v]
                if np.array_equal(g.arrays["trajectories"], b.arrays["trajectories"]):
                    d = g.arrays["final_map"] - b.arrays["final_map"]
                    diff.setdefault(v, []).append(
                        (float(np.sqrt((d**2).mean())), float(np.abs(d).max()), float(d.mean()))
                    )
        print(f"\n{name}, seeds 0..{args.seeds}: uncertainty_pct at the end")
        print("| variant | grid | rbf | same paths: RMS map difference | largest | mean grid - rbf |")
        print("|---|---|---|---|---|---|")
        for v in runs["grid"].variants:
            row = [v, mean_sd(unc[(v, "grid")]), mean_sd(unc[(v, "rbf")])]
            if v in diff:
                rms, mx, mean = zip(*diff[v])
                row += [f"{st.mean(rms):.3f}", f"{max(mx):.3f}", f"{st.mean(mean):.3f}"]
            else:
                row += ["(paths differ)", "", ""]
            print("| " + " | ".join(row) + " |")
        print(f"wall time per seed (all variants, one thread): grid {secs['grid'] / args.seeds:.3f} s, "
              f"rbf {secs['rbf'] / args.seeds:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
