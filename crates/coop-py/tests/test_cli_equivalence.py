"""`coop.run(...).summary()` is exactly the object `coop run --json` prints,
for search and swarm scenarios, with and without overrides and seeds."""

from __future__ import annotations

import json

import pytest

import coop

from conftest import scenario_path

CASES = [
    # (scenario, seed or None for the scenario's, steps, overrides)
    ("low_uncertainty", 3, 25, {}),
    ("low_uncertainty", None, 20, {"planner.lookahead": 2, "comms.period": 3}),
    ("high_uncertainty_2", 7, 40, {}),
    ("high_uncertainty_5", None, 30, {"variants.cooperative.weights": [0.2, 0.3, 0.5]}),
    ("swarm_async", 2, 80, {}),
    ("swarm_async", None, 60, {"variants.partial_gf.bound": 3, "swarm.members": 6}),
    ("swarm_formation", 5, 50, {}),
]


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v)


@pytest.mark.parametrize("name,seed,steps,overrides", CASES)
def test_summary_equals_cli_json(run_cli, name, seed, steps, overrides):
    path = scenario_path(name)
    args = ["run", path, "--json", "--steps", str(steps)]
    if seed is not None:
        args += ["--seed", str(seed)]
    for k, v in overrides.items():
        args += ["--set", f"{k}={_toml(v)}"]
    cli = json.loads(run_cli(*args).stdout)
    result = coop.run(coop.load(path, overrides), seed=seed, steps=steps)
    assert result.summary() == cli
    # Not vacuous: the summary carries every variant's series.
    assert set(cli["variants"]) == set(coop.load(path).variants)
    assert len(cli["variants"][result.variants[0]]["series"]["step"]) == steps + 1


def test_default_seed_is_the_scenarios(run_cli):
    path = scenario_path("swarm_async")
    scenario = coop.load(path)
    assert scenario.seed == 1
    result = coop.run(scenario, steps=30)
    assert result.seed == scenario.seed
    assert result.summary() == json.loads(run_cli("run", path, "--json", "--steps", "30").stdout)
    assert result.summary() != coop.run(scenario, seed=0, steps=30).summary()


def test_run_takes_a_path_or_text_as_the_cli_does(run_cli):
    path = scenario_path("low_uncertainty")
    from_path = coop.run(path, seed=1, steps=10).summary()
    assert from_path == json.loads(run_cli("run", path, "--json", "--seed", "1", "--steps", "10").stdout)
    with open(path) as f:
        text = f.read()
    assert coop.run(text, seed=1, steps=10).summary() == from_path


def test_threads_do_not_change_results():
    s = coop.load(scenario_path("low_uncertainty"))
    one = coop.run(s, seed=4, steps=30, threads=1)
    two = coop.run(s, seed=4, steps=30, threads=2)
    assert one.summary() == two.summary()
    for name in s.variants:
        assert (one[name].trajectories == two[name].trajectories).all()
