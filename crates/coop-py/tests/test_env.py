"""The learning environments (``coop.env``): PettingZoo's API and seed
tests on every shipped search scenario, Gymnasium's space checks,
determinism across threads, VectorEnv copies against single environments,
the planner reproduced through the environment, built-in vehicles,
rendering, episode logs, and clear errors for bad input."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

import jsonschema  # noqa: E402
import mcap.reader as mcap_reader  # noqa: E402
from gymnasium.utils import passive_env_checker  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import coop  # noqa: E402
import coop.env as cenv  # noqa: E402
from conftest import scenario_path  # noqa: E402

REPO = Path(__file__).resolve().parents[3]
FIVE = scenario_path("high_uncertainty_5")
# Every shipped search scenario, with steps enough for its episode to end
# inside the tests (large_team's 500 vehicles on 4000^2 take a few: its seed
# test, two environments, takes about 15 s with the dev-profile wheel).
SEARCH = {
    "high_uncertainty_2": 40,
    "high_uncertainty_5": 40,
    "low_uncertainty": 40,
    "robustness": 40,
    "search_engage": 60,
    "large_team": 3,
}


@pytest.mark.parametrize("name", sorted(SEARCH))
def test_pettingzoo_parallel_api(name):
    env = cenv.parallel_env(scenario_path(name), steps=SEARCH[name])
    parallel_api_test(env, num_cycles=SEARCH[name] + 5)
    env.close()


@pytest.mark.parametrize("name", sorted(SEARCH))
def test_pettingzoo_seed_test(name):
    parallel_seed_test(lambda: cenv.parallel_env(scenario_path(name), steps=SEARCH[name]), num_cycles=SEARCH[name])


def _check_spaces(env, obs):
    for agent, o in obs.items():
        space = env.observation_space(agent)
        passive_env_checker.check_space(space, "observation", passive_env_checker.check_observation_space)
        passive_env_checker.check_space(env.action_space(agent), "action", passive_env_checker.check_action_space)
        passive_env_checker.check_obs(o, space, "step")
        assert space.contains(o), agent


@pytest.mark.parametrize("name", ["high_uncertainty_5", "search_engage", "robustness"])
def test_gymnasium_space_checks(name):
    env = cenv.parallel_env(scenario_path(name), steps=25)
    obs, _ = env.reset(seed=4)
    _check_spaces(env, obs)
    rng = np.random.default_rng(0)
    while env.agents:
        actions = {a: env.action_space(a).sample(mask=obs[a]["action_mask"]) for a in env.agents}
        obs, *_ = env.step(actions)
        _check_spaces(env, obs)
    v = cenv.VectorEnv(scenario_path(name), 3, steps=10, seed=1)
    o, _ = v.reset()
    assert v.observation_space.contains(o)
    a = np.argmax(rng.random((3, v.num_vehicles, v.single_action_space.n)) * o["action_mask"], axis=-1)
    assert v.action_space.contains(a)


def _random_actions(rng, obs):
    # A random feasible candidate (the first where none is).
    return np.argmax(rng.random(obs["action_mask"].shape) * obs["action_mask"], axis=-1)


def _play(v, steps, seed=0):
    rng = np.random.default_rng(seed)
    obs, info = v.reset()
    out = [(obs, None, info)]
    for _ in range(steps):
        obs, rew, term, trunc, info = v.step(_random_actions(rng, obs))
        out.append((obs, rew, info))
    return out


def _same(a, b):
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b):
        for k in oa:
            np.testing.assert_array_equal(oa[k], ob[k], err_msg=k)
        if ra is not None:
            np.testing.assert_array_equal(ra, rb)
        for k in ia:
            np.testing.assert_array_equal(ia[k], ib[k], err_msg=k)


def test_one_and_two_threads_give_the_same_bytes():
    # A lossy channel, so that every vehicle keeps its own map; through two
    # autoresets.
    # 17 copies: from 16 they step on a pool (fewer, on the calling thread).
    sc = coop.load(FIVE, overrides={"comms.loss": 0.3})
    one = _play(cenv.VectorEnv(sc, 17, seed=9, threads=1, steps=12), 30)
    two = _play(cenv.VectorEnv(sc, 17, seed=9, threads=2, steps=12), 30)
    _same(one, two)
    # The third episodes: 9 + i + 2 * 17.
    assert sorted(set(one[-1][2]["seed"])) == list(range(43, 60))


def test_vector_copy_i_is_the_single_env_with_seed_i():
    v = cenv.VectorEnv(FIVE, 3, seed=20, steps=15)
    rng = np.random.default_rng(1)
    obs, info = v.reset()
    singles = [cenv.parallel_env(FIVE, steps=15) for _ in range(3)]
    sobs = [s.reset(seed=20 + i)[0] for i, s in enumerate(singles)]
    for _ in range(15):
        for i, s in enumerate(singles):
            for j, agent in enumerate(s.agents):
                for k in obs:
                    np.testing.assert_array_equal(obs[k][i, j], sobs[i][agent][k], err_msg=f"copy {i} {agent} {k}")
        actions = _random_actions(rng, obs)
        obs, rew, term, trunc, info = v.step(actions)
        for i, s in enumerate(singles):
            so, sr, st, su, si = s.step({f"vehicle_{j}": int(actions[i, j]) for j in range(5)})
            sobs[i] = so
            assert sr["vehicle_0"] == rew[i, 0]
            assert su["vehicle_0"] == trunc[i, 0]
            assert si["vehicle_3"]["uncertainty_pct"] == info["uncertainty_pct"][i]
    assert trunc.all()


def _cli_final(run_cli, path, steps, variant):
    out = run_cli("run", path, "--json", "--steps", str(steps))
    return json.loads(out.stdout)["variants"][variant]["final"]


@pytest.mark.parametrize("name", ["high_uncertainty_5", "low_uncertainty", "search_engage"])
def test_playing_the_planners_choice_reproduces_the_planner(name, run_cli):
    steps = 120
    path = scenario_path(name)
    # The first episode has the scenario's seed, as `coop run` does.
    env = cenv.parallel_env(path, steps=steps)
    obs, infos = env.reset()
    start = infos["vehicle_0"]
    total = 0.0
    while env.agents:
        actions = {a: infos[a]["planner_action"] for a in env.agents}
        obs, rewards, term, trunc, infos = env.step(actions)
        total += next(iter(rewards.values()))
    final = _cli_final(run_cli, path, steps, env.variant)
    got = {k: v for k, v in next(iter(infos.values())).items() if k not in ("step", "seed", "planner_action")}
    assert got.keys() == final.keys()
    for k, want in final.items():
        assert got[k] == want, k
    # The rewards add up to the run's reduction of uncertainty (or its target gain).
    if final["target_gain_pct"] is not None:
        assert total == pytest.approx(final["target_gain_pct"], abs=1e-9)
    else:
        assert total == pytest.approx(start["uncertainty_pct"] - final["uncertainty_pct"], abs=1e-9)


def test_a_planner_played_through_the_vector_env_matches_coop_run(run_cli):
    steps = 80
    v = cenv.VectorEnv(FIVE, 2, seed=coop.load(FIVE).seed, steps=steps, autoreset=False)
    obs, info = v.reset()
    for _ in range(steps):
        obs, rew, term, trunc, info = v.step(info["planner_action"])
    assert trunc.all()
    final = _cli_final(run_cli, FIVE, steps, v.variant)
    for k, want in final.items():
        got = info[k][0]
        assert (np.isnan(got) and want is None) or got == want, k
    # The rewards are the points of uncertainty removed.
    assert info["uncertainty_pct"][0] < 100.0


def test_built_in_vehicles_are_not_agents():
    env = cenv.parallel_env(FIVE, steps=20, builtin={"vehicle_1": "zamboni", 3: "random"})
    obs, _ = env.reset(seed=2)
    assert env.possible_agents == ["vehicle_0", "vehicle_2", "vehicle_4"]
    assert set(obs) == set(env.possible_agents)
    with pytest.raises(ValueError, match="vehicle_1"):
        env.step({"vehicle_0": 1, "vehicle_1": 1, "vehicle_2": 1, "vehicle_4": 1})
    # Every vehicle built in: no agent left.
    with pytest.raises(ValueError, match="no agent is left"):
        cenv.parallel_env(FIVE, builtin={f"vehicle_{i}": "planner" for i in range(5)})


def test_bad_input_gets_clear_errors():
    v = cenv.VectorEnv(FIVE, 2, steps=20, seed=0)
    obs, _ = v.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 5\)"):
        v.step(np.zeros((2, 4), dtype=np.int64))
    with pytest.raises(TypeError, match="integers"):
        v.step(np.zeros((2, 5), dtype=np.float64))
    bad = np.ones((2, 5), dtype=np.int64)
    bad[1, 3] = 7
    with pytest.raises(ValueError, match=r"env 1, step 0, vehicle_3: action 7 is not a candidate index in 0\.\.3"):
        v.step(bad)
    # Nothing stepped: the next good step is step 0's.
    _, _, _, _, info = v.step(np.ones((2, 5), dtype=np.int64))
    assert list(info["step"]) == [1, 1]
    env = cenv.parallel_env(FIVE, steps=20)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="no action for vehicle_4"):
        env.step({f"vehicle_{i}": 1 for i in range(4)})
    with pytest.raises(ValueError, match="'vehicle_9' is not an agent"):
        env.step({**{f"vehicle_{i}": 1 for i in range(5)}, "vehicle_9": 1})
    with pytest.raises(TypeError, match="vehicle_2: the action must be a candidate index"):
        env.step({**{f"vehicle_{i}": 1 for i in range(5)}, "vehicle_2": 1.5})
    with pytest.raises(ValueError, match="vehicle_0: action -2"):
        env.step({**{f"vehicle_{i}": 1 for i in range(5)}, "vehicle_0": -2})
    with pytest.raises(ValueError, match="infeasible must be"):
        cenv.VectorEnv(FIVE, 1, infeasible="ignore")
    with pytest.raises(TypeError, match="unknown option 'patchsize'"):
        cenv.parallel_env(FIVE, patchsize=5)
    with pytest.raises(ValueError, match="`patch` must be in 1..=255"):
        cenv.VectorEnv(FIVE, 1, patch=0)
    with pytest.raises(ValueError, match="`patch` must be a positive integer"):
        cenv.VectorEnv(FIVE, 1, patch=-1)
    with pytest.raises(ValueError, match="`max_others` must be at most 4"):
        cenv.VectorEnv(FIVE, 1, max_others=9)
    # A bad option is named as such, not refused as too large to hold.
    with pytest.raises(ValueError, match=r"`steps` must be in 1\.\.=100000000 \(got 1000000000000000000\)"):
        cenv.VectorEnv(FIVE, 4, steps=10**18)
    # However few copies (they would step on the calling thread).
    with pytest.raises(ValueError, match=r"`threads` must be at most 1024 \(got 1000000\)"):
        cenv.VectorEnv(FIVE, 2, threads=10**6)
    with pytest.raises(ValueError, match="target_gain"):
        cenv.VectorEnv(FIVE, 1, reward="target_gain")
    with pytest.raises(ValueError, match="vehicle_2 cannot be left to `wander`"):
        cenv.VectorEnv(FIVE, 1, builtin={"vehicle_2": "wander"})
    with pytest.raises(ValueError, match="there is no vehicle_7"):
        cenv.VectorEnv(FIVE, 1, builtin={"vehicle_7": "planner"})
    with pytest.raises(coop.ScenarioError, match="unknown variant `nope`"):
        cenv.VectorEnv(FIVE, 1, variant="nope")
    with pytest.raises(ValueError, match="swarm"):
        cenv.VectorEnv(scenario_path("swarm_async"), 1)
    with pytest.raises(ValueError, match="num_envs"):
        cenv.VectorEnv(FIVE, 0)
    # A batch that cannot fit is refused up front, with an estimate.
    with pytest.raises(ValueError, match=r"this would hold about .* copies: `num_envs`"):
        cenv.VectorEnv(scenario_path("large_team"), 5000)


def test_an_infeasible_candidate_is_refused_naming_the_agent():
    env = cenv.parallel_env(FIVE, steps=400, infeasible="error")
    obs, infos = env.reset(seed=0)
    # Fly vehicle_0 straight (the middle candidate) until the boundary masks a candidate.
    for _ in range(400):
        mask = obs["vehicle_0"]["action_mask"]
        if 0 < mask.sum() < len(mask):
            bad = int(np.flatnonzero(mask == 0)[0])
            actions = {a: infos[a]["planner_action"] for a in env.agents}
            actions["vehicle_0"] = bad
            with pytest.raises(ValueError, match=f"vehicle_0: candidate {bad} is not feasible"):
                env.step(actions)
            return
        actions = {a: infos[a]["planner_action"] for a in env.agents}
        actions["vehicle_0"] = 1
        obs, _, _, _, infos = env.step(actions)
    pytest.fail("vehicle_0 never met the boundary")


def test_lost_vehicles_terminate():
    sc = coop.load(FIVE, overrides={"losses": {"at": [{"vehicle": 2, "step": 5}]}})
    env = cenv.parallel_env(sc, steps=20)
    obs, infos = env.reset(seed=0)
    done_at = None
    while env.agents:
        obs, rew, term, trunc, infos = env.step({a: infos[a]["planner_action"] for a in env.agents})
        if term.get("vehicle_2"):
            done_at = infos["vehicle_2"]["step"]
    # Lost at the end of step 5 (`losses.at`): the step that reaches step 5 ends it.
    assert done_at == 5
    assert "vehicle_2" not in env.agents


def test_render_draws_the_map_and_the_vehicles():
    env = cenv.parallel_env(FIVE, steps=30, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for _ in range(30):
        env.step({a: 1 for a in env.agents})
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape[0] >= 400
    orange = (frame == np.array([255, 120, 0], dtype=np.uint8)).all(axis=-1)
    assert orange.sum() > 5 * 10  # five learners drawn
    # The sensed swaths have turned the map lighter.
    assert frame.mean() > first.mean()
    with pytest.warns(UserWarning, match="render_mode"):
        assert cenv.parallel_env(FIVE, steps=5).render() is None


def test_each_episode_is_logged_and_validates(tmp_path):
    env = cenv.parallel_env(FIVE, steps=12, log_dir=tmp_path)
    for seed in (3, 4):
        env.reset(seed=seed)
        while env.agents:
            env.step({a: 1 for a in env.agents})
    env.close()
    logs = sorted(tmp_path.glob("*.mcap"))
    assert [p.name for p in logs] == ["episode_00001_env_0_seed_3.mcap", "episode_00002_env_0_seed_4.mcap"]
    r = coop.read_log(logs[0])
    v = r[env.variant]
    assert v.trajectories.shape == (5, 13, 2)
    validators = {}
    for p in (REPO / "crates/coop-core/schemas").glob("*.json"):
        validators[f"foxglove.{p.stem}"] = jsonschema.Draft202012Validator(json.loads(p.read_text()))
    seen = 0
    with open(logs[1], "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            if schema.name in validators:
                errors = list(validators[schema.name].iter_errors(json.loads(message.data)))
                assert not errors, f"{channel.topic}: {errors[0].message}"
                seen += 1
    assert seen > 12


def test_an_episode_closed_midway_is_logged(tmp_path):
    v = cenv.VectorEnv(FIVE, 2, steps=50, log_dir=tmp_path, seed=0)
    obs, _ = v.reset()
    for _ in range(7):
        v.step(np.ones((2, 5), dtype=np.int64))
    v.close()
    logs = sorted(p.name for p in tmp_path.glob("*.mcap"))
    assert logs == ["episode_00001_env_0_seed_0.mcap", "episode_00001_env_1_seed_1.mcap"]
    assert coop.read_log(tmp_path / logs[1])[v.variant].trajectories.shape == (5, 8, 2)
    assert not list(tmp_path.glob("*.tmp*"))


def test_the_documented_comparison_runs(capsys):
    # docs/rl.md's example (scripts/rl_compare.py), shortened.
    import runpy
    import sys

    argv = sys.argv
    sys.argv = ["rl_compare.py", "--seeds", "2", "--steps", "30", "--scenario", FIVE]
    try:
        runpy.run_path(str(REPO / "scripts" / "rl_compare.py"), run_name="__main__")
    finally:
        sys.argv = argv
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "±" in line][1:]
    assert len(rows) == 5
    # The planner through the environment and built in: the same numbers.
    through, built_in = (r.split("|")[2:4] for r in rows[2:4])
    assert through == built_in


def test_an_action_too_large_for_the_engine_names_the_agent():
    # 2**70 used to fail in numpy's conversion ("Python int too large to
    # convert to C long"), naming no agent.
    env = cenv.parallel_env(FIVE, steps=20)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^vehicle_3: action 1180591620717411303424 is out of range"):
        env.step({**{f"vehicle_{i}": 1 for i in range(5)}, "vehicle_3": 2**70})
    with pytest.raises(ValueError, match=r"^vehicle_1: action -1180591620717411303424 is out of range"):
        env.step({**{f"vehicle_{i}": 1 for i in range(5)}, "vehicle_1": -(2**70)})
    v = cenv.VectorEnv(FIVE, 2, steps=20, seed=0)
    v.reset()
    actions = [[1] * 5, [1] * 5]
    actions[1][2] = 2**70
    with pytest.raises(ValueError, match=r"^env 1, vehicle_2: action 1180591620717411303424 is out of range"):
        v.step(actions)
    big = np.ones((2, 5), dtype=np.uint64)
    big[0, 4] = 2**64 - 1
    with pytest.raises(ValueError, match=r"^env 0, vehicle_4: action 18446744073709551615 is out of range"):
        v.step(big)
    # Nothing stepped.
    _, _, _, _, info = v.step(np.ones((2, 5), dtype=np.int64))
    assert info["step"].tolist() == [1, 1]


def test_a_log_dir_that_cannot_take_logs_is_refused_at_construction(tmp_path):
    # It used to be accepted, and the first episode's end raised instead,
    # losing that episode.
    a_file = tmp_path / "not_a_dir"
    a_file.write_text("x")
    for make in (
        lambda d: cenv.VectorEnv(FIVE, 2, steps=5, log_dir=d),
        lambda d: cenv.parallel_env(FIVE, steps=5, log_dir=d),
    ):
        with pytest.raises(coop.LogError, match="not_a_dir is not a directory"):
            make(a_file)
        with pytest.raises(coop.LogError, match="cannot create the directory"):
            make(a_file / "below")
    assert a_file.read_text() == "x"
    # A directory that does not exist yet is made, and takes the logs;
    # nothing else is left in it.
    fresh = tmp_path / "new" / "logs"
    v = cenv.VectorEnv(FIVE, 1, steps=5, log_dir=fresh, seed=0)
    assert fresh.is_dir() and not list(fresh.iterdir())
    v.reset()
    for _ in range(5):
        v.step(np.ones((1, 5), dtype=np.int64))
    v.step(np.ones((1, 5), dtype=np.int64))
    assert [p.name for p in fresh.iterdir()] == ["episode_00001_env_0_seed_0.mcap"]


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root writes anywhere")
def test_a_read_only_log_dir_is_refused_at_construction(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(coop.LogError, match="cannot take episode logs"):
            cenv.VectorEnv(FIVE, 1, steps=5, log_dir=ro)
    finally:
        ro.chmod(0o700)
