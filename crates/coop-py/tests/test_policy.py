"""Your own policy: `Simulation.observe()` shows what the deciding vehicles
see, `Simulation.step(actions)` flies the moves chosen, and a policy object
(`decide(observation) -> actions`) drives a variant in `coop.run` or a
`Simulation`. A policy taking the planner's argmax reproduces the planner
bit for bit."""

from __future__ import annotations

import os
import signal
import threading

import numpy as np
import pytest

import coop

from conftest import run_child, scenario_path

FIVE = scenario_path("high_uncertainty_5")


def short(steps: int = 200, **overrides) -> coop.Scenario:
    return coop.load(FIVE, overrides={"steps": steps, **overrides})


class Argmax:
    """The planner's choice: the feasible candidate with the largest
    J = sum_t w[t] * terms[t] (summed left to right from t = 0), exact ties
    to the smaller |turn|, then the earlier index; -1 where none is
    feasible."""

    def __init__(self) -> None:
        self.calls = 0

    def decide(self, obs: coop.Observation) -> np.ndarray:
        self.calls += 1
        w, terms, feasible = obs.weights, obs.terms, obs.feasible
        acc = 0.0
        for t in range(len(obs.term_names)):
            acc = acc + w[:, None, t] * terms[:, :, t]
        j = np.where(feasible, acc, -np.inf)
        tied = feasible & (j == j.max(axis=1, keepdims=True))
        turn = np.where(tied, np.abs(obs.turn), np.inf)
        pick = tied & (turn == turn.min(axis=1, keepdims=True))
        actions = pick.argmax(axis=1)  # the first True: the earlier index
        actions[~feasible.any(axis=1)] = -1
        return actions


class Own:
    """Leaves every vehicle to the variant's own strategy."""

    def __init__(self, as_array: bool = False) -> None:
        self.as_array = as_array

    def decide(self, obs: coop.Observation):
        k = len(obs.vehicles)
        return np.full(k, -1, dtype=np.int32) if self.as_array else [-1] * k


def same_variant(a: coop.Variant, b: coop.Variant) -> None:
    assert a.final == b.final
    assert np.array_equal(a.trajectories, b.trajectories)
    assert np.array_equal(a.headings, b.headings)
    assert np.array_equal(a.final_map, b.final_map)
    for k in a.series:
        assert np.array_equal(a.series[k], b.series[k], equal_nan=True), k


# An edge start: vehicle 1 flies toward the top wall, 3 units from it, so
# only its hardest right turn is feasible.
EDGE = """
kind = "search"
steps = 5
[region]
width = 100.0
height = 100.0
[vehicles]
count = 2
start = [[50.0, 50.0, 0.0], [50.0, 97.0, 60.0]]
[variants.standard]
strategy = "zamboni"
[variants.cooperative]
strategy = "planner"
"""


# a. The argmax of J is the planner, bit for bit.


def test_argmax_policy_reproduces_the_planner_in_run():
    sc = short()
    assert sc.get("variants.cooperative.strategy") == "planner"
    base = coop.run(sc)
    policy = Argmax()
    driven = coop.run(sc, policies={"cooperative": policy})
    assert policy.calls == 200
    same_variant(base["cooperative"], driven["cooperative"])
    # The other variants run as ever.
    for name in ("standard", "random"):
        same_variant(base[name], driven[name])
    assert driven.summary() == base.summary()


def test_argmax_policy_reproduces_the_planner_in_a_simulation():
    sc = short()
    v = coop.run(sc)["cooperative"]
    sim = coop.Simulation(sc, "cooperative", policy=Argmax())
    assert sim.policy is not None
    k = 0
    while not sim.done:
        sim.step()
        k += 1
        assert np.array_equal(sim.positions, v.trajectories[:, k])
        assert np.array_equal(sim.poses[:, 2], v.headings[:, k])
    assert k == 200 and sim.step_index == 200
    assert np.array_equal(sim.team_map, v.final_map)
    assert sim.metrics() == v.final


def test_argmax_actions_step_by_step_reproduce_the_planner():
    sc = short(60)
    v = coop.run(sc)["cooperative"]
    sim = coop.Simulation(sc, "cooperative")
    argmax = Argmax()
    sim.step(20)  # as coop run would
    for k in range(21, 61):
        sim.step(argmax.decide(sim.observe()))  # positional actions
        assert np.array_equal(sim.positions, v.trajectories[:, k])
    assert sim.metrics() == v.final


def test_many_policies_run_in_parallel():
    sc = short(100)
    base = coop.run(sc)
    for threads in (1, 3):
        r = coop.run(
            sc,
            threads=threads,
            policies={"cooperative": Argmax(), "standard": Own(), "random": Own(True)},
        )
        same_variant(base["cooperative"], r["cooperative"])
    # Driven, the baselines plan planner.lookahead ahead: a policy of -1
    # flies them by their own strategy, but not on coop run's path.
    assert r["standard"].trajectories.shape == base["standard"].trajectories.shape


# b. -1 leaves the move to the variant's strategy.


@pytest.mark.parametrize("as_array", [False, True])
def test_minus_one_is_the_planner(as_array):
    sc = short()
    base = coop.run(sc)["cooperative"]
    same_variant(base, coop.run(sc, policies={"cooperative": Own(as_array)})["cooperative"])
    sim = coop.Simulation(sc, "cooperative", policy=Own(as_array))
    sim.step(200)
    assert np.array_equal(sim.positions, base.trajectories[:, -1])
    plain = coop.Simulation(sc, "cooperative")
    for _ in range(200):
        plain.step(actions=[-1] * 5)
    assert np.array_equal(plain.positions, base.trajectories[:, -1])
    assert plain.metrics() == base.final


def test_observing_changes_nothing():
    sc = short(40)
    r = coop.run(sc)
    for name in sc.variants:
        sim = coop.Simulation(sc, name)
        for k in range(1, 41):
            sim.observe()
            sim.observe()
            sim.step()
            assert np.array_equal(sim.positions, r[name].trajectories[:, k])
        assert sim.metrics() == r[name].final


# c. Bad actions: ValueError naming the step and vehicle; nothing changes.


def bad_step(sim: coop.Simulation, actions, *, vehicle=None, **kw) -> str:
    k = sim.step_index
    before = sim.poses.copy()
    with pytest.raises(ValueError) as e:
        sim.step(actions=actions, **kw)
    msg = str(e.value)
    assert "vehicle" in msg and f"step {k}" in msg, msg
    if vehicle is not None:
        assert f"vehicle {vehicle}" in msg, msg
    assert sim.step_index == k and np.array_equal(sim.poses, before)
    return msg


def test_bad_actions():
    sim = coop.Simulation(short(), "cooperative")
    sim.step(3)
    obs = sim.observe()
    k, m = obs.feasible.shape
    assert bad_step(sim, [0] * (k - 1)).startswith("step 3: 4 actions for 5")
    assert "not a candidate index" in bad_step(sim, [m] + [-1] * (k - 1), vehicle=0)
    bad_step(sim, [-1, -1, -2, -1, -1], vehicle=2)
    assert "dtype float64" in bad_step(sim, np.zeros(k))
    assert "not an integer" in bad_step(sim, [-1, 1.0, -1, -1, -1], vehicle=1)
    bad_step(sim, [-1, -1, -1, True, -1], vehicle=3)
    bad_step(sim, [-1, -1, -1, -1, 2**70], vehicle=4)
    bad_step(sim, np.ones((k, 1), dtype=np.int64))
    bad_step(sim, "01210")
    with pytest.raises(ValueError, match="not both"):
        sim.step(n=2, actions=[-1] * k)
    # Integer arrays of any width, lists and tuples are actions.
    sim.step(np.ones(k, dtype=np.int32))
    sim.step(actions=tuple(np.ones(k, dtype=np.int64)))
    sim.step(n=1, actions=[1] * k)
    assert sim.step_index == 6


def test_infeasible_candidate():
    for variant in ("standard", "cooperative"):
        sim = coop.Simulation(coop.load(EDGE), variant)
        obs = sim.observe()
        assert obs.feasible[0].all() and obs.feasible[1].tolist() == [True, False, False]
        assert np.isnan(obs.terms[1, 1:]).all() and np.isnan(obs.raw_terms[1, 1:]).all()
        msg = bad_step(sim, [1, 2], vehicle=1)
        assert "not feasible" in msg and "feasible: [0]" in msg
        sim.step([1, 0])


def test_bad_actions_from_a_policy():
    class Off:
        def decide(self, obs):
            return [obs.feasible.shape[1]] * len(obs.vehicles)

    class Floats:
        def decide(self, obs):
            return np.zeros(len(obs.vehicles))

    sc = short(20)
    for policy, what in ((Off(), "not a candidate index"), (Floats(), "dtype float64")):
        with pytest.raises(ValueError) as e:
            coop.run(sc, policies={"cooperative": policy})
        msg = str(e.value)
        assert not isinstance(e.value, coop.CoopError)
        assert "variant `cooperative`" in msg and "step 0" in msg and "vehicle" in msg, msg
        assert what in msg
        sim = coop.Simulation(sc, "cooperative", policy=policy)
        with pytest.raises(ValueError, match=what) as e:
            sim.step()
        assert "step 0" in str(e.value) and "vehicle" in str(e.value)
        assert sim.step_index == 0


# d. A policy that raises: coop.RunError from its exception.


class Boom:
    def decide(self, obs):
        if obs.step == 3:
            raise ZeroDivisionError("boom at 3")
        return [-1] * len(obs.vehicles)


def test_a_policy_that_raises():
    sc = short(20)
    with pytest.raises(coop.RunError) as e:
        coop.run(sc, policies={"cooperative": Boom()})
    assert not isinstance(e.value, coop.Interrupted)
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    assert str(e.value.__cause__) == "boom at 3"
    assert "variant `cooperative`" in str(e.value) and "step 3" in str(e.value)
    assert "ZeroDivisionError" in str(e.value)
    sim = coop.Simulation(sc, "cooperative", policy=Boom())
    with pytest.raises(coop.RunError) as e:
        sim.step(10)
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    assert sim.step_index == 3
    sim.step(actions=[-1] * 5)  # the simulation is still good
    assert sim.step_index == 4


def test_policies_argument_checks():
    sc = short(5)
    with pytest.raises(ValueError, match="cooperative, standard, random"):
        coop.run(sc, policies={"nope": Own()})
    with pytest.raises(TypeError, match="decide"):
        coop.run(sc, policies={"cooperative": object()})
    with pytest.raises(TypeError, match="dict"):
        coop.run(sc, policies=[Own()])
    with pytest.raises(TypeError, match="decide"):
        coop.Simulation(sc, policy=42)
    swarm = coop.load(scenario_path("swarm_async"))
    with pytest.raises(ValueError, match="swarm"):
        coop.run(swarm, steps=5, policies={"partial_gf": Own()})
    with pytest.raises(ValueError, match="swarm"):
        coop.Simulation(swarm, policy=Own())
    assert coop.run(sc, policies={}).summary() == coop.run(sc).summary()


def test_a_policy_may_read_its_simulation_but_not_step_it():
    sc = short(10)

    class Reader:
        def __init__(self):
            self.sim = None

        def decide(self, obs):
            assert np.array_equal(self.sim.poses, self.sim.poses)
            assert self.sim.step_index == obs.step
            return [-1] * len(obs.vehicles)

    reader = Reader()
    sim = coop.Simulation(sc, "cooperative", policy=reader)
    reader.sim = sim
    sim.step(10)
    assert sim.done

    class Stepper(Reader):
        def decide(self, obs):
            self.sim.step(actions=[-1] * len(obs.vehicles))
            return [-1] * len(obs.vehicles)

    stepper = Stepper()
    sim = coop.Simulation(sc, "cooperative", policy=stepper)
    stepper.sim = sim
    # Refused at the call inside decide (tests/test_threads.py has more).
    with pytest.raises(RuntimeError, match=r"Simulation.step\(\) was called from inside its policy's decide\(\)"):
        sim.step()
    assert sim.step_index == 0


# e. done and reset.


def test_done_and_reset():
    sc = short(30)
    sim = coop.Simulation(sc, "cooperative")
    assert not sim.done
    sim.step(30)
    assert sim.done and sim.step_index == 30
    end = sim.positions.copy()
    with pytest.raises(coop.CoopError, match=r"30 steps are done; reset\(\) to start again"):
        sim.step()
    with pytest.raises(coop.CoopError, match="done"):
        sim.step([-1] * 5)
    sim.observe()  # looking is fine
    sim.step(0)
    assert sim.step_index == 30
    sim.reset()
    assert sim.step_index == 0 and not sim.done and sim.seed == sc.seed
    start = sim.positions.copy()
    with pytest.raises(coop.CoopError, match="only 30 of the scenario's 30 steps remain"):
        sim.step(31)
    assert sim.step_index == 0
    sim.step(30)
    assert np.array_equal(sim.positions, end)
    sim.reset(seed=5)
    assert sim.seed == 5 and sim.step_index == 0
    assert not np.array_equal(sim.positions, start)  # start jitter
    assert np.array_equal(sim.positions, coop.Simulation(sc, "cooperative", seed=5).positions)
    sim.step(30)
    assert np.array_equal(sim.positions, coop.run(sc, seed=5)["cooperative"].trajectories[:, -1])
    sim.reset()  # the current seed
    assert sim.seed == 5


def test_reset_keeps_the_policy():
    sc = short(25)
    policy = Argmax()
    sim = coop.Simulation(sc, "cooperative", policy=policy)
    sim.step(25)
    first = sim.positions.copy()
    sim.reset()
    assert sim.policy is policy
    sim.step(25)
    assert np.array_equal(sim.positions, first) and policy.calls == 50


def test_swarm_done():
    sc = coop.load(scenario_path("swarm_async"), {"steps": 12})
    sim = coop.Simulation(sc)
    sim.step(12)
    assert sim.done
    with pytest.raises(coop.CoopError, match="done"):
        sim.step()
    sim.reset()
    assert sim.step_index == 0 and not sim.done


# f. strategy = "external": only with a policy.


def test_external_variant():
    ext = short(100, **{"variants.cooperative.strategy": "external"})
    with pytest.raises(coop.RunError, match="external") as e:
        coop.run(ext)
    assert "policies=" in str(e.value)
    r = coop.run(ext, policies={"cooperative": Argmax()})
    # With the planner's argmax the external variant flies the planner.
    same_variant(r["cooperative"], coop.run(short(100))["cooperative"])
    sim = coop.Simulation(ext, "cooperative")
    with pytest.raises(coop.RunError, match="external"):
        sim.step()
    msg = bad_step(sim, [-1] * 5, vehicle=0)
    assert "external" in msg
    sim.step(Argmax().decide(sim.observe()))
    sim = coop.Simulation(ext, "cooperative", policy=Argmax())
    sim.step(100)
    assert np.array_equal(sim.positions, r["cooperative"].trajectories[:, -1])


# g. What an observation holds.


def test_observation_arrays():
    sc = short(50)
    sim = coop.Simulation(sc, "cooperative")
    n = sc.get("vehicles.count")
    m = sc.get("vehicles.headings")
    for _ in range(10):
        obs = sim.observe()
        assert isinstance(obs, coop.Observation)
        assert obs.step == sim.step_index
        t = len(obs.term_names)
        assert obs.term_names == ["S1", "S2", "C1"]
        assert obs.vehicles.dtype == np.int64 and obs.vehicles.tolist() == list(range(n))
        assert obs.pose.shape == (n, 3)
        assert obs.candidates.shape == (n, m, 3)
        assert obs.turn.shape == (n, m)
        assert obs.feasible.shape == (n, m) and obs.feasible.dtype == np.bool_
        assert obs.raw_terms.shape == (n, m, t) and obs.terms.shape == (n, m, t)
        assert obs.weights.shape == (n, t) and obs.force.shape == (n, 2)
        assert np.array_equal(obs.weights, np.tile(sc.get("planner.weights"), (n, 1)))
        # The planner chooses from the end of its plan, p(k + q).
        assert np.array_equal(obs.pose, sim.plans[:, -1])
        # Turns are in turn order, within the turn limit.
        limit = np.radians(sc.get("vehicles.turn_limit_deg"))
        assert np.allclose(obs.turn, np.linspace(-limit, limit, m))
        step = np.linalg.norm(obs.candidates[..., :2] - obs.pose[:, None, :2], axis=2)
        assert np.allclose(step, sc.get("vehicles.speed"))
        f = obs.feasible
        assert not np.isnan(obs.terms[f]).any() and np.isnan(obs.terms[~f]).all()
        for name in ("S1", "S2"):
            x = obs.terms[..., obs.term_names.index(name)]
            assert ((x[f] >= 0) & (x[f] <= 1)).all()
        s1 = obs.terms[..., 0]
        for i in range(n):
            top = s1[i][f[i]].max()
            assert top == 1.0 or (s1[i][f[i]] == 0).all()
        sim.step()
    assert repr(obs).startswith("Observation(step=9, vehicles=5, candidates=3")
    with pytest.raises(ValueError):
        obs.terms[0, 0, 0] = 2.0
    with pytest.raises(AttributeError):
        obs.step = 3  # type: ignore[misc]
    # A baseline without a plan chooses from p(k).
    zamboni = coop.Simulation(sc, "standard")
    zamboni.step(5)
    assert np.array_equal(zamboni.observe().pose, zamboni.poses)


def test_observe_is_for_search():
    swarm = coop.Simulation(coop.load(scenario_path("swarm_async")))
    with pytest.raises(coop.CoopError, match="search"):
        swarm.observe()
    with pytest.raises(coop.CoopError, match="search"):
        swarm.step([0, 1])


# Ctrl-C while a Python policy drives.


def interrupt_soon():
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_stops_a_policy_simulation():
    sim = coop.Simulation(short(100_000_000), "cooperative", policy=Own())
    timer = interrupt_soon()
    try:
        with pytest.raises(coop.Interrupted):
            sim.step(100_000_000)
    finally:
        timer.cancel()
    k = sim.step_index
    assert 0 < k < 100_000_000
    sim.step()
    assert sim.step_index == k + 1


def test_ctrl_c_stops_a_policy_run():
    timer = interrupt_soon()
    try:
        with pytest.raises(coop.Interrupted):
            # Interrupted long before the memory it would need.
            coop.run(short(100_000_000), policies={"cooperative": Own()}, max_memory=10**15)
    finally:
        timer.cancel()


def test_a_python_policy_on_a_lossy_relaying_channel_reproduces_the_planner():
    # Loss, jitter, a range limit and relaying on 400 x 400 (more
    # vehicle-cells than dense maps are kept for): the ledger holds what each
    # vehicle knows, and a numpy policy reading it decides as the planner.
    sc = short(
        120,
        **{
            "region.width": 400.0,
            "region.height": 400.0,
            "comms.loss": 0.3,
            "comms.delay_jitter": 2,
            "comms.range": 60.0,
            "comms.relay": 1,
        },
    )
    v = coop.run(sc)["cooperative"]
    assert v.final["bytes_sent"] > 0
    sim = coop.Simulation(sc, "cooperative", policy=Argmax())
    sim.step(120)
    assert np.array_equal(sim.positions, v.trajectories[:, 120])
    assert sim.metrics() == v.final
    # Each vehicle's own map: what it sensed and heard, never more than the
    # team's, and not all the same (messages were lost).
    maps = sim.vehicle_maps
    assert maps.shape[0] == 5
    assert (maps <= sim.team_map + 1e-12).all()
    assert any(not np.array_equal(maps[0], maps[i]) for i in range(1, 5))


class CtrlC:
    """Raises KeyboardInterrupt at step 2, as Ctrl-C inside decide does."""

    def decide(self, obs):
        if obs.step == 2:
            raise KeyboardInterrupt
        return [-1] * len(obs.vehicles)


def test_ctrl_c_inside_decide_is_interrupted_in_run_and_simulation():
    # coop.run used to say coop.RunError ("decide raised KeyboardInterrupt()"),
    # where Simulation.step said coop.Interrupted.
    sc = short(20)
    with pytest.raises(coop.Interrupted) as e:
        coop.run(sc, policies={"cooperative": CtrlC()})
    assert type(e.value.__cause__) is KeyboardInterrupt
    sim = coop.Simulation(sc, "cooperative", policy=CtrlC())
    with pytest.raises(coop.Interrupted) as e:
        sim.step(10)
    assert type(e.value.__cause__) is KeyboardInterrupt
    assert sim.step_index == 2


def test_ctrl_c_stops_a_run_whose_policy_is_busy_in_python():
    # decide runs on the engine's threads, where Python never sees the
    # signal: Ctrl-C used to wait for it to return, here forever. A child,
    # so a regression fails instead of hanging the suite.
    out = run_child(
        f"""
        import os, signal, threading
        import coop

        # As an interactive session has it, even if started with SIGINT ignored.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        started = threading.Event()

        class Busy:
            def decide(self, obs):
                started.set()
                while True:  # pure Python, never returning
                    pass

        def ctrl_c():
            assert started.wait(120)
            os.kill(os.getpid(), signal.SIGINT)

        threading.Thread(target=ctrl_c, daemon=True).start()
        sc = coop.load({FIVE!r}, {{"steps": 50}})
        try:
            coop.run(sc, policies={{"cooperative": Busy()}}, threads=2)
        except coop.Interrupted:
            print("interrupted")
        # The interpreter is fine afterwards.
        assert coop.run(sc, steps=3).steps == 3
        print("ok")
        """
    )
    assert out.split() == ["interrupted", "ok"]
