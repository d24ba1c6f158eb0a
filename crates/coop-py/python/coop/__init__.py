"""coop: cooperative multi-vehicle search and asynchronous swarms.

A Python front to the Rust engine of the `coop` command line, implementing
the book chapter *Cooperative Control Design for Uninhabited Air Vehicles*
(Polycarpou, Passino, Yang, Liu).

>>> import coop
>>> scenario = coop.load("scenarios/low_uncertainty.toml")
>>> result = coop.run(scenario, seed=3, steps=50)
>>> result.summary()["variants"]["cooperative"]["final"]["target_gain_pct"]  # doctest: +SKIP
>>> result["cooperative"].trajectories.shape
(5, 51, 2)

Everything `coop run --json` prints is `Result.summary()`; arrays come as
numpy arrays; `coop.sweep` runs many seeds in parallel inside Rust;
`coop.distributed.sweep` runs them on a Dask cluster; `coop.plot` draws the
chapter's figures; `coop.env` (with the ``rl`` extra) holds the PettingZoo
and Gymnasium learning environments (docs/rl.md).
"""

from __future__ import annotations

import importlib
import operator
import os
from typing import Any, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Union, overload

from . import _coop
from ._coop import (
    CoopError,
    Interrupted,
    LogError,
    Observation,
    Problem,
    Result,
    RunError,
    Scenario,
    ScenarioError,
    Simulation,
    Variant,
    __version__,
    load,
    read_log,
    run,
)

__all__ = [
    "CoopError",
    "Interrupted",
    "LogError",
    "Observation",
    "Problem",
    "Result",
    "RunError",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SweepTable",
    "Variant",
    "__version__",
    "load",
    "read_log",
    "run",
    "sweep",
]

#: What to install for ``to_pandas()``: pandas, or the wheel's ``pandas``
#: extra from the checkout (``coop-sim`` is not on the package index).
_PANDAS_HINT = "to_pandas() needs pandas: pip install pandas (or, from the repository root, pip install './crates/coop-py[pandas]')"

Row = Dict[str, Any]
Overrides = Union[None, Mapping[str, Any], Sequence[Mapping[str, Any]]]


class SweepTable:
    """The rows of a sweep: one plain dict per (override set, seed, variant).

    Each row holds ``seed``, ``variant``, the override values of its set and
    the variant's final metrics. Iterate it, index it, take ``len()``, or
    call ``to_pandas()``.
    """

    __slots__ = ("_rows",)

    def __init__(self, rows: Iterable[Mapping[str, Any]]) -> None:
        self._rows: List[Row] = [dict(r) for r in rows]

    def __len__(self) -> int:
        return len(self._rows)

    def __iter__(self) -> Iterator[Row]:
        return (dict(r) for r in self._rows)

    @overload
    def __getitem__(self, i: int) -> Row: ...

    @overload
    def __getitem__(self, i: slice) -> "SweepTable": ...

    def __getitem__(self, i: Union[int, slice]) -> Union[Row, "SweepTable"]:
        if isinstance(i, slice):
            return SweepTable(self._rows[i])
        return dict(self._rows[i])

    def __eq__(self, other: object) -> bool:
        if isinstance(other, SweepTable):
            return _same_rows(self._rows, other._rows)
        if isinstance(other, list):
            return _same_rows(self._rows, other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        cols = ", ".join(self.columns)
        return f"SweepTable({len(self._rows)} rows: {cols})"

    @property
    def columns(self) -> List[str]:
        """Every key of any row, in first-seen order."""
        seen: Dict[str, None] = {}
        for r in self._rows:
            for k in r:
                seen.setdefault(k, None)
        return list(seen)

    def rows(self) -> List[Row]:
        """The rows as a list of (copied) dicts."""
        return [dict(r) for r in self._rows]

    def to_pandas(self) -> Any:
        """The rows as a pandas DataFrame (needs pandas: the ``pandas``
        extra)."""
        try:
            pd: Any = importlib.import_module("pandas")
        except ImportError as e:  # pragma: no cover - depends on the install
            raise ImportError(_PANDAS_HINT) from e
        return pd.DataFrame(self._rows, columns=self.columns)


def _same_value(a: Any, b: Any) -> bool:
    # NaN never equals itself; two NaN metrics are the same result.
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    return bool(a == b)


def _same_rows(a: Sequence[Mapping[str, Any]], b: Sequence[Mapping[str, Any]]) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if list(x) != list(y) or not all(_same_value(x[k], y[k]) for k in x):
            return False
    return True


def _seeds(seeds: Iterable[int]) -> List[int]:
    out = []
    for s in seeds:
        if isinstance(s, bool):
            raise TypeError(f"seeds must be integers (got {s!r})")
        v = operator.index(s)
        if v < 0 or v >= 2**63:
            raise ValueError(
                f"seeds must be in [0, 2**63) (got {v}): a scenario stores its seed as a TOML integer"
            )
        out.append(v)
    return out


def _grid_sets(overrides: Overrides, grid: Optional[Mapping[str, Sequence[Any]]]) -> Overrides:
    """``overrides`` crossed with every combination of ``grid``'s values
    (the last key fastest), as ``coop sweep --grid`` does."""
    if not grid:
        return overrides
    if not isinstance(grid, Mapping):
        raise TypeError("grid must be a dict of key paths to lists of values")
    points: List[Dict[str, Any]] = [{}]
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise TypeError(f"grid[{key!r}] must be a list of values (got {values!r})")
        values = list(values)
        if not values:
            raise ValueError(f"grid[{key!r}] has no values")
        points = [dict(p, **{key: v}) for p in points for v in values]
    if overrides is None:
        bases: List[Mapping[str, Any]] = [{}]
    elif isinstance(overrides, Mapping):
        bases = [overrides]
    else:
        bases = list(overrides)
    return [dict(b, **p) for b in bases for p in points]


def sweep(
    scenario: Union[Scenario, str, "os.PathLike[str]"],
    seeds: Iterable[int],
    overrides: Overrides = None,
    threads: Optional[int] = None,
    steps: Optional[int] = None,
    grid: Optional[Mapping[str, Sequence[Any]]] = None,
) -> SweepTable:
    """Runs every variant of ``scenario`` for each seed, in parallel in Rust.

    ``overrides`` is one dict of ``--set`` key paths to values, applied to
    every run, or a list of such dicts: a grid, each override set run with
    each seed. ``grid`` is the shorthand of ``coop sweep --grid``: a dict of
    key paths to lists of values, every combination run (the last key
    fastest), crossed with ``overrides``. Rows come in (override set, seed,
    variant) order, carry their set's keys, and do not depend on
    ``threads`` (default: one per core). ``steps`` defaults to the
    scenario's. The GIL is released while the runs go.
    """
    rows = _coop.sweep_rows(scenario, _seeds(seeds), _grid_sets(overrides, grid), threads, steps)
    return SweepTable(rows)

