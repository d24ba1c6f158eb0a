#!/usr/bin/env python3
"""The numbers of docs/framework.md that `coop sweep` does not print, for
scenarios/search_engage.toml over seeds 0..N (default 30): per variant, the
engagements whose committed cell had no real target within the radius, and
at the end the best target-map probability held on the cells of the
detected targets. Extra arguments are --set overrides, e.g.

  python scripts/engage_study.py
  python scripts/engage_study.py targets.motion.kind=random_walk targets.motion.sigma=0.5

Values are read as TOML where they parse (numbers, booleans, tables),
as strings otherwise, as `coop run --set` reads them.
"""

from __future__ import annotations

import argparse
import statistics as st
import sys
try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib
from pathlib import Path

import coop

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30, help="seeds 0..N (default: 30)")
    ap.add_argument("set", nargs="*", metavar="KEY=VALUE", help="--set overrides")
    args = ap.parse_args(argv)
    overrides = {}
    for kv in args.set:
        key, value = kv.split("=", 1)
        try:
            overrides[key] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            overrides[key] = value
    s = coop.load(str(ROOT / "scenarios" / "search_engage.toml"), overrides)
    wasted: dict = {}
    held: dict = {}
    for seed in range(args.seeds):
        r = coop.run(s, seed=seed)
        for name in r.variants:
            v = r[name]
            e = v.engagements
            wasted.setdefault(name, []).append(int((e[:, 3] < 0).sum()))
            best = v.target_map.max(axis=0)
            found = v.arrays["target_detected_step"] >= 0
            cells = [best[int(y), int(x)] for (x, y), f in zip(v.target_tracks[:, -1], found) if f]
            if cells:
                held.setdefault(name, []).append(sum(cells) / len(cells))
    print("| variant | engagements of no real target | P on detected targets |")
    print("|---|---|---|")
    for name in wasted:
        w = wasted[name]
        h = held.get(name, [float("nan")])
        print(f"| {name} | {st.mean(w):.2f} ± {st.stdev(w):.2f} | {st.mean(h):.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
