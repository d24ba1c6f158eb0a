"""Several Python threads on one object, and policies that call back into
the simulation they decide for: every such call either waits its turn
(`VectorEnv`, `parallel_env`) or is refused with a `RuntimeError` (a
`Simulation`), never a hang, a `PanicException` or an error that grows
with each level of recursion.

A deadlock would hang this process with the GIL held, beyond any
`join(timeout)`: those cases run in a child interpreter with a timeout."""

from __future__ import annotations

import threading

import pytest

import coop

from conftest import run_child, scenario_path

FIVE = scenario_path("high_uncertainty_5")


# 1. VectorEnv and parallel_env: callers wait their turn.


def test_two_threads_on_one_vector_env_take_turns():
    pytest.importorskip("gymnasium")
    out = run_child(
        f"""
        import threading
        import numpy as np
        import coop.env as cenv

        env = cenv.VectorEnv({FIVE!r}, 2, seed=0, steps=1000)
        env.reset()
        errors = []

        def trainer():
            try:
                for _ in range(150):
                    env.step(np.ones((2, 5), dtype=np.int64))
            except BaseException as e:
                errors.append(repr(e))

        def monitor():
            try:
                for _ in range(300):
                    assert env.team_map(0).shape == (200, 200)
                    assert env.poses(1).shape == (5, 3)
            except BaseException as e:
                errors.append(repr(e))

        threads = [threading.Thread(target=f, daemon=True) for f in (trainer, trainer, monitor)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        assert not any(t.is_alive() for t in threads), "a thread is stuck"
        assert not errors, errors
        # Every step of both trainers happened, once each.
        _, _, _, _, info = env.step(np.ones((2, 5), dtype=np.int64))
        print(info["step"].tolist())
        """
    )
    assert out.split() == ["[301,", "301]"]


def test_two_threads_on_one_parallel_env_take_turns():
    pytest.importorskip("pettingzoo")
    out = run_child(
        f"""
        import threading
        import coop.env as cenv

        env = cenv.parallel_env({FIVE!r}, steps=1000)
        env.reset(seed=0)
        errors = []

        def trainer():
            try:
                for _ in range(200):
                    env.step({{a: 1 for a in env.possible_agents}})
            except BaseException as e:
                errors.append(repr(e))

        def monitor():
            try:
                for _ in range(400):
                    assert env.state().shape == (200, 200)
            except BaseException as e:
                errors.append(repr(e))

        threads = [threading.Thread(target=f, daemon=True) for f in (trainer, monitor)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        assert not any(t.is_alive() for t in threads), "a thread is stuck"
        assert not errors, errors
        _, _, _, _, infos = env.step({{a: 1 for a in env.possible_agents}})
        print(infos["vehicle_0"]["step"])
        """
    )
    assert out.split() == ["201"]


# 4. A Simulation: a second caller is refused with a RuntimeError.


def test_a_second_thread_stepping_a_simulation_gets_a_runtime_error():
    sim = coop.Simulation(coop.load(FIVE, {"steps": 100_000}))
    done = {"A": 0, "B": 0}
    refused = []
    other = []

    def stepper(name):
        for _ in range(300):
            try:
                sim.step(3)
                done[name] += 3
            except RuntimeError as e:
                refused.append(str(e))
            except BaseException as e:  # PanicException is a BaseException
                other.append(repr(e))

    threads = [threading.Thread(target=stepper, args=(n,), daemon=True) for n in ("A", "B")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not any(t.is_alive() for t in threads)
    assert not other, other[:3]
    # Each step runs with the GIL released: the other thread finds it busy.
    assert refused
    assert all("another thread" in m for m in refused), refused[:3]
    # Every step that was not refused happened, once.
    assert sim.step_index == done["A"] + done["B"]


def test_observe_and_reset_from_another_thread_get_a_runtime_error():
    sim = coop.Simulation(coop.load(FIVE, {"steps": 100_000}), "cooperative")
    stop = threading.Event()
    other = []

    def stepper():
        while not stop.is_set():
            try:
                sim.step(2)
            except RuntimeError:
                pass
            except BaseException as e:
                other.append(repr(e))

    t = threading.Thread(target=stepper, daemon=True)
    t.start()
    refused = 0
    try:
        for _ in range(300):
            for call in (sim.observe, sim.reset):
                try:
                    call()
                except RuntimeError as e:
                    assert "another thread" in str(e)
                    refused += 1
    finally:
        stop.set()
        t.join(120)
    assert not t.is_alive()
    assert not other, other[:3]
    assert refused


# 5. A policy that moves its own simulation is refused at once.


def test_a_policy_stepping_its_own_simulation_is_refused_at_once():
    # It used to recurse, each level's error holding the repr of the one
    # below: minutes of a growing message. A child, so a regression fails
    # instead of hanging the suite.
    out = run_child(
        f"""
        import coop

        class Recursive:
            calls = 0

            def decide(self, obs):
                self.calls += 1
                sim.step()
                return [-1] * len(obs.vehicles)

        policy = Recursive()
        sim = coop.Simulation(coop.load({FIVE!r}, {{"steps": 20}}), "cooperative", policy=policy)
        try:
            sim.step()
        except RuntimeError as e:
            assert type(e) is RuntimeError, type(e)
            print(policy.calls, sim.step_index, len(str(e)))
            print(e)
        """
    )
    first, message = out.splitlines()
    calls, step, length = map(int, first.split())
    assert (calls, step) == (1, 0)
    assert length < 300
    assert "Simulation.step() was called from inside its policy's decide()" in message


@pytest.mark.parametrize("move", ["step", "step_actions", "reset"])
def test_a_policy_cannot_move_its_simulation_even_if_it_catches_the_refusal(move):
    seen = []

    class Mover:
        def decide(self, obs):
            try:
                if move == "step":
                    sim.step()
                elif move == "step_actions":
                    sim.step([-1] * len(obs.vehicles))
                else:
                    sim.reset()
            except RuntimeError as e:
                seen.append(str(e))
            # Reading and observing are fine.
            assert sim.step_index == obs.step
            assert sim.observe().step == obs.step
            return [-1] * len(obs.vehicles)

    sim = coop.Simulation(coop.load(FIVE, {"steps": 20}), "cooperative", policy=Mover())
    sim.step(3)
    assert sim.step_index == 3
    assert len(seen) == 3
    assert all("inside its policy's decide()" in m for m in seen)
    # Alone, it steps exactly as the planner does (the moves were refused).
    plain = coop.Simulation(coop.load(FIVE, {"steps": 20}), "cooperative")
    plain.step(3)
    assert (sim.poses == plain.poses).all()
