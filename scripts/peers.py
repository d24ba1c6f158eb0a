"""Times coop's learning environment beside two peers, interleaved in one
run so that the machine's load is the same for all: DSSE (the Drone Swarm
Search environment, PettingZoo, one environment at a time) and VMAS's
`discovery` scenario (vectorised in torch, on the CPU). Prints agent-steps
per second and coop's ratio to each.

What each step models differs, so the ratios are of throughput, not of
work: DSSE moves drones on a 200 x 200 probability grid (a cell a step,
the target's probability map diffusing) with one observation per drone;
VMAS integrates 2-D point-mass physics with collisions and lidar for its
agents; coop flies the chapter's vehicles (continuous poses, m turn
candidates, sensing a swath into each vehicle's own certainty map, the
communication model) and writes each vehicle's 11 x 11 rotated map patch,
its pose and the others it heard of (the lean observation; with
`--full`, the candidates' cost terms and the planner's choice too).

Optional dependencies, not coop's: pip install dsse vmas (vmas needs
torch). A peer that is not installed is skipped.

    python scripts/peers.py [--rounds 3] [--envs 256] [--steps 100] [--full]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def coop_rate(envs: int, steps: int, full: bool) -> float:
    import coop.env as ce

    observe = None if full else ("map", "pose", "others", "action_mask")
    env = ce.VectorEnv("scenarios/high_uncertainty_5.toml", envs, seed=0, observe=observe)
    obs, _ = env.reset()
    rng = np.random.default_rng(0)
    t = time.perf_counter()
    for _ in range(steps):
        mask = obs["action_mask"]
        obs, *_ = env.step((rng.random(mask.shape) * mask).argmax(axis=2))
    return steps * envs * env.num_vehicles / (time.perf_counter() - t)


def coop_parallel_rate(steps: int, full: bool) -> float:
    """coop's PettingZoo env, one environment, as DSSE is stepped."""
    import coop.env as ce

    observe = None if full else ("map", "pose", "others", "action_mask")
    env = ce.parallel_env("scenarios/high_uncertainty_5.toml", observe=observe, steps=steps + 1)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    n, t = 0, time.perf_counter()
    for _ in range(steps):
        actions = {a: int((rng.random(3) * o["action_mask"]).argmax()) for a, o in obs.items()}
        obs, *_ = env.step(actions)
        n += len(actions)
    return n / (time.perf_counter() - t)


def dsse_rate(steps: int) -> float:
    from DSSE import DroneSwarmSearch

    env = DroneSwarmSearch(
        grid_size=200,
        render_mode="ansi",
        render_grid=False,
        render_gradient=False,
        timestep_limit=steps + 1,
        person_initial_position=(100, 100),
        drone_amount=5,
        probability_of_detection=0.9,
    )
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    n, t = 0, time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            env.reset()
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        env.step(actions)
        n += len(actions)
    return n / (time.perf_counter() - t)


def vmas_rate(envs: int, steps: int) -> float:
    import torch
    import vmas

    env = vmas.make_env("discovery", num_envs=envs, device="cpu", continuous_actions=False, seed=0, n_agents=5)
    env.reset()
    g = torch.Generator().manual_seed(0)
    t = time.perf_counter()
    for _ in range(steps):
        actions = [torch.randint(0, 5, (envs,), generator=g) for _ in env.agents]
        env.step(actions)
    return steps * envs * len(env.agents) / (time.perf_counter() - t)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--envs", type=int, default=256, help="copies for coop and VMAS")
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--full", action="store_true", help="coop with every part of the observation")
    a = p.parse_args()
    peers = {}
    for name, f in (("DSSE", lambda: dsse_rate(a.steps * 3)), ("VMAS discovery", lambda: vmas_rate(a.envs, a.steps))):
        try:
            f()  # warm up, and find out whether it is installed
            peers[name] = f
        except ImportError as e:
            print(f"{name}: skipped ({e})")
    runs = {"coop": [], "coop parallel_env": [], **{k: [] for k in peers}}
    coop_rate(a.envs, 20, a.full)
    for _ in range(a.rounds):
        runs["coop"].append(coop_rate(a.envs, a.steps, a.full))
        runs["coop parallel_env"].append(coop_parallel_rate(a.steps * 3, a.full))
        for k, f in peers.items():
            runs[k].append(f())
    print(f"agent-steps/s, {a.rounds} interleaved rounds (coop: {a.envs} copies of high_uncertainty_5, "
          f"{'every part' if a.full else 'map, pose, others'})")
    for k, v in runs.items():
        print(f"  {k:>16}: " + ", ".join(f"{x:,.0f}" for x in v))
    # DSSE steps one environment at a time: set coop's one-environment
    # PettingZoo loop beside it; VMAS is batched: set coop's batch beside it.
    for k, mine in (("DSSE", "coop parallel_env"), ("VMAS discovery", "coop")):
        if k in peers:
            r = [c / x for c, x in zip(runs[mine], runs[k])]
            print(f"  {mine} / {k}: {min(r):.1f} to {max(r):.1f}")


if __name__ == "__main__":
    main()
