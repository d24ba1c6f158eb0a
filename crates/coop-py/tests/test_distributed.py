"""`coop.distributed.sweep` on a 2-worker Dask `LocalCluster` (separate
processes) returns the local sweep's rows, in its order."""

from __future__ import annotations

import pytest

import coop

from conftest import scenario_path

distributed = pytest.importorskip("distributed")
import coop.distributed  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=40,
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_same_rows_as_local(client):
    s = coop.load(scenario_path("low_uncertainty"))
    seeds = list(range(7))
    local = coop.sweep(s, seeds, steps=12)
    remote = coop.distributed.sweep(client, s, seeds, steps=12)
    assert remote.rows() == local.rows()
    # Chunked into several tasks: one seed per task gives the same rows too.
    assert coop.distributed.sweep(client, s, seeds, steps=12, chunk_size=1) == local


def test_same_rows_for_a_grid_and_a_swarm(client):
    s = coop.load(scenario_path("swarm_async"))
    grid = [{"variants.partial_gf.bound": b} for b in (2, 6)]
    local = coop.sweep(s, range(4), overrides=grid, steps=80)
    remote = coop.distributed.sweep(client, s, range(4), overrides=grid, steps=80)
    assert remote.rows() == local.rows()
    assert len(remote) == 8


def test_bad_overrides_fail_on_the_client(client):
    s = coop.load(scenario_path("low_uncertainty"))
    with pytest.raises(coop.ScenarioError, match="vehicles.sped"):
        coop.distributed.sweep(client, s, [0], overrides={"vehicles.sped": 1.0})


def test_chunks():
    assert coop.distributed.chunks([1, 2, 3, 4, 5], 2) == [[1, 2], [3, 4], [5]]
    assert coop.distributed.chunks([], 3) == []
