"""Throughput of coop's learning environment (docs/performance.md,
"The learning environment"): a ``coop.env.VectorEnv`` of ``high_uncertainty_5``
copies stepped with random feasible actions (drawn in numpy from the action
mask, as a learner's sampler would), observations included, against
``num_envs``, the patch size and the threads; and the per-step time of the
PettingZoo ``ParallelEnv`` against a one-copy ``VectorEnv`` and the engine
stepping the cooperative variant by itself.

    python scripts/bench_env.py [--quick]

Run it with the release wheel (pip install "./crates/coop-py[rl]"): a
dev-profile wheel is several times slower. Prints markdown tables.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import coop.env as cenv

SCENARIO = "scenarios/high_uncertainty_5.toml"


def vector_rate(num_envs, patch=11, threads=0, seconds=2.0):
    env = cenv.VectorEnv(SCENARIO, num_envs, seed=0, threads=threads, patch=patch)
    rng = np.random.default_rng(0)
    obs, _ = env.reset()
    # Warm up (first pages, caches), then time whole steps.
    for _ in range(20):
        obs, *_ = env.step(np.argmax(rng.random(obs["action_mask"].shape) * obs["action_mask"], axis=-1))
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        a = np.argmax(rng.random(obs["action_mask"].shape) * obs["action_mask"], axis=-1)
        obs, *_ = env.step(a)
        steps += 1
    dt = time.perf_counter() - t0
    return num_envs * env.num_vehicles * steps / dt, dt / steps


def parallel_step_time(seconds=2.0):
    env = cenv.parallel_env(SCENARIO)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if not env.agents:
            obs, _ = env.reset()
        actions = {a: int(np.argmax(rng.random(3) * o["action_mask"])) for a, o in obs.items() if a in env.agents}
        obs, *_ = env.step(actions)
        steps += 1
    return (time.perf_counter() - t0) / steps


def engine_step_time(steps=2000):
    """The raw engine: the cooperative variant stepping itself (the planner
    deciding, no observation), one call for all the steps."""
    import coop

    best = float("inf")
    for _ in range(3):
        sim = coop.Simulation(SCENARIO, "cooperative")
        t = time.perf_counter()
        sim.step(steps)
        best = min(best, (time.perf_counter() - t) / steps)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="shorter timings")
    args = ap.parse_args()
    s = 0.5 if args.quick else 2.0
    print("| num_envs | threads | vehicle-steps/s | time per step |")
    print("|---|---|---|---|")
    for n in (1, 4, 16, 64, 256, 1024):
        for threads in (1, 2):
            rate, dt = vector_rate(n, threads=threads, seconds=s)
            print(f"| {n} | {threads} | {rate:,.0f} | {dt * 1e3:.3f} ms |", flush=True)
    print("\n| patch | vehicle-steps/s (256 copies, 2 threads) |")
    print("|---|---|")
    for p in (1, 5, 11, 21, 31, 63):
        rate, _ = vector_rate(256, patch=p, threads=2, seconds=s)
        print(f"| {p} x {p} | {rate:,.0f} |", flush=True)
    raw = engine_step_time()
    one = vector_rate(1, threads=1, seconds=s)[1]
    par = parallel_step_time(seconds=s)
    print("\n| interface (one copy, 5 agents) | time per step |")
    print("|---|---|")
    print(f"| the engine alone (Simulation.step(2000), the planner deciding) | {raw * 1e6:.1f} µs |")
    print(f"| VectorEnv(num_envs=1).step | {one * 1e6:.1f} µs |")
    print(f"| ParallelEnv.step (dicts per agent) | {par * 1e6:.1f} µs |")


if __name__ == "__main__":
    main()
