"""Step-by-step control: a `Simulation` stepped by hand goes exactly where
`coop.run` goes, and shows vehicle states and maps as numpy arrays."""

from __future__ import annotations

import numpy as np
import pytest

import coop

from conftest import scenario_path


def test_search_simulation_matches_run():
    s = coop.load(scenario_path("low_uncertainty"))
    result = coop.run(s, seed=5, steps=25)
    for name in s.variants:
        v = result[name]
        sim = coop.Simulation(s, name, seed=5)
        assert sim.step_index == 0 and sim.variant == name and sim.kind == "search"
        assert (sim.positions == v.trajectories[:, 0]).all()
        for k in range(1, 26):
            sim.step()
            assert (sim.positions == v.trajectories[:, k]).all()
            assert (sim.poses[:, 2] == v.headings[:, k]).all()
        assert sim.step_index == 25
        assert (sim.team_map == v.final_map).all()
        assert sim.metrics() == v.final


def test_an_rbf_map_simulation_matches_run_and_is_its_own_map():
    # map.kind = "rbf": the Simulation holds the kind the scenario names.
    s = coop.load(scenario_path("high_uncertainty_5"), {"map.kind": "rbf"})
    grid = coop.run(coop.load(scenario_path("high_uncertainty_5")), seed=2, steps=40)
    result = coop.run(s, seed=2, steps=40)
    for name in s.variants:
        sim = coop.Simulation(s, name, seed=2)
        sim.step(40)
        v = result[name]
        assert (sim.team_map == v.final_map).all()
        assert (sim.positions == v.trajectories[:, -1]).all()
        assert sim.metrics() == v.final
        m = sim.team_map
        assert m.min() >= 0.0 and m.max() <= 1.0
        # The network spreads certainty: not the grid's map, even on the
        # same paths.
        assert not np.array_equal(m, grid[name].final_map)


def test_step_n_equals_n_steps():
    s = coop.load(scenario_path("high_uncertainty_2"))
    a = coop.Simulation(s, "cooperative", seed=1)
    b = coop.Simulation(s, "cooperative", seed=1)
    a.step(30)
    for _ in range(30):
        b.step()
    assert (a.positions == b.positions).all()
    assert (a.team_map == b.team_map).all()
    a.step(0)
    assert a.step_index == 30


def test_vehicle_states_and_own_maps():
    s = coop.load(scenario_path("low_uncertainty"))
    sim = coop.Simulation(s, "cooperative", seed=0)
    q = s.get("planner.lookahead")
    n = s.get("vehicles.count")
    assert sim.plans.shape == (n, q, 3)
    sim.step(12)
    rows, cols, cell = sim.map_shape
    assert (rows, cols, cell) == (200, 200, 1.0)
    maps = sim.vehicle_maps
    assert maps.shape == (n, rows, cols)
    assert (maps[2] == sim.vehicle_map(2)).all()
    # Each vehicle knows at most what the team knows: its own map is never
    # more certain than the combined one (learning rate 1: certainty is 0/1
    # outside the prior).
    assert (maps <= sim.team_map + 1e-12).all()
    # The plan starts one step ahead of the pose, within mu * T_m.
    ahead = np.linalg.norm(sim.plans[:, 0, :2] - sim.positions, axis=1)
    assert np.allclose(ahead, 2.0)
    assert sim.forces.shape == (n, 2)
    with pytest.raises(IndexError):
        sim.vehicle_map(n)
    zamboni = coop.Simulation(coop.load(scenario_path("high_uncertainty_2")), "standard")
    assert zamboni.plans.shape == (2, 0, 3)


def test_swarm_simulation_matches_run():
    s = coop.load(scenario_path("swarm_async"))
    result = coop.run(s, seed=4, steps=40)
    v = result["partial_gf"]
    sim = coop.Simulation(s, seed=4)
    assert sim.kind == "swarm" and sim.variant == "partial_gf"
    assert sim.parents == [None] + list(range(9))
    for t in range(1, 41):
        sim.step()
        assert (sim.positions == v.positions[:, t]).all()
        assert (sim.distances == v.distances[:, t]).all()
    assert (sim.trajectories == v.positions).all()
    assert sim.metrics() == v.final


def test_wrong_kind_and_unknown_variant():
    swarm = coop.Simulation(coop.load(scenario_path("swarm_async")))
    with pytest.raises(coop.CoopError, match="search"):
        swarm.team_map
    search = coop.Simulation(coop.load(scenario_path("low_uncertainty")))
    with pytest.raises(coop.CoopError, match="swarm"):
        search.distances
    with pytest.raises(coop.ScenarioError) as e:
        coop.Simulation(coop.load(scenario_path("low_uncertainty")), "nope")
    assert e.value.problems[0].path == "variants.nope"
    assert "cooperative" in str(e.value)
