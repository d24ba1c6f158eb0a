"""Bad input raises an exception of coop's tree (never a crash), and a
`ScenarioError` names the key, its line, and says what the CLI says."""

from __future__ import annotations

import os
import pickle
import signal
import threading

import pytest

import coop

from conftest import scenario_path

GOOD = """kind = "swarm"
steps = 10

[swarm]
members = 3
"""


def test_the_tree():
    for cls in (coop.ScenarioError, coop.LogError, coop.RunError, coop.Interrupted):
        assert issubclass(cls, coop.CoopError)
        assert cls.__module__ == "coop"
    assert issubclass(coop.ScenarioError, ValueError)
    assert issubclass(coop.LogError, OSError)
    assert issubclass(coop.Interrupted, coop.RunError)
    assert issubclass(coop.Interrupted, KeyboardInterrupt)


@pytest.mark.parametrize(
    "text,path,line",
    [
        ('kind = "search"\nsteps = 3\n[region]\nwidth = 10.0\nheight = 10.0\nwidht = 3\n', "region.widht", 6),
        ('kind = "swarm"\nsteps = 10\n[swarm]\nmembers = "ten"\n[variants.a]\n', "swarm.members", 4),
        ('kind = "swarm"\nsteps = 10\n\n[variants.a]\nbeta = 0.5\n', "variants.a.beta", 5),
        ('kind = "submarine"\nsteps = 1\n', "kind", 1),
        ('kind = "swarm"\nsteps = = 3\n', "", 2),
    ],
)
def test_scenario_errors_name_the_key_and_line(text, path, line):
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(text)
    p = e.value.problems[0]
    assert (p.path, p.line, p.from_override) == (path, line, False)
    assert path in str(e.value)
    assert str(e.value).splitlines()[0] == str(p)


def test_messages_are_the_clis(run_cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('kind = "swarm"\nsteps = 0\n[swarm]\nmembers = 1\nradius = -1.0\n[variants.a]\nbound = 0\n')
    cli = run_cli("validate", str(bad), check=False)
    assert cli.returncode == 2
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(str(bad))
    expected = [line.removeprefix("error: ") for line in cli.stderr.splitlines()]
    assert str(e.value).splitlines() == expected
    assert len(e.value.problems) >= 3
    assert all(p.line is not None for p in e.value.problems)


def test_override_messages_are_the_clis(run_cli):
    path = scenario_path("low_uncertainty")
    cli = run_cli("validate", path, "--set", "vehicles.speed=fast", check=False)
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(path, {"vehicles.speed": "fast"})
    assert str(e.value).splitlines() == [line.removeprefix("error: ") for line in cli.stderr.splitlines()]
    p = e.value.problems[0]
    assert (p.path, p.line, p.from_override) == ("vehicles.speed", None, True)


def test_override_values_without_toml_form():
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(GOOD, {"swarm.members": None})
    assert e.value.problems[0].path == "swarm.members"
    assert e.value.problems[0].from_override
    with pytest.raises(coop.ScenarioError, match="swarm.radius"):
        coop.load(GOOD, {"swarm.radius": object()})
    with pytest.raises(coop.ScenarioError, match="integer range"):
        coop.load(GOOD, {"swarm.members": 2**70})
    with pytest.raises(TypeError):
        coop.load(GOOD, {1: 2})
    with pytest.raises(TypeError):
        coop.load(GOOD, [("swarm.members", 3)])


def test_python_values_become_toml():
    import numpy as np

    s = coop.load(
        GOOD + "[variants.a]\n",
        {
            "swarm.members": np.int64(4),
            "swarm.radius": np.float32(0.125),
            "initial.origin": np.array([1.0, 2.0]),
            "variants.a.asynchrony": "synchronous",
            "variants.b": {"bound": 3, "step": "g_a"},
        },
    )
    assert s.get("swarm.members") == 4
    assert s.get("swarm.radius") == 0.125
    assert s.get("initial.origin") == [1.0, 2.0]
    assert sorted(s.variants) == ["a", "b"]
    assert s.get("variants.b.step") == "g_a"
    assert s.overrides["swarm.members"] == "4"


def test_missing_file():
    with pytest.raises(coop.ScenarioError, match="cannot read scenario scenarios/nope.toml"):
        coop.load("scenarios/nope.toml")
    with pytest.raises(TypeError):
        coop.load(42)


def test_run_errors():
    with pytest.raises(coop.RunError, match="steps must be in 1"):
        coop.run(coop.load(GOOD + "[variants.a]\n"), steps=0)
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer \(got -1\)"):
        coop.run(coop.load(GOOD + "[variants.a]\n"), seed=-1)


def test_errors_pickle():
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(GOOD.replace("members = 3", "members = 0"))
    again = pickle.loads(pickle.dumps(e.value))
    assert type(again) is coop.ScenarioError and str(again) == str(e.value)
    assert again.problems == e.value.problems
    s = coop.load(scenario_path("low_uncertainty"), {"comms.period": 2})
    back = pickle.loads(pickle.dumps(s))
    assert back.resolved_toml == s.resolved_toml and back.path == s.path


def test_ctrl_c_stops_a_simulation():
    # As many steps as a scenario may have: a simulation never steps past
    # its scenario's, and this one must still be going when Ctrl-C comes.
    many = 100_000_000
    sim = coop.Simulation(coop.load(scenario_path("high_uncertainty_5"), {"steps": many}))
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.step(many)
    finally:
        timer.cancel()
    assert 0 < sim.step_index < many
    k = sim.step_index
    sim.step()
    assert sim.step_index == k + 1


def test_one_seed_domain(tmp_path):
    """Seeds are 0..2**63-1 everywhere: what a scenario can store, so every
    log coop writes loads again."""
    sc = coop.load(scenario_path("swarm_async"))
    for bad in (2**63, 2**64 - 1):
        with pytest.raises(ValueError, match="9223372036854775807"):
            coop.run(sc, seed=bad, steps=3)
        with pytest.raises(ValueError, match="9223372036854775807"):
            coop.Simulation(sc, seed=bad)
        with pytest.raises(ValueError, match="2\\*\\*63"):
            coop.sweep(sc, [bad], steps=3)
        with pytest.raises(coop.ScenarioError):
            sc.with_overrides({"seed": bad})
    sim = coop.Simulation(sc, seed=1)
    with pytest.raises(ValueError):
        sim.reset(seed=2**63)
    assert sim.seed == 1
    top = 2**63 - 1
    log = tmp_path / "x.mcap"
    r = coop.run(sc, seed=top, steps=3, log=log)
    back = coop.read_log(log)
    assert back.seed == top
    again = coop.run(back.load_scenario(), steps=3)
    assert again.seed == top
    assert again.summary() == r.summary()


def test_override_keys_index_arrays_and_deep_keys_are_refused():
    path = scenario_path("low_uncertainty")
    s = coop.load(path, {"vehicles.start.0": [30.0, 30.0, 45.0]})
    assert s.get("vehicles.start.0") == [30.0, 30.0, 45.0]
    with pytest.raises(coop.ScenarioError, match="at most 16 parts"):
        coop.load(path, {".".join(["a"] * 10_000): 1})
    with pytest.raises(coop.ScenarioError, match="did you mean `planner`") as e:
        coop.load(path, {"plannr.lookahead": 2})
    assert e.value.problems[0].path == "plannr.lookahead"
    assert e.value.problems[0].from_override


def test_runs_that_cannot_fit_are_refused_before_they_start():
    sc = coop.load(scenario_path("swarm_async"))
    with pytest.raises(coop.RunError, match="would hold about"):
        coop.run(sc, steps=100_000_000, max_memory=4 * 10**9)
    assert coop.run(sc, steps=5, max_memory=4 * 10**9).steps == 5


def _deep_list(n):
    v = 1.0
    for _ in range(n):
        v = [v]
    return v


def _deep_dict(n):
    v = 1.0
    for _ in range(n):
        v = {"a": v}
    return v


def _self_list():
    x = []
    x.append(x)
    return x


def _self_dict():
    d = {}
    d["a"] = d
    return d


@pytest.mark.parametrize("make", [_self_list, _self_dict, lambda: _deep_list(20_000), lambda: _deep_dict(20_000)])
@pytest.mark.parametrize("entry", ["load", "with_overrides", "sweep"])
def test_a_value_nested_too_deep_is_refused_naming_its_key(make, entry):
    # These used to overflow the stack: the conversion to TOML recursed
    # without a bound, and the interpreter died of SIGSEGV.
    path = scenario_path("low_uncertainty")
    overrides = {"vehicles.start": make()}
    with pytest.raises(ValueError) as e:
        if entry == "load":
            coop.load(path, overrides)
        elif entry == "with_overrides":
            coop.load(path).with_overrides(overrides)
        else:
            coop.sweep(path, [0], overrides=overrides, steps=1)
    assert isinstance(e.value, coop.ScenarioError)
    assert "vehicles.start" in str(e.value)
    assert "more than 16 deep" in str(e.value)
    assert e.value.problems[0].path == "vehicles.start"


def test_values_nested_as_deep_as_allowed_still_convert():
    # 16 levels convert (the engine then judges the value).
    with pytest.raises(coop.ScenarioError) as e:
        coop.load(scenario_path("low_uncertainty"), {"vehicles.start": _deep_list(16)})
    assert "deep" not in str(e.value)
    with pytest.raises(coop.ScenarioError, match="more than 16 deep"):
        coop.load(scenario_path("low_uncertainty"), {"vehicles.start": _deep_list(17)})


def _calls_with_unsigned_arguments():
    """(what, call, the argument it names): every public entry point that
    takes a count, an index, a seed or a byte size, with the value to give."""
    import coop.distributed

    sc = coop.load(scenario_path("high_uncertainty_5"), {"steps": 5})
    sim = coop.Simulation(sc)
    calls = [
        ("run seed", lambda v: coop.run(sc, seed=v), "seed"),
        ("run steps", lambda v: coop.run(sc, steps=v), "steps"),
        ("run threads", lambda v: coop.run(sc, threads=v), "threads"),
        ("run max_memory", lambda v: coop.run(sc, max_memory=v), "max_memory"),
        ("sweep steps", lambda v: coop.sweep(sc, [0], steps=v), "steps"),
        ("sweep threads", lambda v: coop.sweep(sc, [0], threads=v), "threads"),
        ("distributed steps", lambda v: coop.distributed.sweep(None, sc, [0], steps=v), "steps"),
        ("distributed threads", lambda v: coop.distributed.sweep(None, sc, [0], threads_per_task=v), "threads_per_task"),
        ("Simulation seed", lambda v: coop.Simulation(sc, seed=v), "seed"),
        ("reset", lambda v: sim.reset(v), "seed"),
        ("reset seed=", lambda v: sim.reset(seed=v), "seed"),
        ("step", lambda v: sim.step(v), "n"),
        ("step n=", lambda v: sim.step(n=v), "n"),
        ("vehicle_map", lambda v: sim.vehicle_map(v), "i (the vehicle)"),
    ]
    try:
        import coop.env as cenv
    except ImportError:
        return calls
    venv = cenv.VectorEnv(sc, 2, steps=5)
    calls += [
        ("VectorEnv max_memory", lambda v: cenv.VectorEnv(sc, 2, max_memory=v), "max_memory"),
        ("VectorEnv seed", lambda v: cenv.VectorEnv(sc, 2, seed=v), "seed"),
        ("VectorEnv threads", lambda v: cenv.VectorEnv(sc, 2, threads=v), "threads"),
        ("VectorEnv.reset", lambda v: venv.reset(seed=v), "seed"),
        ("VectorEnv.team_map", lambda v: venv.team_map(v), "i (the copy)"),
        ("VectorEnv.poses", lambda v: venv.poses(v), "i (the copy)"),
        ("parallel_env seed", lambda v: cenv.parallel_env(sc, seed=v), "seed"),
        ("parallel_env threads", lambda v: cenv.parallel_env(sc, threads=v), "threads"),
    ]
    return calls


def test_negative_counts_are_value_errors_naming_the_argument():
    # They used to be a nameless OverflowError ("can't convert negative
    # int to unsigned"), which `except ValueError` does not catch.
    for what, call, name in _calls_with_unsigned_arguments():
        for bad in (-1, -(2**70)):
            with pytest.raises(ValueError) as e:
                call(bad)
            assert str(e.value).startswith(name), (what, str(e.value))
            assert str(bad) in str(e.value), (what, str(e.value))


def test_counts_too_large_are_value_errors_naming_the_argument():
    for what, call, name in _calls_with_unsigned_arguments():
        with pytest.raises(ValueError) as e:
            call(2**70)
        assert name in str(e.value), (what, str(e.value))


def test_a_bool_is_not_a_count():
    # step(True) used to step once: True is an int to Python, not a count.
    sc = coop.load(scenario_path("high_uncertainty_5"), {"steps": 5})
    sim = coop.Simulation(sc)
    for call in (
        lambda: sim.step(True),
        lambda: sim.step(n=False),
        lambda: sim.reset(True),
        lambda: sim.vehicle_map(True),
        lambda: coop.Simulation(sc, seed=True),
        lambda: coop.run(sc, steps=True),
        lambda: coop.run(sc, threads=False),
        lambda: coop.sweep(sc, [0], steps=True),
    ):
        with pytest.raises(TypeError, match="must be an integer"):
            call()
    assert sim.step_index == 0
    import numpy as np

    sim.step(np.int64(2))
    assert sim.step_index == 2
    with pytest.raises(TypeError, match="n must be an integer"):
        sim.step(np.bool_(True))
    with pytest.raises(TypeError, match="n must be an integer"):
        sim.step(1.0)
