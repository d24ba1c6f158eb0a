"""Multi-agent learning environments over coop's search variants.

Two interfaces over one Rust engine (``coop_core::run::env``):

- :func:`parallel_env` returns a PettingZoo ``ParallelEnv``: agents
  ``vehicle_0 ... vehicle_{N-1}`` (those not left to a built-in strategy),
  each with a ``Discrete(m)`` action (the m candidate moves, infeasible ones
  masked by ``action_mask`` in the observation) and a ``Dict`` observation.
- :class:`VectorEnv` steps ``num_envs`` copies at once in Rust (rayon, the
  GIL released), taking an ``(num_envs, N)`` action array and returning
  stacked numpy arrays, with Gymnasium's next-step autoreset.

Each agent observes (see docs/rl.md for the full description):

``map``  (P, P) float32
    its own search map's certainty around the pose it chooses from,
    rotated into its heading (row 0 ahead, column 0 to its left), cells
    ``patch_cell`` metres apart, 0 outside the region;
``pose`` (3,) float32
    x, y and heading (radians) of that pose (p(k+q) when the variant plans
    q steps ahead: the move chosen now is flown q steps later);
``others`` (K, 4) float32, ``others_mask`` (K,) int8
    the plan points it knows of the others within ``others_range``, nearest
    first: ahead and left offsets in its frame, relative heading, distance;
``raw_terms``, ``terms`` (m, T) float32
    the candidates' cost terms, raw and normalised as the planner
    normalises them (0 for infeasible candidates);
``action_mask`` (m,) int8
    the candidates the boundary rule allows.

The reward, shared by the team, is each step's reduction of the team's
uncertainty in percentage points of the region (``reward="uncertainty"``),
or its gain in target probability found (``"target_gain"``; the default
where the scenario has a target prior). ``infos`` carry the metrics
``coop run`` reports, the step, the seed and ``planner_action``: the
chapter's planner's choice, so that playing it reproduces the planner.

Needs gymnasium and pettingzoo: the ``rl`` extra, ``pip install
"./crates/coop-py[rl]"`` from the repository root (or ``pip install
gymnasium pettingzoo``).
"""

from __future__ import annotations

import functools
import math
import numbers
import os
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from .. import _coop

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - depends on the install
    raise ImportError(
        "coop.env needs gymnasium and pettingzoo: pip install gymnasium pettingzoo "
        "(or, from the repository root, pip install './crates/coop-py[rl]')"
    ) from e

__all__ = [
    "VectorEnv",
    "AgentVectorEnv",
    "SearchParallelEnv",
    "parallel_env",
    "BUILTIN_STRATEGIES",
    "OBSERVE_PARTS",
    "OPTIONS",
]

#: The strategies a vehicle can be left to (``builtin={"vehicle_2": "zamboni"}``):
#: the engine's own list, every strategy but ``external``.
BUILTIN_STRATEGIES: Tuple[str, ...] = tuple(_coop.BUILTIN_STRATEGIES)

#: The parts of an observation ``observe=`` can name (the engine's list):
#: ``map``, ``pose``, ``others`` (with ``others_mask``), ``terms`` (``raw_terms``
#: and ``terms``), ``action_mask``, and ``planner_action`` (in ``infos``).
#: The candidates' cost terms are most of a step's cost: without ``terms``
#: and ``planner_action`` they are not computed.
OBSERVE_PARTS: Tuple[str, ...] = tuple(_coop.OBSERVE_PARTS)

#: The observation keys each part gives.
_PART_KEYS: Dict[str, Tuple[str, ...]] = {
    "map": ("map",),
    "pose": ("pose",),
    "others": ("others", "others_mask"),
    "terms": ("raw_terms", "terms"),
    "action_mask": ("action_mask",),
    "planner_action": (),
}

#: Every option the environments take, with its default.
OPTIONS: Dict[str, Any] = {
    "patch": 11,
    "patch_cell": None,
    "max_others": None,
    "others_range": None,
    "reward": "auto",
    "builtin": None,
    "steps": None,
    "log_dir": None,
    "infeasible": "nearest",
    "observe": None,
    "obs": "dict",
}

ObsDict = Dict[str, np.ndarray]


def _is_int(x: Any) -> bool:
    """Whether ``x`` is an integer (numpy's included), not a bool."""
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def _check_seed(seed: Any) -> None:
    if seed is not None and not (_is_int(seed) and seed >= 0):
        raise ValueError(f"seed must be a non-negative integer (got {seed!r})")


def _agent_index(key: Any, what: str) -> int:
    """The vehicle index of ``key`` (``"vehicle_3"`` or 3); the engine
    checks that the vehicle exists."""
    if isinstance(key, str) and key.startswith("vehicle_") and key[8:].isdigit():
        return int(key[8:])
    if _is_int(key) and key >= 0:
        return int(key)
    raise ValueError(f"{what}: {key!r} is not an agent (a name such as 'vehicle_0', or a vehicle index)")


_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1


def _out_of_range(who: str, action: Any, m: int) -> str:
    return f"{who}: action {int(action)} is out of range (a candidate index in 0..{m}, or -1)"


def _check_options(options: Mapping[str, Any]) -> Dict[str, Any]:
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise TypeError(
            f"unknown option{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
            f"the options are {', '.join(OPTIONS)}"
        )
    out = dict(OPTIONS)
    out.update(options)
    return out


class _Core:
    """The Rust batch and what the Python interfaces need of it."""

    def __init__(
        self,
        scenario: Any,
        variant: Optional[str],
        num_envs: int,
        seed: Optional[int],
        autoreset: str,
        threads: Optional[int],
        max_memory: Optional[int],
        options: Mapping[str, Any],
    ) -> None:
        o = _check_options(options)
        # A path becomes a Scenario here, so that an environment pickles
        # with its scenario's text, not a path another process may not see.
        if not isinstance(scenario, _coop.Scenario):
            scenario = _coop.load(scenario)
        #: What rebuilds this batch (pickling).
        self.args = (scenario, variant, num_envs, seed, autoreset, threads, max_memory, dict(options))
        if o["obs"] not in ("dict", "flat"):
            raise ValueError(f"obs must be 'dict' or 'flat' (got {o['obs']!r})")
        parts = o["observe"]
        if parts is None:
            parts = OBSERVE_PARTS
        elif isinstance(parts, str) or not all(isinstance(x, str) for x in parts):
            raise TypeError(f"observe must be a sequence of part names such as ('map', 'pose', 'others') (got {parts!r})")
        parts = list(parts)
        builtin: List[Tuple[int, str]] = []
        if o["builtin"] is not None and not isinstance(o["builtin"], Mapping):
            raise TypeError(f"builtin must be a dict from agent to strategy name (got {type(o['builtin']).__name__})")
        for key, name in dict(o["builtin"] or {}).items():
            i = _agent_index(key, "builtin")
            if i > _INT64_MAX:
                raise ValueError(f"builtin: there is no vehicle_{i}")
            if not isinstance(name, str):
                raise TypeError(f"builtin: vehicle_{i}'s strategy must be a name such as 'planner' (got {name!r})")
            builtin.append((i, name))
        for key in ("patch", "max_others", "steps"):
            v = o[key]
            if v is not None and not _is_int(v):
                raise TypeError(f"{key} must be an integer (got {v!r})")
        for key in ("patch_cell", "others_range"):
            v = o[key]
            if v is not None and (isinstance(v, bool) or not isinstance(v, numbers.Real)):
                raise TypeError(f"{key} must be a number (got {v!r})")
        if not isinstance(o["reward"], str):
            raise TypeError(f"reward must be 'auto', 'uncertainty' or 'target_gain' (got {o['reward']!r})")
        # Below zero a count would not convert; the engine names the range
        # of each (zero patch cells or steps among what it refuses).
        for key, v, what in (("patch", o["patch"], "a positive integer"), ("max_others", o["max_others"], ">= 0"), ("steps", o["steps"], "a positive integer")):
            if v is not None and v < 0:
                raise ValueError(f"`{key}` must be {what} (got {v})")
        if not (_is_int(num_envs) and num_envs >= 1):
            raise ValueError(f"num_envs must be a positive integer (got {num_envs!r})")
        _check_seed(seed)
        if threads is not None and not (_is_int(threads) and threads >= 0):
            raise ValueError(f"threads must be a non-negative integer (got {threads!r})")
        if max_memory is not None:
            if not _is_int(max_memory):
                raise TypeError(f"max_memory must be an integer number of bytes (got {max_memory!r})")
            if max_memory < 0:
                raise ValueError(f"max_memory must be a non-negative integer (got {max_memory})")
        batch = {
            "num_envs": int(num_envs),
            "seed": None if seed is None else int(seed),
            "autoreset": autoreset == "next_step",
            "threads": 0 if threads is None else int(threads),
            "max_memory": None if max_memory is None else int(max_memory),
        }
        config = {
            "patch": int(o["patch"]),
            "patch_cell": None if o["patch_cell"] is None else float(o["patch_cell"]),
            "max_others": None if o["max_others"] is None else int(o["max_others"]),
            "others_range": None if o["others_range"] is None else float(o["others_range"]),
            "reward": o["reward"],
            "builtin": builtin,
            "steps": None if o["steps"] is None else int(o["steps"]),
            "log_dir": None if o["log_dir"] is None else os.fspath(o["log_dir"]),
            "infeasible": str(o["infeasible"]),
            "observe": parts,
        }
        self.raw = _coop._VectorEnv(scenario, variant, batch, config)
        self.n, self.m, self.t, self.p, self.k = self.raw.dims
        self.num_envs = int(num_envs)
        self.learners: List[int] = list(self.raw.learners)
        self.term_names: List[str] = list(self.raw.term_names)
        self.metric_names: List[str] = list(self.raw.metric_names)
        self.width, self.height, self.cell = self.raw.region
        #: The parts observed, in the observation's order, and their keys.
        self.parts: Tuple[str, ...] = tuple(x for x in OBSERVE_PARTS if x in parts)
        self.keys: Tuple[str, ...] = tuple(k for x in self.parts for k in _PART_KEYS[x])
        self.flat = o["obs"] == "flat"
        self.dict_space = self._agent_space()
        #: With ``obs="flat"``: where each key lies in the flat vector
        #: (every observed key but ``action_mask``, in order).
        self.flat_layout: List[Tuple[str, int, int, Tuple[int, ...]]] = []
        at = 0
        for key in self.keys:
            if key == "action_mask":
                continue
            shape = self.dict_space[key].shape
            size = int(np.prod(shape))
            self.flat_layout.append((key, at, at + size, shape))
            at += size
        self.flat_size = at
        self.agent_space: spaces.Space = self._flat_space() if self.flat else self.dict_space

    def _flat_space(self) -> spaces.Box:
        low = np.concatenate([np.broadcast_to(self.dict_space[k].low, shape).ravel().astype(np.float32) for k, _, _, shape in self.flat_layout] or [np.zeros(0, np.float32)])
        high = np.concatenate([np.broadcast_to(self.dict_space[k].high, shape).ravel().astype(np.float32) for k, _, _, shape in self.flat_layout] or [np.zeros(0, np.float32)])
        return spaces.Box(low, high, dtype=np.float32)

    def observation(self, obs: ObsDict) -> Union[ObsDict, np.ndarray]:
        """The observed keys of the engine's arrays ``(num_envs, N, ...)``,
        as a dict or (``obs="flat"``) one ``(num_envs, N, D)`` float32 array."""
        if not self.flat:
            return {k: obs[k] for k in self.keys}
        e, n = self.num_envs, self.n
        out = np.empty((e, n, self.flat_size), dtype=np.float32)
        for key, a, b, _ in self.flat_layout:
            out[:, :, a:b] = obs[key].reshape(e, n, b - a)
        return out

    def _agent_space(self) -> spaces.Dict:
        p, k, m, t = self.p, self.k, self.m, self.t
        f32 = np.float32
        pi = f32(math.pi)
        every = spaces.Dict(
            {
                "map": spaces.Box(0.0, 1.0, (p, p), f32),
                "pose": spaces.Box(
                    np.array([0.0, 0.0, -pi], f32), np.array([self.width, self.height, pi], f32), dtype=f32
                ),
                "others": spaces.Box(-np.inf, np.inf, (k, 4), f32),
                "others_mask": spaces.Box(0, 1, (k,), np.int8),
                "raw_terms": spaces.Box(-np.inf, np.inf, (m, t), f32),
                "terms": spaces.Box(-np.inf, np.inf, (m, t), f32),
                "action_mask": spaces.Box(0, 1, (m,), np.int8),
            }
        )
        return spaces.Dict({k: every[k] for k in self.keys})

    def actions_array(self, actions: Any) -> np.ndarray:
        """``actions`` as the (num_envs, N) int64 array the engine takes."""
        a = np.asarray(actions)
        want = (self.num_envs, self.n)
        if a.dtype.kind not in "iu" and not (a.dtype == object and a.size and all(_is_int(x) for x in a.flat)):
            raise TypeError(f"actions must be integers (candidate indices), shape {want}; got dtype {a.dtype}")
        if a.shape != want:
            if self.num_envs == 1 and a.shape == (self.n,):
                a = a.reshape(want)
            else:
                raise ValueError(
                    f"actions must have shape {want} (num_envs, vehicles), one candidate index per vehicle; got {a.shape}"
                )
        # Beyond int64 (Python integers of any size, uint64) the engine
        # could not even be given the value: name the first such action.
        if a.dtype == object:
            big = np.array([not _INT64_MIN <= int(x) <= _INT64_MAX for x in a.flat], dtype=bool).reshape(a.shape)
        elif a.dtype.kind == "u" and a.dtype.itemsize == 8:
            big = a > _INT64_MAX
        else:
            big = None
        if big is not None and big.any():
            e, v = (int(i) for i in np.argwhere(big)[0])
            raise ValueError(_out_of_range(f"env {e}, vehicle_{v}", a[e, v], self.m))
        return np.ascontiguousarray(a, dtype=np.int64)


_AUTORESET = {True: "next_step", False: "disabled", "next_step": "next_step", "same_step": "same_step", "disabled": "disabled"}


def _autoreset_mode(autoreset: Any) -> str:
    try:
        return _AUTORESET[autoreset]
    except (KeyError, TypeError):
        raise ValueError(
            f"autoreset must be 'next_step', 'same_step', 'disabled' (or True / False) (got {autoreset!r})"
        ) from None


def _gym_autoreset(mode: str) -> Any:
    """Gymnasium's ``AutoresetMode`` for ``mode``."""
    m = getattr(gymnasium.vector, "AutoresetMode", None)
    if m is None:  # pragma: no cover - gymnasium < 1.1
        return {"next_step": "NextStep", "same_step": "SameStep", "disabled": "Disabled"}[mode]
    return {"next_step": m.NEXT_STEP, "same_step": m.SAME_STEP, "disabled": m.DISABLED}[mode]


def _seed_arg(seed: Any, copies: int) -> Union[None, int, List[int]]:
    """``seed`` (None, an int, or one int per copy) checked."""
    if seed is None or _is_int(seed):
        _check_seed(seed)
        return None if seed is None else int(seed)
    if isinstance(seed, (list, tuple, np.ndarray)):
        seeds = list(seed)
        if len(seeds) != copies:
            raise ValueError(f"seed: {len(seeds)} seeds for {copies} environments (give one per environment, or one int)")
        for x in seeds:
            _check_seed(x)
        return [int(x) for x in seeds]
    raise ValueError(f"seed must be a non-negative integer or a list of them (got {seed!r})")


def _rebuild(cls: Any, args: Tuple[Any, ...]) -> Any:
    scenario, variant, num_envs, seed, autoreset, threads, max_memory, options = args
    return cls(scenario, num_envs, variant, seed=seed, threads=threads, autoreset=autoreset, max_memory=max_memory, **options)


class _Rebuilt:
    """Pickles and deep-copies a batch as what built it (`_batch_args`):
    the copy is a new batch at its first episode."""

    def _batch_args(self) -> Tuple[Any, ...]:
        raise NotImplementedError

    def __reduce__(self) -> Tuple[Any, ...]:
        return (_rebuild, (type(self), self._batch_args()))

    def __deepcopy__(self, memo: Dict[int, Any]) -> Any:
        return _rebuild(type(self), self._batch_args())


class VectorEnv(_Rebuilt):
    """``num_envs`` copies of one search variant, stepped at once in Rust.

    Rows follow the vehicles (N of them, built-in ones included: their
    actions are ignored). ``step(actions)`` takes an ``(num_envs, N)``
    integer array and returns ``(observations, rewards, terminations,
    truncations, infos)``: the observation (a dict of ``(num_envs, N, ...)``
    arrays, or with ``obs="flat"`` one ``(num_envs, N, D)`` float32 array),
    then ``(num_envs, N)`` arrays (the reward is the team's, on every row),
    then a dict of arrays: every metric ``coop run`` reports ``(num_envs,)``,
    ``step``, ``seed``, ``planner_action`` ``(num_envs, N)`` (when
    observed) and, with ``obs="flat"``, ``action_mask`` ``(num_envs, N, m)``.

    Copy i's first episode has seed ``seed + i`` and its j-th
    ``seed + i + j * num_envs`` (``reset(seed=[s_0, ...])`` gives copy i
    ``s_i + j * num_envs``). ``autoreset`` is Gymnasium's mode:
    ``"next_step"`` (the default; ``True``): a copy whose episode ended
    (truncated at ``steps``, or every vehicle stopped) is reset at the next
    ``step``, whose actions for it are ignored and whose reward for it is
    0; ``"same_step"``: it is reset within the step that ended it, the
    observation returned being the new episode's first, the last one in
    ``infos["final_obs"]`` and its infos in ``infos["final_info"]``
    (``infos["_final_obs"]`` marks the copies reset); ``"disabled"``
    (``False``): never. Results do not depend on ``threads`` (default:
    one per core); a batch of fewer than 16 copies of a small team steps
    on the calling thread, where a pool would cost more than it saves.

    Options (keywords): ``patch`` (P, default 11), ``patch_cell`` (metres,
    default the map's cell), ``max_others`` (K, default N - 1),
    ``others_range`` (metres, default the channel's range), ``reward``
    (``"auto"``, ``"uncertainty"``, ``"target_gain"``), ``builtin`` (a dict
    from agent to one of :data:`BUILTIN_STRATEGIES`), ``steps`` (per
    episode, default the scenario's), ``log_dir`` (write each episode to an
    MCAP log there), ``infeasible`` (what a masked candidate given as an
    action does: ``"nearest"``, the default, flies the feasible candidate
    nearest in turn to it, so that samplers ignoring the mask still move;
    ``"error"`` refuses the step, naming the agent), ``observe`` (the parts
    of :data:`OBSERVE_PARTS` to observe, default all; the cost terms and
    ``planner_action`` are computed only when named), ``obs`` (``"dict"``,
    the default, or ``"flat"``: see :attr:`flat_layout`).

    An environment pickles and deep-copies as what it was built from (the
    scenario's text, the variant, the options and the seed): the copy is
    a new batch at its first episode, to be reset; the episode in progress
    is not carried over.
    """

    metadata: Dict[str, Any] = {"autoreset_mode": _gym_autoreset("next_step")}

    def __init__(
        self,
        scenario: Any,
        num_envs: int,
        variant: Optional[str] = None,
        *,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        autoreset: Any = "next_step",
        max_memory: Optional[int] = None,
        **options: Any,
    ) -> None:
        mode = _autoreset_mode(autoreset)
        self._core = _Core(scenario, variant, num_envs, seed, mode, threads, max_memory, options)
        c = self._core
        self.autoreset_mode: str = mode
        self.metadata = {"autoreset_mode": _gym_autoreset(mode)}
        self.num_envs: int = c.num_envs
        self.num_vehicles: int = c.n
        self.agents: List[str] = [f"vehicle_{i}" for i in range(c.n)]
        self.learners: List[int] = c.learners
        self.term_names: List[str] = c.term_names
        self.metric_names: List[str] = c.metric_names
        self.variant: str = c.raw.variant
        self.steps: int = c.raw.steps
        self.reward: str = c.raw.reward_kind
        #: The parts observed (:data:`OBSERVE_PARTS`) and the keys they give.
        self.observe: Tuple[str, ...] = c.parts
        #: With ``obs="flat"``: ``(key, start, stop, shape)`` of each key in
        #: one vehicle's flat vector, in order (``action_mask`` is not in it:
        #: it is ``infos["action_mask"]`` and :meth:`action_masks`).
        self.flat_layout: List[Tuple[str, int, int, Tuple[int, ...]]] = c.flat_layout if c.flat else []
        #: One vehicle's observation and action.
        self.single_observation_space: spaces.Space = c.agent_space
        self.single_action_space = spaces.Discrete(c.m)
        #: The batch's: (num_envs, N, ...) arrays and (num_envs, N) actions.
        if c.flat:
            s = c.agent_space
            self.observation_space: spaces.Space = spaces.Box(
                np.broadcast_to(s.low, (c.num_envs, c.n) + s.shape),
                np.broadcast_to(s.high, (c.num_envs, c.n) + s.shape),
                dtype=s.dtype,
            )
        else:
            self.observation_space = spaces.Dict(
                {
                    key: spaces.Box(
                        np.broadcast_to(s.low, (c.num_envs, c.n) + s.shape),
                        np.broadcast_to(s.high, (c.num_envs, c.n) + s.shape),
                        dtype=s.dtype,
                    )
                    for key, s in c.agent_space.spaces.items()
                }
            )
        self.action_space = spaces.MultiDiscrete(np.full((c.num_envs, c.n), c.m))
        self._mask: Optional[np.ndarray] = None
        self._closed = False

    def _batch_args(self) -> Tuple[Any, ...]:
        return self._core.args

    def _infos(self, obs: ObsDict, rest: Dict[str, np.ndarray]) -> Dict[str, np.ndarray]:
        infos = {name: rest["metrics"][:, j] for j, name in enumerate(self.metric_names)}
        infos["step"] = rest["step"]
        infos["seed"] = rest["seed"]
        if "planner_action" in self.observe:
            infos["planner_action"] = rest["planner_action"]
        if self._core.flat and "action_mask" in self.observe:
            infos["action_mask"] = obs["action_mask"]
        return infos

    def _out(self, obs: ObsDict, rest: Dict[str, np.ndarray]) -> Tuple[Any, Dict[str, np.ndarray]]:
        if "action_mask" in self.observe:
            self._mask = obs["action_mask"]
        return self._core.observation(obs), self._infos(obs, rest)

    def reset(
        self, *, seed: Any = None, options: Optional[Mapping[str, Any]] = None
    ) -> Tuple[Any, Dict[str, np.ndarray]]:
        """Resets every copy (copy i to ``seed + i`` when ``seed`` is an
        int, to ``seed[i]`` when it is a list of one seed per copy, else to
        its next episode); returns ``(observations, infos)``."""
        if options:
            raise TypeError(f"reset takes no options (got {sorted(options)})")
        seeds = _seed_arg(seed, self.num_envs)
        if isinstance(seeds, list):
            obs, rest = self._core.raw.reset_each(seeds)
        else:
            obs, rest = self._core.raw.reset(seeds)
        return self._out(obs, rest)

    def step(self, actions: Any) -> Tuple[Any, np.ndarray, np.ndarray, np.ndarray, Dict[str, np.ndarray]]:
        """Steps every copy; see the class."""
        a = self._core.actions_array(actions)
        obs, rest = self._core.raw.step(a)
        truncated = np.repeat(rest["truncated"][:, None], self.num_vehicles, axis=1)
        reward, terminated = rest["reward"], rest["terminated"]
        if self.autoreset_mode != "same_step":
            o, infos = self._out(obs, rest)
            return o, reward, terminated, truncated, infos
        ended = rest["truncated"] | terminated.all(axis=1)
        if not ended.any():
            o, infos = self._out(obs, rest)
            return o, reward, terminated, truncated, infos
        # Copies: the rows reset are overwritten below.
        final_obs = self._core.observation({k: v.copy() for k, v in obs.items()})
        final_info = {k: v.copy() for k, v in self._infos(obs, rest).items()}
        new_obs, new_rest, reset = self._core.raw.reset_done()
        reset = np.asarray(reset, dtype=bool)
        for key, arr in new_obs.items():
            if arr.shape[:1] == reset.shape:
                obs[key][reset] = arr[reset]
        for key in ("metrics", "step", "seed", "planner_action"):
            arr = new_rest[key]
            if arr.shape[:1] == reset.shape:
                rest[key][reset] = arr[reset]
        o, infos = self._out(obs, rest)
        infos["final_obs"] = final_obs
        infos["final_info"] = final_info
        infos["_final_obs"] = reset
        infos["_final_info"] = reset
        return o, reward, terminated, truncated, infos

    def action_masks(self) -> np.ndarray:
        """The last observation's feasible candidates, ``(num_envs, N, m)``
        bool (sb3-contrib's masked algorithms ask for it so)."""
        if self._mask is None:
            raise ValueError("no action mask: reset() first, and observe 'action_mask'")
        return self._mask.astype(bool)

    def team_map(self, i: int = 0) -> np.ndarray:
        """Copy ``i``'s team map (rows, cols), row 0 at y = 0."""
        return self._core.raw.team_map(i)

    def poses(self, i: int = 0) -> np.ndarray:
        """Copy ``i``'s vehicles' poses p(k), (N, 3)."""
        return self._core.raw.poses(i)

    def close(self) -> None:
        """Writes the logs of the episodes in progress (when logging)."""
        if not self._closed:
            self._closed = True
            self._core.raw.flush()

    def __repr__(self) -> str:
        return f"VectorEnv({self.num_envs} copies of {self.variant!r}, {self.num_vehicles} vehicles)"


class AgentVectorEnv(_Rebuilt, gymnasium.vector.VectorEnv):  # type: ignore[misc]
    """A ``gymnasium.vector.VectorEnv`` in which each learning vehicle of
    each of ``copies`` copies is one sub-environment (``num_envs = copies
    x learners``, copy-major): the shape of shared-parameter learning, so
    that Gymnasium's vector wrappers (``RecordEpisodeStatistics``) and
    single-agent libraries take it as it is.

    ``single_observation_space`` is one vehicle's (a ``Dict``, or with
    ``obs="flat"`` a ``Box``), ``single_action_space`` ``Discrete(m)``;
    rewards, terminations and truncations are ``(num_envs,)``. A vehicle's
    sub-environment ends when its copy's episode does (truncated at
    ``steps``, or every vehicle stopped): a vehicle stopped before then
    (lost, out of fuel, engaged) goes on observing its copy, its actions
    ignored, with the team's reward. ``infos`` hold the copy's metrics,
    ``step`` and ``seed`` on each of its vehicles' rows, ``planner_action``
    and (with ``obs="flat"``) ``action_mask``. ``reset(seed=...)`` takes an
    int or one seed per copy. Arguments and options: :class:`VectorEnv`'s
    (``autoreset``: ``"next_step"`` or ``"same_step"``).
    """

    def __init__(
        self,
        scenario: Any,
        copies: int,
        variant: Optional[str] = None,
        *,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        autoreset: Any = "next_step",
        max_memory: Optional[int] = None,
        **options: Any,
    ) -> None:
        self.team = VectorEnv(
            scenario, copies, variant, seed=seed, threads=threads, autoreset=autoreset, max_memory=max_memory, **options
        )
        t = self.team
        if t.autoreset_mode == "disabled":
            raise ValueError("AgentVectorEnv needs autoreset 'next_step' or 'same_step'")
        self.copies: int = t.num_envs
        self.learners: List[int] = list(t.learners)
        if not self.learners:
            raise ValueError("builtin: every vehicle is left to a built-in strategy; no agent is left to learn")
        self.num_envs = self.copies * len(self.learners)
        self.metadata = dict(t.metadata)
        self.single_observation_space = t.single_observation_space
        self.single_action_space = t.single_action_space
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._rows = np.array(self.learners)

    def _batch_args(self) -> Tuple[Any, ...]:
        return self.team._core.args

    def _agents(self, x: Any) -> Any:
        """(copies, N, ...) rows of the learners as (num_envs, ...)."""
        if isinstance(x, dict):
            return {k: self._agents(v) for k, v in x.items()}
        x = np.asarray(x)
        return x[:, self._rows].reshape((self.num_envs,) + x.shape[2:])

    def _per_copy(self, x: np.ndarray) -> np.ndarray:
        """(copies, ...) values on each of the copy's learners' rows."""
        return np.repeat(np.asarray(x), len(self.learners), axis=0)

    def _infos(self, infos: Dict[str, Any]) -> Dict[str, Any]:
        out: Dict[str, Any] = {}
        for key, v in infos.items():
            if key.startswith("_final"):
                out[key] = self._per_copy(v)
            elif key == "final_obs":
                out[key] = self._agents(v)
            elif key == "final_info":
                out[key] = self._infos(v)
            elif key in ("planner_action", "action_mask"):
                out[key] = self._agents(v)
            else:
                out[key] = self._per_copy(v)
        return out

    def reset(self, *, seed: Any = None, options: Optional[Mapping[str, Any]] = None) -> Tuple[Any, Dict[str, Any]]:
        """Resets every copy (see :meth:`VectorEnv.reset`: an int, or one
        seed per copy)."""
        obs, infos = self.team.reset(seed=seed, options=options)
        return self._agents(obs), self._infos(infos)

    def step(self, actions: Any) -> Tuple[Any, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        """Steps with one candidate index per sub-environment."""
        a = np.asarray(actions)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), one candidate index per learning vehicle; got {a.shape}")
        full = np.full((self.copies, self.team.num_vehicles), -1, dtype=np.int64)
        full[:, self._rows] = a.reshape(self.copies, len(self.learners))
        obs, reward, terminated, truncated, infos = self.team.step(full)
        ended = terminated.all(axis=1)
        return (
            self._agents(obs),
            self._per_copy(reward[:, 0]).astype(np.float64),
            self._per_copy(ended),
            self._per_copy(truncated[:, 0]),
            self._infos(infos),
        )

    def action_masks(self) -> np.ndarray:
        """Each sub-environment's feasible candidates, ``(num_envs, m)`` bool."""
        return self._agents(self.team.action_masks())

    def close_extras(self, **kwargs: Any) -> None:
        self.team.close()


def render_frame(team_map: np.ndarray, poses: np.ndarray, cell: float, learners: List[int], scale: Optional[int] = None) -> np.ndarray:
    """An (H, W, 3) uint8 frame: the team map in grey (white certain, north
    up) and each vehicle as a square with a heading tick (learners orange,
    built-in vehicles blue)."""
    rows, cols = team_map.shape
    if scale is None:
        scale = max(1, 512 // max(rows, cols))
    grey = (np.clip(team_map[::-1], 0.0, 1.0) * 255).astype(np.uint8)
    img = np.repeat(np.repeat(grey, scale, axis=0), scale, axis=1)
    frame = np.stack([img, img, img], axis=-1)
    h, w = frame.shape[:2]
    r = max(2, scale * 2)
    for i, (x, y, heading) in enumerate(poses):
        colour = (255, 120, 0) if i in learners else (40, 90, 255)
        px, py = x / cell * scale, h - y / cell * scale
        for t in np.linspace(0.0, 3.0 * r, num=6 * r):
            qx, qy = int(px + t * math.cos(heading)), int(py - t * math.sin(heading))
            if 0 <= qx < w and 0 <= qy < h:
                frame[qy, qx] = colour
        x0, x1 = int(max(px - r, 0)), int(min(px + r + 1, w))
        y0, y1 = int(max(py - r, 0)), int(min(py + r + 1, h))
        frame[y0:y1, x0:x1] = colour
    return frame


try:
    from pettingzoo import ParallelEnv as _ParallelEnv
except ImportError:  # pragma: no cover - depends on the install
    _ParallelEnv = object  # type: ignore[misc, assignment]
    _HAVE_PETTINGZOO = False
else:
    _HAVE_PETTINGZOO = True


class SearchParallelEnv(_ParallelEnv):  # type: ignore[misc, valid-type]
    """A PettingZoo ``ParallelEnv`` over one search variant (see
    :func:`parallel_env`)."""

    metadata = {"name": "coop_search_v0", "render_modes": ["rgb_array"], "is_parallelizable": True, "render_fps": 10}

    def __init__(self, scenario: Any, variant: Optional[str] = None, render_mode: Optional[str] = None, **options: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array' (got {render_mode!r})")
        threads = options.pop("threads", 1)
        seed = options.pop("seed", None)
        self._core = _Core(scenario, variant, 1, seed, "disabled", threads, None, options)
        c = self._core
        self._render_arg = render_mode
        self.render_mode = render_mode
        self.possible_agents: List[str] = [f"vehicle_{i}" for i in c.learners]
        if not self.possible_agents:
            raise ValueError("builtin: every vehicle is left to a built-in strategy; no agent is left to learn")
        self.agents: List[str] = []
        self._index = {a: i for a, i in zip(self.possible_agents, c.learners)}
        self._action_space = spaces.Discrete(c.m)
        self.variant: str = c.raw.variant
        self.steps: int = c.raw.steps
        self.term_names: List[str] = c.term_names
        self.max_cycles = self.steps
        self._obs: Optional[ObsDict] = None
        self._closed = False
        #: The parts observed (:data:`OBSERVE_PARTS`).
        self.observe: Tuple[str, ...] = c.parts
        #: With ``obs="flat"``: where each key lies in an agent's vector (see
        #: :attr:`VectorEnv.flat_layout`; the mask is ``infos[a]["action_mask"]``).
        self.flat_layout = c.flat_layout if c.flat else []
        g_rows, g_cols = round(c.height / c.cell), round(c.width / c.cell)
        #: What :meth:`state` returns: the team's map (rows, cols), for
        #: centralised critics.
        self.state_space = spaces.Box(0.0, 1.0, (g_rows, g_cols), np.float64)

    def __reduce__(self) -> Tuple[Any, ...]:
        scenario, variant, _, seed, _, threads, _, options = self._core.args
        kw = dict(options)
        kw.update(seed=seed, threads=threads, render_mode=self._render_arg)
        return (_rebuild_parallel, (scenario, variant, kw))

    def __deepcopy__(self, memo: Dict[int, Any]) -> "SearchParallelEnv":
        f, args = self.__reduce__()
        return f(*args)

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Dict:
        self._check_agent(agent)
        return self._core.agent_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Discrete:
        self._check_agent(agent)
        return self._action_space

    def _check_agent(self, agent: Any) -> int:
        if agent not in self._index:
            raise ValueError(
                f"{agent!r} is not an agent of this environment (agents: {', '.join(self.possible_agents)})"
            )
        return self._index[agent]

    def _split(self, obs: ObsDict, rest: Dict[str, np.ndarray], agents: List[str]):
        # Views of copy 0's rows, one per agent.
        c = self._core
        seen = c.observation(obs)
        observations = {}
        if c.flat:
            for a in agents:
                observations[a] = seen[0, self._index[a]]
        else:
            rows = {key: arr[0] for key, arr in seen.items()}
            for a in agents:
                i = self._index[a]
                observations[a] = {key: arr[i] for key, arr in rows.items()}
        # As `coop run --json` gives them: null (None) where they do not apply.
        metrics: Dict[str, Optional[float]] = {
            name: (None if x != x else x) for name, x in zip(self._core.metric_names, rest["metrics"][0].tolist())
        }
        metrics["step"] = int(rest["step"][0])
        metrics["seed"] = int(rest["seed"][0])
        planner = rest["planner_action"][0].tolist() if "planner_action" in c.parts else None
        masks = obs["action_mask"][0] if (c.flat and "action_mask" in c.parts) else None
        infos = {}
        for a in agents:
            info = dict(metrics)
            if planner is not None:
                info["planner_action"] = planner[self._index[a]]
            if masks is not None:
                info["action_mask"] = masks[self._index[a]]
            infos[a] = info
        return observations, infos

    def reset(self, seed: Optional[int] = None, options: Optional[Mapping[str, Any]] = None):
        """Starts an episode with master seed ``seed`` (default: the first
        episode's seed, then one more each episode); returns
        ``(observations, infos)``."""
        _check_seed(seed)
        obs, rest = self._core.raw.reset(None if seed is None else int(seed))
        self.agents = list(self.possible_agents)
        self._obs = obs
        return self._split(obs, rest, self.agents)

    def step(self, actions: Mapping[str, Any]):
        """Steps with one candidate index per live agent; returns
        ``(observations, rewards, terminations, truncations, infos)``."""
        if not self.agents:
            raise ValueError("the episode is over (no live agents): call reset()")
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict from agent to candidate index (got {type(actions).__name__})")
        c = self._core
        row = np.full((1, c.n), -1, dtype=np.int64)
        for agent, a in actions.items():
            if agent not in self._index:
                raise ValueError(f"{agent!r} is not an agent of this environment (agents: {', '.join(self.possible_agents)})")
            if agent not in self.agents:
                raise ValueError(f"{agent}: it is done (terminated or truncated) and takes no more actions")
            if isinstance(a, np.ndarray) and a.shape == ():
                a = a.item()
            if not _is_int(a):
                raise TypeError(f"{agent}: the action must be a candidate index in 0..{c.m} (got {a!r})")
            if not _INT64_MIN <= int(a) <= _INT64_MAX:
                raise ValueError(_out_of_range(agent, a, c.m))
            row[0, self._index[agent]] = int(a)
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {', '.join(missing)} (every live agent acts each step)")
        obs, rest = c.raw.step(row)
        self._obs = obs
        live = list(self.agents)
        observations, infos = self._split(obs, rest, live)
        reward = float(rest["reward"][0, 0])
        truncated = bool(rest["truncated"][0])
        rewards = {a: reward for a in live}
        term = rest["terminated"][0].tolist()
        terminations = {a: term[self._index[a]] for a in live}
        truncations = {a: truncated for a in live}
        self.agents = [a for a in live if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def render(self) -> Optional[np.ndarray]:
        """With ``render_mode="rgb_array"``, the team map and the vehicles
        as an (H, W, 3) uint8 frame."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        c = self._core
        return render_frame(c.raw.team_map(0), c.raw.poses(0), c.cell, c.learners)

    def state(self) -> np.ndarray:
        """The team's map (rows, cols): what the metrics read."""
        return self._core.raw.team_map(0)

    def close(self) -> None:
        """Writes the log of the episode in progress (when logging)."""
        if not self._closed:
            self._closed = True
            self._core.raw.flush()


def _rebuild_parallel(scenario: Any, variant: Optional[str], options: Mapping[str, Any]) -> "SearchParallelEnv":
    return parallel_env(scenario, variant, **options)


def parallel_env(scenario: Any, variant: Optional[str] = None, **options: Any) -> SearchParallelEnv:
    """A PettingZoo ``ParallelEnv`` over variant ``variant`` (default: the
    first) of ``scenario`` (a ``coop.Scenario`` or a path).

    Options: those of :class:`VectorEnv` (``patch``, ``patch_cell``,
    ``max_others``, ``others_range``, ``reward``, ``builtin``, ``steps``,
    ``log_dir``, ``infeasible``, ``observe``, ``obs``), plus ``render_mode`` (None or ``"rgb_array"``), ``seed``
    (the first episode's, default the scenario's) and ``threads`` (1).
    """
    if not _HAVE_PETTINGZOO:
        raise ImportError(
            "coop.env.parallel_env needs pettingzoo: pip install pettingzoo "
            "(or, from the repository root, pip install './crates/coop-py[rl]')"
        )
    render_mode = options.pop("render_mode", None)
    return SearchParallelEnv(scenario, variant, render_mode=render_mode, **options)
