"""Results as numpy arrays: shapes as documented, and the same numbers as
the summary."""

from __future__ import annotations

import numpy as np
import pytest

import coop

from conftest import scenario_path


@pytest.fixture(scope="module")
def search():
    return coop.run(coop.load(scenario_path("low_uncertainty")), seed=2, steps=40)


@pytest.fixture(scope="module")
def swarm():
    return coop.run(coop.load(scenario_path("swarm_async")), seed=3, steps=70)


def test_search_arrays(search):
    s = search.load_scenario()
    n = s.get("vehicles.count")
    width, height, cell = s.get("region.width"), s.get("region.height"), s.get("region.cell_size")
    summary = search.summary()
    for name in search.variants:
        v = search[name]
        assert v.trajectories.shape == (n, 41, 2)
        assert v.trajectories.dtype == np.float64
        assert v.headings.shape == (n, 41)
        assert v.final_map.shape == (round(height / cell), round(width / cell))
        assert ((v.final_map >= 0) & (v.final_map <= 1)).all()
        assert ((v.trajectories[..., 0] >= 0) & (v.trajectories[..., 0] <= width)).all()
        assert v.positions is None and v.distances is None
        series = summary["variants"][name]["series"]
        assert v.series["step"].tolist() == series["step"]
        assert v.series["step"].dtype == np.int64
        assert v.series["uncertainty_pct"].tolist() == series["uncertainty_pct"]
        assert v.metric("target_gain_pct").tolist() == series["target_gain_pct"]
        assert v.final == summary["variants"][name]["final"]
        # Vehicles move mu * T_m = 2 per step.
        step = np.linalg.norm(np.diff(v.trajectories, axis=1), axis=2)
        assert np.allclose(step, 2.0)
    assert search.finals() == {k: summary["variants"][k]["final"] for k in search.variants}


def test_a_priori_map_is_the_start_of_the_team_map(search):
    prior = search.a_priori_map()
    sim = coop.Simulation(search.load_scenario(), seed=search.seed)
    assert (prior == sim.team_map).all()
    # The target prior: certainty 1 - p, lowest at the centres (row = y, col = x).
    assert prior[50, 50] < 0.01 and prior[100, 150] < 0.01 and prior[0, 199] > 0.99


def test_target_arrays_and_metrics():
    text = open(scenario_path("low_uncertainty")).read()
    text = text.replace(
        "[variants.",
        '[targets]\np_d = 1.0\np_fa = 0.0\ndraw = { count = 4, priority = [2, 2] }\n\n[variants.',
        1,
    )
    r = coop.run(coop.load(text), seed=4, steps=30)
    s = r.load_scenario()
    n = s.get("vehicles.count")
    rows = round(s.get("region.height") / s.get("region.cell_size"))
    cols = round(s.get("region.width") / s.get("region.cell_size"))
    for name in r.variants:
        v = r[name]
        assert v.target_map.shape == (n, rows, cols)
        assert ((v.target_map >= 0) & (v.target_map <= 1)).all()
        assert v.target_tracks.shape == (4, 31, 2)
        # Static targets stay put.
        assert (v.target_tracks == v.target_tracks[:, :1]).all()
        assert (v.arrays["target_priority"] == 2).all()
        detected = v.final["targets_detected"]
        assert detected == int((v.arrays["target_detected_step"] >= 0).sum())
        assert v.series["targets_detected"][-1] == detected
        # A perfect sensor: every reported target's cell is certain in the
        # map of some vehicle, and nothing else is.
        assert v.final["false_alarms"] == 0
        certain = v.target_map.max(axis=0) == 1.0
        assert int(certain.sum()) == len(
            {(int(y), int(x)) for x, y in v.target_tracks[v.arrays["target_detected_step"] >= 0, 0]}
        )
    assert v.engagements.shape == (0, 4)
    plain = coop.run(coop.load(scenario_path("low_uncertainty")), seed=4, steps=5)
    v = plain[plain.variants[0]]
    assert v.target_map is None and v.target_tracks is None
    assert v.final["targets_detected"] == 0 and v.final["first_detection_step"] is None
    assert v.final["targets_engaged"] == 0 and v.final["vehicles_lost"] == 0
    assert v.final["duplicate_engagements"] == 0 and v.final["fuel_left_min"] is None
    assert v.engagements is None


def test_engagements_of_the_engagement_scenario():
    r = coop.run(coop.load(scenario_path("search_engage")), seed=1)
    assert r.variants == ["search_only", "se1", "se1_e1", "se1_e1_ec1"]
    for name in r.variants:
        v = r[name]
        e = v.engagements
        f = v.final
        real = e[e[:, 3] >= 0]
        # Each engagement of a real target is its first or a duplicate.
        assert len(real) == f["targets_engaged"] + f["duplicate_engagements"]
        assert len({int(t) for t in real[:, 3]}) == f["targets_engaged"]
        # A vehicle engages once and then stops: it does not move again.
        for step, vehicle, _, _ in e:
            tr = v.trajectories[int(vehicle), int(step):]
            assert (tr == tr[0]).all()
        # Without E1 nobody engages; fuel then runs out for all.
        if "e1" not in name:
            assert len(e) == 0 and f["vehicles_lost"] == 5
        assert v.series["vehicles_lost"][-1] == f["vehicles_lost"]
        assert v.series["duplicate_engagements"][-1] == f["duplicate_engagements"]


def test_swarm_arrays(swarm):
    s = swarm.load_scenario()
    n, m = s.get("swarm.members"), s.get("swarm.dimensions")
    v = swarm["partial_gf"]
    assert v.positions.shape == (n, 71, m)
    assert v.distances.shape == (n - 1, 71)
    rows = v.series["distances"]
    assert rows.shape == (71, n - 1)
    assert (v.distances == rows.T).all()
    assert v.distances.T.tolist() == swarm.summary()["variants"]["partial_gf"]["series"]["distances"]
    # Line topology: link i joins member i + 1 to member i.
    d = np.linalg.norm(v.positions[1:] - v.positions[:-1], axis=2)
    assert np.allclose(d, v.distances)
    assert v.trajectories is None and v.final_map is None
    with pytest.raises(coop.CoopError):
        swarm.a_priori_map()


def test_pandas_frames(search, swarm):
    df = search.to_pandas()
    assert list(df.columns) == [
        "variant",
        "step",
        "uncertainty_pct",
        "target_gain_pct",
        "overlap_pct",
        "targets_detected",
        "false_alarms",
        "targets_engaged",
        "duplicate_engagements",
        "fuel_left_min",
        "vehicles_lost",
    ]
    # The series follow the metric table's order, as the final metrics do.
    assert [c for c in df.columns[2:]] == [k for k in search["cooperative"].final if k in df.columns]
    assert len(df) == 3 * 41
    assert df[df.variant == "cooperative"].uncertainty_pct.tolist() == search["cooperative"].series["uncertainty_pct"].tolist()
    fin = search.final_to_pandas()
    assert fin.variant.tolist() == search.variants
    sw = swarm["partial_gf"].to_pandas()
    assert [c for c in sw.columns if c.startswith("distances_")] == [f"distances_{i}" for i in range(1, 10)]
    assert sw["distances_3"].tolist() == swarm["partial_gf"].distances[2].tolist()


def test_unknown_variant_is_a_key_error(search):
    with pytest.raises(KeyError, match="cooperative"):
        search["nope"]
    assert "cooperative" in search and "nope" not in search
    assert [v.name for v in search] == search.variants
