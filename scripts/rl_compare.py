"""Evaluates simple policies against the chapter's planner through coop's
learning environment (docs/rl.md): each policy flies every vehicle of
``high_uncertainty_5`` over the same 20 seeds in one ``coop.env.VectorEnv``
batch, and the table compares the final uncertainty and overlap.

    python scripts/rl_compare.py [--seeds 20] [--steps 2000] [--scenario PATH]

Needs the wheel with its ``rl`` extra: pip install "./crates/coop-py[rl]".
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import coop.env as cenv


def random_policy(env, seed=0):
    """A uniformly random feasible candidate for every vehicle."""
    rng = np.random.default_rng(seed)

    def act(obs, infos):
        mask = obs["action_mask"]
        return np.argmax(rng.random(mask.shape) * mask, axis=-1)

    return act


def greedy_policy(env):
    """The candidate that senses the most uncertainty now (the largest raw
    S1 term), ties to the straightest: a hand-written one-step greedy."""
    s1 = env.term_names.index("S1")

    def act(obs, infos):
        gain = obs["raw_terms"][..., s1]
        m = gain.shape[-1]
        straightness = -np.abs(np.arange(m) - (m - 1) / 2) * 1e-9
        score = np.where(obs["action_mask"] == 1, gain + straightness, -np.inf)
        return np.argmax(score, axis=-1)

    return act


def planner_policy(env):
    """The chapter's planner, played through the environment."""
    return lambda obs, infos: infos["planner_action"]


def evaluate(scenario, seeds, steps, policy=None, builtin=None):
    """Final metrics of every seed: (uncertainty %, overlap %) arrays, and
    the vehicle-steps per second of the run. ``policy(env)`` makes the
    function from (observations, infos) to actions; without one, every
    vehicle is left to ``builtin``."""
    env = cenv.VectorEnv(scenario, seeds, seed=0, steps=steps, autoreset=False, builtin=builtin)
    obs, infos = env.reset()
    act = policy(env) if policy else None
    t = time.perf_counter()
    for _ in range(steps):
        actions = act(obs, infos) if act else np.zeros((seeds, env.num_vehicles), dtype=np.int64)
        obs, rewards, terminations, truncations, infos = env.step(actions)
    rate = seeds * env.num_vehicles * steps / (time.perf_counter() - t)
    assert truncations.all()
    return infos["uncertainty_pct"], infos["overlap_pct"], rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="scenarios/high_uncertainty_5.toml")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    n = 5
    rows = [
        ("random (feasible, uniform)", random_policy, None),
        ("greedy S1 (hand-written)", greedy_policy, None),
        ("planner, played through the env", planner_policy, None),
        ("planner, built in", None, {i: "planner" for i in range(n)}),
        ("zamboni, built in", None, {i: "zamboni" for i in range(n)}),
    ]
    print(f"{args.scenario}, {args.seeds} seeds (0..{args.seeds - 1}), {args.steps} steps\n")
    print("| policy | final uncertainty % (mean ± sd) | overlap % (mean) | vehicle-steps/s |")
    print("|---|---|---|---|")
    for name, policy, builtin in rows:
        unc, overlap, rate = evaluate(args.scenario, args.seeds, args.steps, policy, builtin)
        print(f"| {name} | {unc.mean():.2f} ± {unc.std(ddof=1):.2f} | {overlap.mean():.2f} | {rate:,.0f} |")


if __name__ == "__main__":
    main()
