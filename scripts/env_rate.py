"""Vehicle-steps per second of coop.env.VectorEnv from Python, to set beside
the Rust batch's (the `env_rate` example): 256 copies of a search scenario,
11 x 11 patches, random feasible actions drawn with numpy over the mask, the
best of REPS timed runs of STEPS steps. PettingZoo's loop (one copy, dicts
per agent) is timed too, per agent-step. A measurement for
docs/performance.md, not a test.

    python scripts/env_rate.py [SCENARIO ENVS THREADS STEPS REPS]
"""

import sys
import time

import numpy as np

import coop.env as ce

LEAN = ("map", "pose", "others", "action_mask")


def vector_rate(scenario, envs, threads, steps, reps, observe):
    env = ce.VectorEnv(scenario, envs, threads=threads, observe=observe, seed=0)
    obs, info = env.reset()
    rng = np.random.default_rng(0)
    n = env.num_vehicles

    def run(k):
        nonlocal obs
        for _ in range(k):
            mask = obs["action_mask"]
            actions = (rng.random(mask.shape) * mask).argmax(axis=2)
            obs, *_ = env.step(actions)

    run(steps)
    best = 0.0
    for _ in range(reps):
        t = time.perf_counter()
        run(steps)
        best = max(best, steps * envs * n / (time.perf_counter() - t))
    return best


def parallel_rate(scenario, steps, reps):
    env = ce.parallel_env(scenario, observe=LEAN)
    rng = np.random.default_rng(0)
    best = 0.0
    for _ in range(reps + 1):
        obs, _ = env.reset(seed=0)
        t, count = time.perf_counter(), 0
        for _ in range(steps):
            if not env.agents:
                obs, _ = env.reset()
            actions = {a: int((rng.random(o["action_mask"].shape) * o["action_mask"]).argmax()) for a, o in obs.items()}
            obs, *_ = env.step(actions)
            count += len(actions)
        best = max(best, count / (time.perf_counter() - t))
    return best


if __name__ == "__main__":
    a = sys.argv[1:]
    scenario = a[0] if a else "scenarios/high_uncertainty_5.toml"
    envs, threads, steps, reps = (int(x) for x in (a[1:5] + ["256", "2", "100", "5"][len(a[1:5]):]))
    for name, observe in (("all", None), ("lean", LEAN)):
        print(f"VectorEnv {envs} copies, {threads} threads, {name}: {vector_rate(scenario, envs, threads, steps, reps, observe):.0f} vehicle-steps/s")
    print(f"parallel_env, lean: {parallel_rate(scenario, 300, reps):.0f} agent-steps/s")
