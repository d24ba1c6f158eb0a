"""How often the rivaling force acts: at every decision of the planner on
the chapter's studies, whether F_i is non-zero and whether J_C1 differs
across a vehicle's candidates (docs/benchmark.md, "C1, the rivaling force:
where it matters").

    python scripts/c1_force.py [--seed 0] [SCENARIO ...]

Needs the coop wheel (and numpy).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import coop

ROOT = Path(__file__).resolve().parents[1]


def probe(path: Path, seed: int) -> dict:
    sim = coop.Simulation(str(path), variant="cooperative", seed=seed)
    nonzero = total = 0
    magnitudes, spreads = [], []
    while not sim.done:
        o = sim.observe()
        c1 = o.term_names.index("C1")
        f = np.linalg.norm(o.force, axis=1)
        nonzero += int((f > 0).sum())
        total += f.size
        magnitudes.extend(f[f > 0].tolist())
        for i in range(o.raw_terms.shape[0]):
            col = o.raw_terms[i, :, c1]
            col = col[~np.isnan(col)]
            if len(col) > 1:
                spreads.append(col.max() - col.min())
        sim.step()
    return {
        "force_nonzero": nonzero / total,
        "median_force": float(np.median(magnitudes)) if magnitudes else 0.0,
        "c1_differs": float(np.mean(np.array(spreads) > 1e-12)) if spreads else 0.0,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("scenarios", nargs="*", default=["high_uncertainty_2.toml", "high_uncertainty_5.toml"])
    a = p.parse_args()
    for name in a.scenarios:
        path = Path(name) if Path(name).exists() else ROOT / "scenarios" / name
        r = probe(path, a.seed)
        print(
            f"{path.stem}: force non-zero at {100 * r['force_nonzero']:.1f} % of decisions "
            f"(median |F| {r['median_force']:.3g} where it is); "
            f"J_C1 differs across candidates at {100 * r['c1_differs']:.1f} %"
        )


if __name__ == "__main__":
    main()
