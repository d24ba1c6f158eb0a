"""Every shipped scenario's short log, written by the CLI, reads back in
Python with the run's summary (robustness.toml's losses at steps 500 and
1000 made a 20-step log unreadable)."""

from __future__ import annotations

import json

import pytest

import coop

from conftest import SCENARIOS


@pytest.mark.parametrize("path", sorted(p.name for p in SCENARIOS.glob("*.toml")))
def test_a_20_step_log_of_every_shipped_scenario_reads_back(tmp_path, run_cli, path):
    out = tmp_path / "run.mcap"
    ran = run_cli("run", f"scenarios/{path}", "--steps", "20", "--json", "-o", str(out))
    back = coop.read_log(out)
    assert back.summary() == json.loads(ran.stdout)


def test_robustness_episodes_of_5_steps_are_logged_and_read_back(tmp_path):
    pytest.importorskip("gymnasium")
    import coop.env as cenv

    path = "scenarios/robustness.toml"
    env = cenv.parallel_env(path, steps=5, log_dir=tmp_path)
    env.reset(seed=1)
    while env.agents:
        env.step({a: 1 for a in env.agents})
    env.close()
    logs = sorted(tmp_path.glob("*.mcap"))
    assert len(logs) == 1
    assert coop.read_log(logs[0])[env.variant].trajectories.shape[1] == 6
