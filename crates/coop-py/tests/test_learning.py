"""The learning environments as RL libraries take them: pickling, flat and
lean observations, Gymnasium's vector API and autoreset modes, SuperSuit's
route, and a small learner that must beat random."""

import copy
import pickle

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

import coop.env as ce  # noqa: E402

SC = "scenarios/high_uncertainty_5.toml"


def _run(env, actions_of, steps, seed=None):
    """Every output of `steps` steps of a VectorEnv, actions chosen by
    `actions_of(step, infos)`."""
    out = []
    obs, info = env.reset(seed=seed)
    out.append((obs, info))
    for k in range(steps):
        obs, r, t, tr, info = env.step(actions_of(k, info))
        out.append((obs, r, t, tr, info))
    return out


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    return a == b


def _alternate(k, info):
    return info["planner_action"] if k % 2 else np.ones_like(info["planner_action"])


def test_a_pickled_or_copied_env_flies_the_same_episodes_bit_for_bit():
    env = ce.VectorEnv(SC, 3, steps=12, seed=4, obs="flat", builtin={"vehicle_1": "zamboni"}, patch=7)
    want = _run(env, _alternate, 30)
    for other in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        assert type(other) is ce.VectorEnv and other.flat_layout == env.flat_layout
        assert _same(_run(other, _alternate, 30), want)
    # Built from a coop.Scenario with overrides, the copy keeps them.
    import coop

    s = coop.load(SC, overrides={"comms.loss": 0.3})
    env = ce.VectorEnv(s, 2, steps=10, seed=1)
    assert _same(_run(pickle.loads(pickle.dumps(env)), _alternate, 12), _run(env, _alternate, 12))
    # The PettingZoo env too, its options and seed with it.
    p = ce.parallel_env(SC, seed=9, steps=5, obs="flat", observe=("map", "pose", "action_mask"))
    q = pickle.loads(pickle.dumps(p))
    assert q.observe == p.observe and q.steps == 5
    o1, _ = p.reset()
    o2, _ = q.reset()
    assert _same(o1, o2)
    for _ in range(6):
        if not p.agents:
            break
        a = {ag: 1 for ag in p.agents}
        assert _same(p.step(a), q.step(a))


def test_the_flat_observation_is_the_dict_laid_end_to_end_and_the_mask_is_in_infos():
    d = ce.VectorEnv(SC, 2, steps=8, seed=3)
    f = ce.VectorEnv(SC, 2, steps=8, seed=3, obs="flat")
    run_d, run_f = _run(d, _alternate, 8), _run(f, _alternate, 8)
    n, D = f.num_vehicles, f.single_observation_space.shape[0]
    keys = [k for k, _, _, _ in f.flat_layout]
    assert keys == ["map", "pose", "others", "others_mask", "raw_terms", "terms"]
    assert f.flat_layout[-1][2] == D
    for step_d, step_f in zip(run_d, run_f):
        od, of = step_d[0], step_f[0]
        assert of.shape == (2, n, D) and of.dtype == np.float32
        for key, a, b, shape in f.flat_layout:
            np.testing.assert_array_equal(of[:, :, a:b].reshape((2, n) + shape), od[key].astype(np.float32))
        np.testing.assert_array_equal(step_f[-1]["action_mask"], od["action_mask"])
        assert f.single_observation_space.contains(of[0, 0])
    assert f.action_masks().dtype == bool and f.action_masks().shape == (2, n, f.single_action_space.n)


def test_a_lean_observation_leaves_out_the_terms_and_changes_nothing_else():
    full = ce.VectorEnv(SC, 2, steps=15, seed=2)
    lean = ce.VectorEnv(SC, 2, steps=15, seed=2, observe=("map", "pose", "others", "action_mask"))
    assert lean.observe == ("map", "pose", "others", "action_mask")
    assert set(lean.single_observation_space.spaces) == {"map", "pose", "others", "others_mask", "action_mask"}
    turn = lambda k, info: np.full((2, 5), k % 3)  # noqa: E731
    a, b = _run(full, turn, 20), _run(lean, turn, 20)
    for x, y in zip(a, b):
        assert set(y[0]) == set(lean.single_observation_space.spaces)
        for key in y[0]:
            np.testing.assert_array_equal(x[0][key], y[0][key])
        for i in range(1, len(x) - 1):
            np.testing.assert_array_equal(x[i], y[i])
        assert "planner_action" not in y[-1]
        assert all(np.array_equal(x[-1][k], y[-1][k], equal_nan=True) for k in y[-1])
    with pytest.raises(ValueError, match="unknown part \"terrain\""):
        ce.VectorEnv(SC, 1, observe=("map", "terrain"))
    with pytest.raises(TypeError, match="sequence of part names"):
        ce.VectorEnv(SC, 1, observe="map")


def test_same_step_autoreset_flies_the_episodes_next_step_does():
    """Actions a function of the step within the episode: both modes fly
    the same episodes (reset observation to final), and the next episode
    has the next seed; same-step only saves next-step's reset step."""

    def episodes(mode, calls):
        env = ce.VectorEnv(SC, 2, steps=6, seed=11, autoreset=mode)
        obs, info = env.reset()
        eps, cur = [], [(obs["map"].copy(), info["seed"].copy())]
        for _ in range(calls):
            obs, r, t, tr, info = env.step(np.repeat((info["step"] % 3)[:, None], 5, axis=1))
            if mode == "same_step" and "final_obs" in info:
                cur.append((info["final_obs"]["map"].copy(), info["final_info"]["seed"].copy()))
                eps.append(cur)
                cur = []
            elif mode == "next_step" and info["step"][0] == 0:
                eps.append(cur)
                cur = []
            cur.append((obs["map"].copy(), info["seed"].copy()))
        return eps

    nxt, same = episodes("next_step", 3 * 7), episodes("same_step", 3 * 6)
    assert len(nxt) == len(same) == 3
    for a, b in zip(nxt, same):
        assert len(a) == len(b) == 7
        for (x, sx), (y, sy) in zip(a, b):
            np.testing.assert_array_equal(x, y)
            np.testing.assert_array_equal(sx, sy)
    assert [e[0][1].tolist() for e in same] == [[11, 12], [13, 14], [15, 16]]
    env = ce.VectorEnv(SC, 2, steps=6, autoreset="same_step")
    assert str(env.metadata["autoreset_mode"]).lower().endswith("same_step")


def test_a_seed_list_seeds_each_copy_and_its_later_episodes():
    env = ce.VectorEnv(SC, 3, steps=2, seed=0)
    obs, info = env.reset(seed=[7, 3, 21])
    assert info["seed"].tolist() == [7, 3, 21]
    for _ in range(3):
        obs, r, t, tr, info = env.step(np.zeros((3, 5), np.int64))
    assert info["seed"].tolist() == [10, 6, 24]
    one = ce.VectorEnv(SC, 1, steps=2)
    np.testing.assert_array_equal(one.reset(seed=3)[0]["map"][0], env.reset(seed=[7, 3, 21])[0]["map"][1])
    with pytest.raises(ValueError, match="2 seeds for 3 environments"):
        env.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="non-negative"):
        env.reset(seed=[1, -2, 3])


def test_the_agent_vector_env_is_a_gymnasium_vector_env_its_wrappers_take():
    import gymnasium
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    env = ce.AgentVectorEnv(SC, 2, steps=5, seed=0, obs="flat", builtin={"vehicle_4": "random"})
    assert isinstance(env, gymnasium.vector.VectorEnv)
    assert env.num_envs == 2 * 4 and env.learners == [0, 1, 2, 3]
    assert env.observation_space.shape == (8,) + env.single_observation_space.shape
    rec = RecordEpisodeStatistics(env)
    obs, info = rec.reset(seed=0)
    assert obs.shape == (8, env.single_observation_space.shape[0]) and info["planner_action"].shape == (8,)
    total, seen = np.zeros(8), None
    for k in range(7):
        obs, r, t, tr, info = rec.step(info["planner_action"])
        assert r.shape == t.shape == tr.shape == (8,)
        total += r if seen is None else 0
        if "episode" in info:
            seen = info["episode"]
    # One episode of 5 steps; the team's return on each of its vehicles.
    assert seen is not None and seen["l"].tolist() == [5] * 8
    np.testing.assert_allclose(seen["r"], total, rtol=1e-6)
    assert np.all(seen["r"][:4] == seen["r"][0]) and np.all(seen["r"][4:] == seen["r"][4])
    same = ce.AgentVectorEnv(SC, 2, steps=5, seed=0, autoreset="same_step", obs="flat")
    same.reset()
    for k in range(5):
        obs, r, t, tr, info = same.step(np.zeros(10, np.int64))
    assert tr.all() and info["final_obs"].shape == obs.shape and info["_final_obs"].all()
    assert same.action_masks().shape == (10, same.single_action_space.n)


def test_the_parallel_env_has_a_state_space_its_state_is_in():
    p = ce.parallel_env(SC)
    p.reset(seed=0)
    s = p.state()
    assert p.state_space.shape == s.shape and p.state_space.contains(s)


def test_supersuits_route_to_sb3_vec_envs_runs_across_processes():
    ss = pytest.importorskip("supersuit")
    p = ce.parallel_env(SC, obs="flat", steps=6)
    v = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(p), 2, num_cpus=1, base_class="gymnasium")
    obs, info = v.reset(seed=0)
    assert obs.shape == (10, p.observation_space("vehicle_0").shape[0])
    for _ in range(8):
        obs, r, t, tr, info = v.step(np.zeros(10, np.int64))
    assert obs.shape[0] == 10
    v.close()


def _cem_returns(W, seeds, steps):
    """Copy c flies the linear policy W[c] (m, D + 1), argmax over the
    feasible candidates, for one episode; each copy's return."""
    env = ce.VectorEnv(SC, len(W), steps=steps, obs="flat", autoreset="disabled", observe=("map", "terms", "action_mask"))
    x, info = env.reset(seed=list(seeds))
    total = np.zeros(len(W))
    for _ in range(steps):
        xb = np.concatenate([x, np.ones(x.shape[:2] + (1,), np.float32)], axis=2)
        scores = np.where(info["action_mask"].astype(bool), np.einsum("cmd,cnd->cnm", W, xb), -np.inf)
        x, r, t, tr, info = env.step(scores.argmax(axis=2))
        total += r[:, 0]
    return total


def test_a_small_numpy_learner_beats_random_on_held_out_seeds():
    """The cross-entropy method on a linear policy over the flat observation
    (the map patch and the candidates' terms), 20 generations of 32 on
    seeds 1000-1031, then 16 held-out seeds (50-65): measured 22.99 points
    of uncertainty removed in 300 steps, against random's 20.82 (and the
    planner's 25.36). Deterministic: the same numbers every run."""
    steps = 300
    probe = ce.VectorEnv(SC, 1, observe=("map", "terms", "action_mask"), obs="flat")
    d, m = probe.single_observation_space.shape[0], probe.single_action_space.n
    rng = np.random.default_rng(0)
    mu, sd = np.zeros((m, d + 1)), np.full((m, d + 1), 0.5)
    train = list(range(1000, 1032))
    for _ in range(20):
        W = mu + sd * rng.standard_normal((32, m, d + 1))
        elite = W[np.argsort(-_cem_returns(W, train, steps), kind="stable")[:6]]
        mu, sd = elite.mean(0), elite.std(0) + 0.05
    held = list(range(50, 66))
    learned = _cem_returns(np.repeat(mu[None], len(held), 0), held, steps).mean()
    env = ce.VectorEnv(SC, len(held), steps=steps, autoreset="disabled", observe=("action_mask",))
    _, info = env.reset(seed=held)
    pick = np.random.default_rng(1)
    mask = env.action_masks()
    random = np.zeros(len(held))
    for _ in range(steps):
        _, r, t, tr, info = env.step((pick.random(mask.shape) * mask).argmax(axis=2))
        mask = env.action_masks()
        random += r[:, 0]
    assert learned > random.mean() + 1.0, (learned, random.mean())


def test_the_sb3_adapter_hands_sb3_what_it_expects(monkeypatch):
    """coop.env.sb3 without stable-baselines3 installed: its base class
    replaced by a stand-in with SB3's constructor, the adapter's own logic
    (terminal observations, episode returns, time-limit flags, masks) is
    what is checked."""
    import importlib
    import sys
    import types

    class VecEnv:  # SB3's base: num_envs and the two spaces
        def __init__(self, num_envs, observation_space, action_space):
            self.num_envs, self.observation_space, self.action_space = num_envs, observation_space, action_space

    if importlib.util.find_spec("stable_baselines3") is None:
        for name, attrs in (
            ("stable_baselines3", {}),
            ("stable_baselines3.common", {}),
            ("stable_baselines3.common.vec_env", {"VecEnv": VecEnv}),
        ):
            monkeypatch.setitem(sys.modules, name, types.SimpleNamespace(**attrs))
    monkeypatch.delitem(sys.modules, "coop.env.sb3", raising=False)
    sb3 = importlib.import_module("coop.env.sb3")
    env = sb3.SB3VecEnv(SC, 2, steps=4, seed=3)
    assert env.num_envs == 10 and env.observation_space.shape == (env.env.single_observation_space.shape[0],)
    obs = env.reset()
    assert obs.shape == (10, env.observation_space.shape[0])
    returns = np.zeros(10)
    for k in range(4):
        env.step_async(np.ones(10, np.int64))
        obs, rewards, dones, infos = env.step_wait()
        returns += rewards
        assert rewards.dtype == np.float32 and len(infos) == 10
    # The episode ended at step 4 for every vehicle of both copies: SB3's
    # keys are there, the observation returned is the next episode's.
    assert dones.all()
    for j, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True
        assert info["episode"]["l"] == 4
        assert info["episode"]["r"] == pytest.approx(returns[j], rel=1e-6)
        assert info["terminal_observation"].shape == obs[j].shape
        assert not np.array_equal(info["terminal_observation"], obs[j])
    assert env.action_masks().shape == (10, env.action_space.n) and env.action_masks().dtype == bool
    assert len(env.env_method("action_masks")) == 10
    env.close()
