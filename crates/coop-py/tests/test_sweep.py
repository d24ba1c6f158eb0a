"""Sweeps in Rust: rows as plain dicts in (override set, seed, variant)
order, the same on any thread count, and the same as single runs."""

from __future__ import annotations

import pytest
import json

import coop

from conftest import scenario_path

SEEDS = [0, 1, 2, 5]


@pytest.fixture(scope="module")
def scenario():
    return coop.load(scenario_path("low_uncertainty"))


def test_rows_do_not_depend_on_threads(scenario):
    one = coop.sweep(scenario, SEEDS, threads=1, steps=15)
    two = coop.sweep(scenario, SEEDS, threads=2, steps=15)
    default = coop.sweep(scenario, SEEDS, steps=15)
    assert one.rows() == two.rows() == default.rows()
    assert one == two


def test_rows_are_the_runs_final_metrics(scenario):
    table = coop.sweep(scenario, SEEDS, steps=15)
    assert len(table) == len(SEEDS) * 3
    rows = list(table)
    assert [(r["seed"], r["variant"]) for r in rows] == [(s, v) for s in SEEDS for v in scenario.variants]
    for r in rows[:6]:
        final = coop.run(scenario, seed=r["seed"], steps=15)[r["variant"]].final
        assert {k: r[k] for k in final} == final
    assert list(rows[0])[:2] == ["seed", "variant"]
    assert table.columns[:3] == ["seed", "variant", "uncertainty_pct"]


def test_overrides_and_grids(scenario):
    one = coop.sweep(scenario, [3, 4], overrides={"planner.lookahead": 2}, steps=10)
    assert all(r["planner.lookahead"] == 2 for r in one)
    assert list(one[0])[:3] == ["seed", "variant", "planner.lookahead"]
    grid = [{"planner.lookahead": q, "comms.period": p} for q in (1, 3) for p in (1, 5)]
    table = coop.sweep(scenario, [3, 4], overrides=grid, steps=10, threads=2)
    assert len(table) == len(grid) * 2 * 3
    order = [(r["planner.lookahead"], r["comms.period"], r["seed"], r["variant"]) for r in table]
    assert order == [
        (o["planner.lookahead"], o["comms.period"], s, v) for o in grid for s in (3, 4) for v in scenario.variants
    ]
    # Each grid cell is the sweep of that override set alone.
    alone = coop.sweep(scenario, [3, 4], overrides=grid[2], steps=10, threads=1)
    assert table[12:18].rows() == alone.rows()
    # Different settings, different results.
    assert table[0]["uncertainty_pct"] != table[6]["uncertainty_pct"]


def test_a_bad_override_set_stops_the_sweep_before_it_runs(scenario):
    grid = [{"planner.lookahead": 2}, {"planner.lookahed": 2}]
    with pytest.raises(coop.ScenarioError) as e:
        coop.sweep(scenario, range(1000), overrides=grid, steps=2000)
    assert e.value.problems[0].path == "planner.lookahed"
    with pytest.raises(TypeError):
        coop.sweep(scenario, [0], overrides=[1, 2])
    with pytest.raises(ValueError):
        coop.sweep(scenario, [-1])


def test_to_pandas(scenario):
    df = coop.sweep(scenario, SEEDS, overrides={"comms.period": 2}, steps=10).to_pandas()
    assert list(df.columns[:3]) == ["seed", "variant", "comms.period"]
    assert len(df) == 12
    assert df.groupby("variant").size().to_dict() == {v: 4 for v in scenario.variants}


def test_swarm_sweep():
    s = coop.load(scenario_path("swarm_async"))
    table = coop.sweep(s, range(6), steps=120, threads=2)
    assert len(table) == 6
    for r in table:
        assert r["collisions"] == 0
        assert r["within_bound"] is True
    assert table == coop.sweep(s, range(6), steps=120, threads=1)


def test_grid_is_the_clis_grid(run_cli):
    path = scenario_path("high_uncertainty_2")
    t = coop.sweep(path, range(2), steps=10, grid={"planner.ahead_length": [10, 20], "vehicles.swath": [6, 8]})
    rows = t.rows()
    assert len(rows) == 2 * 2 * 2 * 3
    points = [(r["planner.ahead_length"], r["vehicles.swath"]) for r in rows[::6]]
    assert points == [(10, 6), (10, 8), (20, 6), (20, 8)], "the last key fastest"
    cli = run_cli(
        "sweep", path, "--seeds", "0..2", "--steps", "10", "--json",
        "--grid", "planner.ahead_length=10,20", "--grid", "vehicles.swath=6,8",
    )
    want = json.loads(cli.stdout)["rows"]
    assert [r["uncertainty_pct"] for r in rows] == [r["uncertainty_pct"] for r in want]
    # Crossed with fixed overrides.
    t = coop.sweep(path, [0], steps=5, overrides={"vehicles.speed": 3.0}, grid={"vehicles.swath": [6, 8]})
    assert [r["vehicles.speed"] for r in t.rows()][::3] == [3.0, 3.0]
    with pytest.raises(TypeError):
        coop.sweep(path, [0], steps=5, grid={"vehicles.swath": 6})
