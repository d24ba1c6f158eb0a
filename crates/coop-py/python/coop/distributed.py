"""Sweeps on a Dask cluster, for sweeps that outgrow one machine.

>>> from distributed import Client, LocalCluster            # doctest: +SKIP
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
>>> table = coop.distributed.sweep(client, scenario, range(100))

Each task carries only the scenario's resolved TOML text, one override set
and a chunk of seeds; it runs ``coop.sweep`` on the worker and returns plain
row dicts, so the rows are identical to a local ``coop.sweep`` of the same
arguments, in the same order. Every worker needs ``coop`` installed (the
same version as the client); nothing else travels. Needs dask and
distributed (the ``dask`` extra).
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import coop

__all__ = ["sweep", "run_chunk", "chunks"]

Overrides = Union[None, Mapping[str, Any], Sequence[Mapping[str, Any]]]

#: Tasks per worker thread when the chunk size is chosen for you: enough
#: for load balance when runs differ in length, few enough that scheduling
#: costs little next to a run.
TASKS_PER_THREAD = 4


def run_chunk(
    toml_text: str,
    overrides: Optional[Dict[str, Any]],
    seeds: List[int],
    steps: Optional[int] = None,
    threads: Optional[int] = 1,
) -> List[Dict[str, Any]]:
    """One task: the rows of ``seeds`` for one override set, as plain dicts."""
    scenario = coop.load(toml_text)
    return coop.sweep(scenario, seeds, overrides or None, threads=threads, steps=steps).rows()


def chunks(seeds: Sequence[int], size: int) -> List[List[int]]:
    """``seeds`` in consecutive chunks of at most ``size``."""
    size = max(1, int(size))
    return [list(seeds[i : i + size]) for i in range(0, len(seeds), size)]


def _override_sets(overrides: Overrides) -> List[Optional[Dict[str, Any]]]:
    if overrides is None:
        return [None]
    if isinstance(overrides, Mapping):
        return [dict(overrides)]
    return [dict(o) for o in overrides]


def _check_count(name: str, v: Any) -> None:
    """As ``coop.sweep`` checks its counts, here, before any task runs."""
    if v is None:
        return
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise TypeError(f"{name} must be an integer (got {v!r})")
    if v < 0:
        raise ValueError(f"{name} must be a non-negative integer (got {v})")
    if v >= 2**64:
        raise ValueError(f"{name} must be at most {2**64 - 1} (got {v})")


def _threads(client: Any) -> int:
    try:
        return max(1, int(sum(client.nthreads().values())))
    except Exception:  # a client that cannot say: assume one thread
        return 1


def sweep(
    client: Any,
    scenario: Union["coop.Scenario", str],
    seeds: Sequence[int],
    overrides: Overrides = None,
    steps: Optional[int] = None,
    chunk_size: Optional[int] = None,
    threads_per_task: Optional[int] = 1,
) -> "coop.SweepTable":
    """``coop.sweep`` on a Dask cluster: the same rows, in the same order.

    ``client`` is a ``distributed.Client``. Seeds are split into chunks of
    ``chunk_size`` (default: about ``TASKS_PER_THREAD`` tasks per worker
    thread over the whole grid); each task runs its chunk with
    ``threads_per_task`` threads (default 1: Dask runs one task per worker
    thread). Every override set is checked here first, so a bad one raises
    ``coop.ScenarioError`` before anything is submitted.
    """
    for name, v in (("steps", steps), ("threads_per_task", threads_per_task)):
        _check_count(name, v)
    if not isinstance(scenario, coop.Scenario):
        scenario = coop.load(scenario)
    sets = _override_sets(overrides)
    for o in sets:
        scenario.with_overrides(o)
    seed_list = coop._seeds(seeds)
    if not seed_list:
        return coop.SweepTable([])
    if chunk_size is None:
        tasks = TASKS_PER_THREAD * _threads(client)
        chunk_size = math.ceil(len(seed_list) * len(sets) / tasks)
    text = scenario.resolved_toml
    futures = [
        client.submit(run_chunk, text, o, part, steps, threads_per_task, pure=False)
        for o in sets
        for part in chunks(seed_list, chunk_size)
    ]
    parts = client.gather(futures)
    return coop.SweepTable(row for part in parts for row in part)
