"""MCAP logs: written atomically where `log=` says, and read back into a
result whose summary is the run's."""

from __future__ import annotations

import os

import numpy as np
import pytest

import coop

from conftest import scenario_path


@pytest.mark.parametrize("motion", [{}, {"targets.motion.kind": "random_walk", "targets.motion.sigma": 0.5}])
def test_target_arrays_round_trip_through_a_log(tmp_path, motion):
    out = tmp_path / "run.mcap"
    s = coop.load(scenario_path("search_engage"), motion)
    result = coop.run(s, seed=1, steps=320, log=out)
    back = coop.read_log(out)
    for name in s.variants:
        a, b = result[name], back[name]
        assert b.final == a.final
        # Targets are logged when they move or change, and held in between:
        # their positions come back exactly, every step.
        assert np.array_equal(b.target_tracks, a.target_tracks)
        for key in ["target_priority", "target_detected_step", "engagements"]:
            assert np.array_equal(b.arrays[key], a.arrays[key]), key
        # Each vehicle's own target map is not in the log (the team's is).
        assert b.target_map is None
    assert len(result["se1_e1_ec1"].engagements) > 0


def test_search_log_round_trips(tmp_path):
    out = tmp_path / "run.mcap"
    s = coop.load(scenario_path("low_uncertainty"))
    result = coop.run(s, seed=6, steps=30, log=out)
    assert result.log_path == str(out)
    assert out.is_file() and out.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["run.mcap"]
    back = coop.read_log(out)
    assert back.summary() == result.summary()
    assert (back.scenario, back.kind, back.seed, back.steps) == ("low_uncertainty", "search", 6, 30)
    assert back.variants == result.variants
    assert back.resolved_toml == result.resolved_toml
    topics = {c["topic"]: c for c in back.channels}
    assert topics["/cooperative/agents"]["count"] == 31
    assert topics["/cooperative/search_map"]["schema"] == "foxglove.Grid"
    for name in s.variants:
        a, b = result[name], back[name]
        assert b.final == a.final
        assert (b.trajectories == a.trajectories).all()
        assert np.allclose(b.headings, a.headings, atol=1e-12)
        # The log stores certainty in 8 bits.
        assert np.abs(b.final_map - a.final_map).max() <= 0.5 / 255 + 1e-12
        assert b.arrays["map_steps"].tolist() == [0, 5, 10, 15, 20, 25, 30]
        for k, col in a.series.items():
            assert np.array_equal(b.series[k], col, equal_nan=True)
    df = back.to_pandas()
    assert len(df) == 3 * 31


def test_swarm_log_round_trips(tmp_path):
    out = tmp_path / "swarm.mcap"
    result = coop.run(scenario_path("swarm_async"), steps=45, log=str(out))
    back = coop.read_log(str(out))
    assert back.summary() == result.summary()
    a, b = result["partial_gf"], back["partial_gf"]
    assert (b.positions == a.positions).all()
    assert (b.distances == a.distances).all()
    assert b.arrays["position_steps"].tolist() == list(range(46))


def test_log_path_must_be_writable(tmp_path):
    with pytest.raises(coop.LogError, match="does not exist"):
        coop.run(scenario_path("swarm_async"), steps=5, log=tmp_path / "missing" / "x.mcap")
    with pytest.raises(coop.LogError, match="directory"):
        coop.run(scenario_path("swarm_async"), steps=5, log=tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_bad_logs_raise_log_error(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\nnot really")
    with pytest.raises(coop.LogError) as e:
        coop.read_log(junk)
    assert isinstance(e.value, OSError) and isinstance(e.value, coop.CoopError)
    with pytest.raises(coop.LogError, match="cannot read"):
        coop.read_log(tmp_path / "absent.mcap")
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(coop.LogError):
        coop.read_log(empty)


def test_an_interrupted_run_leaves_no_file(tmp_path):
    import signal
    import threading

    out = tmp_path / "long.mcap"
    s = coop.load(scenario_path("high_uncertainty_5"))
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(coop.Interrupted) as e:
            coop.run(s, steps=200_000, log=out)
    finally:
        timer.cancel()
    assert isinstance(e.value, KeyboardInterrupt) and isinstance(e.value, coop.RunError)
    assert list(tmp_path.iterdir()) == []
