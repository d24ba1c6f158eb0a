"""Several Python threads on one object: every call waits its turn
(`VectorEnv`, `parallel_env`), never a hang.

A deadlock would hang this process with the GIL held, beyond any
`join(timeout)`: those cases run in a child interpreter with a timeout."""

from __future__ import annotations

import pytest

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
