"""What the package reads is read bounded, and every problem of a scenario
is reported at once."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import coop

from conftest import SCENARIOS

REPO = Path(__file__).resolve().parents[3]


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_endless_files_are_refused_after_a_bounded_read():
    # Both read /dev/zero whole (gigabytes) before.
    with pytest.raises(coop.ScenarioError, match="larger than 1 MiB"):
        coop.load("/dev/zero")
    with pytest.raises(coop.LogError, match="not an MCAP log"):
        coop.read_log("/dev/zero")


def test_every_problem_of_a_scenario_is_in_problems(tmp_path):
    text = (SCENARIOS / "low_uncertainty.toml").read_text()
    text = text.replace("swath = ", "swat = ", 1).replace("lookahead = 3", "lookahed = 3", 1)
    text = text.replace("turn_limit_deg = 15.0", 'turn_limit_deg = "wide"', 1)
    p = tmp_path / "three.toml"
    p.write_text(text)
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(p)
    keys = sorted(q.path for q in e.value.problems)
    assert keys == ["planner.lookahed", "vehicles.swat", "vehicles.turn_limit_deg"]


def test_a_new_variant_comes_last_however_the_override_is_spelled():
    path = "scenarios/low_uncertainty.toml"
    shipped = list(coop.load(path).variants)
    a = coop.load(path, {"variants.zz": {"strategy": "random"}})
    b = coop.load(path, {"variants.zz.strategy": "random"})
    assert list(a.variants) == list(b.variants) == shipped + ["zz"]


@pytest.mark.parametrize("strategy", ["greedy", "random", "zamboni", "lawnmower", "coverage", "planner"])
def test_a_vehicle_with_no_feasible_move_falls_back_in_python_too(strategy):
    # A corner heading out at speed 5: greedy indexed an empty candidate
    # list and coop.run raised PanicException.
    over = {
        "vehicles.speed": 5.0,
        "vehicles.start": [[1.0, 1.0, 225.0]] * 5,
        "vehicles.start_jitter": 0.0,
        "vehicles.heading_jitter_deg": 0.0,
        "variants.x.strategy": strategy,
    }
    r = coop.run(coop.load("scenarios/high_uncertainty_5.toml", over), steps=30)
    t = r["x"].trajectories
    assert (t >= 0).all() and (t <= 200).all()
    if strategy != "planner":
        pytest.importorskip("gymnasium")
        import coop.env as cenv

        s = coop.load("scenarios/high_uncertainty_5.toml", {k: v for k, v in over.items() if not k.startswith("variants")})
        env = cenv.VectorEnv(s, 1, steps=10, builtin={0: strategy})
        _, info = env.reset(seed=0)
        for _ in range(10):
            *_, info = env.step(info["planner_action"])
        env.close()


def test_every_builtin_strategy_of_the_core_can_be_given_to_a_vehicle():
    pytest.importorskip("gymnasium")
    import coop.env as cenv

    # The core's list: every strategy the scenario schema names (generated
    # from the core's registry) but external (it needs a policy) and
    # rollout (a decision of the whole team), in the registry's order.
    import json
    import pathlib

    schema = json.loads((pathlib.Path(__file__).parents[3] / "scenarios" / "schema.json").read_text())
    registered = [s["const"] for s in schema["definitions"]["Strategy"]["oneOf"]]
    assert "external" in registered and "greedy" in registered
    assert list(cenv.BUILTIN_STRATEGIES) == [s for s in registered if s not in ("external", "rollout")]
    for name in cenv.BUILTIN_STRATEGIES:
        env = cenv.VectorEnv("scenarios/high_uncertainty_5.toml", 1, steps=3, builtin={0: name})
        env.reset(seed=0)
        env.close()
    for alone in ("external", "rollout"):
        with pytest.raises(ValueError, match="expected one of " + ", ".join(cenv.BUILTIN_STRATEGIES)):
            cenv.VectorEnv("scenarios/high_uncertainty_5.toml", 1, builtin={0: alone})


def test_a_raster_prior_is_read_beside_the_scenario_file_and_from_the_cwd_for_text(tmp_path, monkeypatch):
    """``map.prior = { file }``: ``coop.load(path)`` reads it beside the
    scenario, whatever the working directory; a scenario given as text
    reads it from the working directory; the map starts from it (an
    aligned raster is its values exactly); a missing file is a
    ``ScenarioError`` naming the key and the file."""
    import numpy as np

    text = (REPO / "scenarios/high_uncertainty_2.toml").read_text()
    head = text[: text.index("[[map.polygons]]")]
    tail = text[text.index("[vehicles]") :]
    prior = np.zeros((200, 200))
    prior[60:100, 40:80] = 0.75
    (tmp_path / "data").mkdir()
    np.save(tmp_path / "data" / "prior.npy", prior)
    body = head + '\n[map.prior]\nfile = "data/prior.npy"\n\n' + tail
    (tmp_path / "s.toml").write_text(body)
    monkeypatch.chdir("/")
    s = coop.load(str(tmp_path / "s.toml"))
    r = coop.run(s, steps=2)
    assert (r.a_priori_map() == prior).all()
    monkeypatch.chdir(tmp_path)
    t = coop.load(body)
    assert (coop.run(t, steps=2).a_priori_map() == prior).all()
    monkeypatch.chdir("/")
    with pytest.raises(coop.ScenarioError, match=r"map\.prior\.file.*prior\.npy"):
        coop.load(body)


def test_a_current_field_from_rasters_drifts_targets_from_python(tmp_path):
    """``targets.motion.field``: a current read from ``.npy`` rasters
    beside the scenario; a field the same everywhere gives the uniform
    current's run (the target tracks and the predicted maps), an
    overridden field file that is missing is a ``ScenarioError`` naming
    the key."""
    import numpy as np

    (tmp_path / "data").mkdir()
    np.save(tmp_path / "data" / "east.npy", np.full((20, 20), 0.5))
    np.save(tmp_path / "data" / "north.npy", np.full((20, 20), -0.25))
    text = (REPO / "scenarios/search_engage.toml").read_text()
    field = (
        '{ kind = "drift", current = [0.0, 0.0], diffusion = 0.1, field = { '
        'east = { file = "data/east.npy", cell_size = 10.0 }, '
        'north = { file = "data/north.npy", cell_size = 10.0 } } }'
    )
    body = text.replace('motion = { kind = "static" }', f"motion = {field}\npredict = true")
    assert body != text
    (tmp_path / "s.toml").write_text(body)
    a = coop.run(coop.load(str(tmp_path / "s.toml")), steps=120)
    uniform = text.replace(
        'motion = { kind = "static" }',
        'motion = { kind = "drift", current = [0.5, -0.25], diffusion = 0.1 }\npredict = true',
    )
    b = coop.run(coop.load(uniform), steps=120)
    for v in a.variants:
        assert (a[v].target_tracks == b[v].target_tracks).all()
        assert (a[v].target_map == b[v].target_map).all()
    with pytest.raises(coop.ScenarioError, match=r"targets\.motion\.field\.east\.file"):
        coop.load(str(tmp_path / "s.toml"), {"targets.motion.field.east.file": "data/nowhere.npy"})


def test_recharging_bases_from_python():
    """``engage.bases`` with ``engage.recharge_steps``: no vehicle is lost
    for fuel over three budgets' worth of steps, ``Variant.recharges``
    lists the landings (and the final metrics count them); without bases
    there is neither."""
    path = "scenarios/search_engage.toml"
    bases = {"engage.bases": [[100.0, 100.0], [20.0, 180.0]], "engage.recharge_steps": 25}
    r = coop.run(coop.load(path, bases), steps=1200)
    v = r["search_only"]
    assert v.final["vehicles_lost"] == 0
    assert v.recharges.shape[1] == 4 and v.final["recharges"] == v.recharges.shape[0] >= 10
    assert set(v.recharges[:, 1].astype(int)) == set(range(5))
    plain = coop.run(coop.load(path), steps=1200)["search_only"]
    assert plain.recharges is None and "recharges" not in plain.final
    assert plain.final["vehicles_lost"] == 5
    with pytest.raises(coop.ScenarioError, match=r"engage\.recharge_steps"):
        coop.load(path, {"engage.bases": [[10.0, 10.0]]})


def test_a_rollout_variant_runs_from_python_and_is_refused_as_a_builtin_vehicle():
    """``strategy = "rollout"`` runs through ``coop.run`` and
    ``coop.Simulation`` alike (the same final metrics, on 1 and 2
    threads: both stop the horizon at the scenario's last step), and its
    options are checked as the CLI checks them."""
    s = coop.load(
        str(REPO / "scenarios/high_uncertainty_2.toml"),
        overrides={"steps": 25, "variants": {"r": {"strategy": "rollout", "rollout": {"base": "zamboni", "horizon": 10}}}},
    )
    one = coop.run(s, threads=1)["r"].final
    two = coop.run(s, threads=2)["r"].final
    assert one == two
    sim = coop.Simulation(s, variant="r", seed=s.seed)
    sim.step(25)
    assert sim.metrics()["uncertainty_pct"] == one["uncertainty_pct"]
    with pytest.raises(coop.ScenarioError, match=r"variants\.r\.rollout\.base"):
        coop.load(
            str(REPO / "scenarios/high_uncertainty_2.toml"),
            overrides={"variants": {"r": {"strategy": "rollout", "rollout": {"base": "external"}}}},
        )


def test_an_irregular_region_from_python_keeps_every_vehicle_inside_and_nothing_outside_sensed():
    """``region.boundary`` and ``region.holes`` given as overrides: every
    trajectory point lies in the area, the cells outside end as they began
    (known, never sensed), and a bad hole is refused naming its key."""
    from matplotlib.path import Path as Polygon

    boundary = [[0.0, 0.0], [200.0, 0.0], [200.0, 120.0], [110.0, 200.0], [0.0, 200.0]]
    hole = [[120.0, 40.0], [160.0, 40.0], [160.0, 80.0], [120.0, 80.0]]
    s = coop.load(
        str(SCENARIOS / "high_uncertainty_2.toml"),
        overrides={"region.boundary": boundary, "region.holes": [hole], "map.polygons": []},
    )
    r = coop.run(s, steps=400)
    outer, inner = Polygon(boundary), Polygon(hole)
    for name in r.variants:
        xy = r[name].trajectories.reshape(-1, 2)
        assert outer.contains_points(xy).all(), name
        assert not inner.contains_points(xy).any(), name
        m = r[name].final_map
        centres = np.stack(np.meshgrid(np.arange(200) + 0.5, np.arange(200) + 0.5), -1).reshape(-1, 2)
        outside = (~outer.contains_points(centres)) | inner.contains_points(centres)
        assert (m.reshape(-1)[outside] == 1.0).all(), name
        assert (m.reshape(-1)[~outside] < 1.0).any(), name
    # The plot greys what is not searched and draws both rings.
    import matplotlib

    matplotlib.use("Agg")
    import coop.plot as cp

    from matplotlib.path import Path as MplPath

    ax = cp.trajectories(r, "cooperative").axes[0]
    assert len(ax.patches) == 1
    grey = ax.patches[0].get_path()
    assert list(grey.codes).count(MplPath.MOVETO) == 3  # the rectangle, the boundary, the hole
    rings = [line.get_xydata() for line in ax.lines if len(line.get_xydata()) in (5, 6)]
    assert sorted(len(x) for x in rings) == [5, 6]  # each ring closed
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(str(SCENARIOS / "high_uncertainty_2.toml"), overrides={"region.holes": [[[190.0, 10.0], [230.0, 10.0], [200.0, 30.0]]]})
    assert "region.holes[0][1]" in str(e.value)
