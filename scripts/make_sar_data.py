"""Writes the data files of scenarios/sar_drift.toml, the search-and-rescue
study (docs/framework.md, "A shipped study"): a target prior drawn from a
last known position and the drift since, and the current field the
targets drift in. Deterministic (formulas, no random numbers): run it to
regenerate `scenarios/data/` bit for bit.

    python scripts/make_sar_data.py

The region is 4000 x 4000 m with 20 m cells (200 x 200), rows from the
south, as coop reads rasters.
"""

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "scenarios" / "data"

SIDE = 4000.0  # metres
CELLS = 200  # the map's grid: 20 m cells
FIELD = 40  # the current's grid: 100 m cells


def prior() -> np.ndarray:
    """The probability of a person in the water per 20 m cell, relative (1
    at the most likely cell): a plume from the last known position (1200,
    1400) carried along the mean drift (east-north-east) 65 % of the way
    it has drifted since the report, 700 m along it and 250 m across (one
    sd). coop's search map starts at 1 - p: unknown where the person may
    be, known far from it."""
    c = (np.arange(CELLS) + 0.5) * (SIDE / CELLS)
    x, y = np.meshgrid(c, c)  # rows: y from the south
    heading = np.arctan2(0.15, 0.35)
    lkp = np.array([1200.0, 1400.0])
    centre = lkp + 0.65 * 1400.0 * np.array([np.cos(heading), np.sin(heading)])
    dx, dy = x - centre[0], y - centre[1]
    along = dx * np.cos(heading) + dy * np.sin(heading)
    across = -dx * np.sin(heading) + dy * np.cos(heading)
    p = np.exp(-0.5 * ((along / 700.0) ** 2 + (across / 250.0) ** 2))
    return p / p.max()


def current() -> tuple[np.ndarray, np.ndarray]:
    """The surface current, metres per step (1 s), on 100 m cells: 0.35
    east and 0.15 north on average, the eastward part strongest mid-region
    (a tidal stream, 0.2 to 0.5), and a northward part that turns with x
    (0.05 to 0.25): the plume shears as it drifts."""
    c = (np.arange(FIELD) + 0.5) * (SIDE / FIELD)
    x, y = np.meshgrid(c, c)
    east = 0.35 + 0.15 * np.sin(np.pi * y / SIDE) - 0.15 * 2.0 / np.pi
    north = 0.15 + 0.1 * np.cos(np.pi * x / SIDE)
    return east, north


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    np.save(OUT / "sar_prior.npy", prior())
    east, north = current()
    np.save(OUT / "sar_current_east.npy", east)
    np.save(OUT / "sar_current_north.npy", north)
    for f in sorted(OUT.glob("sar_*.npy")):
        print(f.relative_to(ROOT), np.load(f).shape)


if __name__ == "__main__":
    main()
