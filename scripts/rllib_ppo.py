"""coop's PettingZoo environment under RLlib, on a Ray cluster: PPO with one
policy shared by every vehicle, its env runners in the cluster's worker
processes (the environment is pickled to them, docs/rl.md).

Ray is not among coop's dependencies:

    pip install "ray[rllib]" torch ./crates/coop-py[rl]
    ray start --head --num-cpus 2          # or join an existing cluster
    python scripts/rllib_ppo.py --iterations 10 --runners 2
    ray stop

Prints each iteration's mean episode return (points of uncertainty
removed; 300-step episodes), agent-steps sampled and seconds.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="scenarios/high_uncertainty_5.toml")
    p.add_argument("--address", default="auto", help="the Ray cluster ('auto': the one `ray start` began)")
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--runners", type=int, default=2, help="env runners (worker processes)")
    p.add_argument("--steps", type=int, default=300, help="steps per episode")
    a = p.parse_args()

    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
    from ray.tune.registry import register_env

    import coop
    import coop.env

    # The scenario travels as its text (a coop.Scenario pickles so), not
    # as a path the workers may not see.
    scenario = coop.load(a.scenario)
    steps = a.steps

    def make(config):
        seed = 1000 * config.worker_index + config.vector_index if hasattr(config, "worker_index") else 0
        return ParallelPettingZooEnv(coop.env.parallel_env(scenario, obs="flat", steps=steps, seed=seed))

    ray.init(address=a.address)
    register_env("coop_search", make)
    probe = coop.env.parallel_env(scenario, obs="flat")
    config = (
        PPOConfig()
        .environment("coop_search")
        .env_runners(num_env_runners=a.runners, num_cpus_per_env_runner=1)
        .multi_agent(
            policies={"shared"},
            policy_mapping_fn=lambda agent_id, episode, **kw: "shared",
        )
        .training(train_batch_size_per_learner=4000, minibatch_size=1000, num_epochs=5)
        .learners(num_learners=0)
    )
    algo = config.build_algo()
    print(f"cluster: {ray.cluster_resources()}; agents {probe.possible_agents}")
    t0 = time.perf_counter()
    for i in range(a.iterations):
        r = algo.train()
        runners = r.get("env_runners", {})
        ret = runners.get("episode_return_mean", float("nan"))
        sampled = r.get("num_env_steps_sampled_lifetime", runners.get("num_env_steps_sampled_lifetime", 0))
        agent_steps = runners.get("num_agent_steps_sampled_lifetime", {})
        total = sum(agent_steps.values()) if isinstance(agent_steps, dict) else agent_steps
        print(f"iteration {i + 1}: return {ret:.2f} (summed over the agents), env steps {sampled}, agent-steps {total}, {time.perf_counter() - t0:.0f} s", flush=True)
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
