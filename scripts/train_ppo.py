"""Trains PPO with shared parameters on a shipped search scenario and sets it
against the chapter's strategies on held-out seeds.

Every learning vehicle of every copy is one of Stable-Baselines3's
environments (coop.env.sb3.SB3VecEnv: flat observations, same-step
autoreset); one MLP policy flies them all. After training, the policy
(deterministic) and random, greedy, zamboni and the planner each fly the
same held-out episodes; the table gives the mean return (points of the
region's uncertainty removed over the episode) with its standard
deviation, and the figure the learning curve.

Needs stable-baselines3 (and so torch) and matplotlib, which coop's test
dependencies leave out:

    pip install stable-baselines3 matplotlib ./crates/coop-py[rl]
    python scripts/train_ppo.py --minutes 5

Deterministic for a given machine, torch build and thread count (torch's
kernels may round differently elsewhere); the environment itself is
deterministic everywhere.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np


def evaluate(scenario, seeds, steps, act, builtin=None):
    """Mean and sd of the return over `seeds` (one copy each), actions from
    `act(obs, infos)` ((copies, N, D) flat observations)."""
    import coop.env as ce

    options = {"builtin": builtin} if builtin else {}
    env = ce.VectorEnv(scenario, len(seeds), steps=steps, obs="flat", autoreset="disabled", **options)
    obs, info = env.reset(seed=list(seeds))
    total = np.zeros(len(seeds))
    for _ in range(steps):
        obs, r, t, tr, info = env.step(act(obs, info))
        total += r[:, 0]
    return float(total.mean()), float(total.std())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="scenarios/high_uncertainty_5.toml")
    p.add_argument("--copies", type=int, default=16, help="copies of the scenario stepped at once")
    p.add_argument("--steps", type=int, default=300, help="steps per episode")
    p.add_argument("--minutes", type=float, default=5.0, help="training time")
    p.add_argument("--seed", type=int, default=0, help="training seed (episodes: seed + i + j * copies)")
    p.add_argument("--eval-seeds", type=int, default=20, help="held-out episodes, seeds 10000 on")
    p.add_argument("--figure", default="docs/figures/ppo_learning_curve.png")
    p.add_argument("--json", default=None, help="also write the results here")
    a = p.parse_args()

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from coop.env.sb3 import SB3VecEnv

    torch.manual_seed(a.seed)
    env = SB3VecEnv(a.scenario, a.copies, steps=a.steps, seed=a.seed)
    curve = []  # (agent-steps, mean return of the episodes ended since the last point)

    class Progress(BaseCallback):
        def __init__(self, until: float):
            super().__init__()
            self.until, self.ended = until, []

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    self.ended.append(info["episode"]["r"])
            return time.perf_counter() < self.until

        def _on_rollout_end(self) -> None:
            if self.ended:
                curve.append((self.num_timesteps, float(np.mean(self.ended))))
                print(f"{self.num_timesteps:>10} agent-steps  return {curve[-1][1]:6.2f}", flush=True)
                self.ended = []

    model = PPO("MlpPolicy", env, n_steps=128, batch_size=2048, seed=a.seed, verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=10**12, callback=Progress(t0 + 60.0 * a.minutes))
    trained = time.perf_counter() - t0
    agent_steps = model.num_timesteps

    seeds = list(range(10_000, 10_000 + a.eval_seeds))
    n = env.env.team.num_vehicles
    pick = np.random.default_rng(a.seed)

    def ppo(obs, info):
        flat = obs.reshape(-1, obs.shape[-1])
        acts, _ = model.predict(flat, deterministic=True)
        return acts.reshape(obs.shape[0], n)

    def random(obs, info):
        mask = info["action_mask"]
        return (pick.random(mask.shape) * mask).argmax(axis=2)

    everyone = lambda s: {f"vehicle_{i}": s for i in range(n)}  # noqa: E731
    rows = {
        "PPO (shared parameters)": evaluate(a.scenario, seeds, a.steps, ppo),
        "random": evaluate(a.scenario, seeds, a.steps, random),
        "greedy": evaluate(a.scenario, seeds, a.steps, lambda o, i: np.zeros(o.shape[:2], np.int64), everyone("greedy")),
        "zamboni": evaluate(a.scenario, seeds, a.steps, lambda o, i: np.zeros(o.shape[:2], np.int64), everyone("zamboni")),
        "planner": evaluate(a.scenario, seeds, a.steps, lambda o, i: i["planner_action"]),
    }
    print(f"\ntrained {trained:.0f} s, {agent_steps} agent-steps ({agent_steps / trained:.0f} agent-steps/s)")
    print(f"{a.eval_seeds} held-out episodes of {a.steps} steps (seeds {seeds[0]}-{seeds[-1]}): return, points of uncertainty removed")
    print("| strategy | mean | sd |\n|---|---|---|")
    for name, (mean, sd) in rows.items():
        print(f"| {name} | {mean:.2f} | {sd:.2f} |")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    xs, ys = zip(*curve) if curve else ((), ())
    ax.plot(np.array(xs) / 1e6, ys, label="PPO, training episodes")
    for name, style in (("planner", "--"), ("random", ":"), ("zamboni", "-.")):
        ax.axhline(rows[name][0], linestyle=style, color="grey", label=f"{name} (held-out)")
    ax.set_xlabel("agent-steps (millions)")
    ax.set_ylabel("return (points removed)")
    ax.set_title(f"{Path(a.scenario).stem}: PPO, {a.copies} copies, {trained / 60:.1f} min")
    ax.legend(fontsize=7)
    fig.tight_layout()
    Path(a.figure).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.figure, dpi=120)
    print(f"figure: {a.figure}")
    if a.json:
        Path(a.json).write_text(
            json.dumps({"seconds": trained, "agent_steps": agent_steps, "curve": curve, "table": rows}, indent=1)
        )


if __name__ == "__main__":
    main()
