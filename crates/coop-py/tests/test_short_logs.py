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
