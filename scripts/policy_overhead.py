"""How much a Python policy costs: high_uncertainty_5's cooperative variant
stepped natively, and driven step by step from a trivial numpy policy
(observe, one vectorised argmax, step(actions)). Prints the medians of
`--repeat` runs (default 5) and their ratio.

Run: python scripts/policy_overhead.py
"""

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import coop

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "high_uncertainty_5.toml"


def trivial(obs):
    """The largest weighted term sum among feasible candidates (ties ignored)."""
    j = (obs.terms * obs.weights[:, None, :]).sum(axis=-1)
    j = np.where(obs.feasible, j, -np.inf)
    a = j.argmax(axis=1)
    return np.where(obs.feasible.any(axis=1), a, -1)


def native(sc):
    sim = coop.Simulation(sc, variant="cooperative")
    t = time.perf_counter()
    sim.step(sc.steps)
    return time.perf_counter() - t


def driven(sc):
    sim = coop.Simulation(sc, variant="cooperative")
    t = time.perf_counter()
    while not sim.done:
        sim.step(actions=trivial(sim.observe()))
    return time.perf_counter() - t


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    sc = coop.load(SCENARIO)
    n = [native(sc) for _ in range(args.repeat)]
    d = [driven(sc) for _ in range(args.repeat)]
    mn, md = statistics.median(n), statistics.median(d)
    print(f"native cooperative, {sc.steps} steps: {mn * 1e3:.1f} ms")
    print(f"numpy policy through step(actions=...): {md * 1e3:.1f} ms")
    print(f"ratio: {md / mn:.1f}x")


if __name__ == "__main__":
    main()
