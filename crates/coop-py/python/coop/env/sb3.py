"""Stable-Baselines3's ``VecEnv`` over coop's batch: shared-parameter PPO
(or sb3-contrib's ``MaskablePPO``) on a search variant with no adapter of
the user's.

``SB3VecEnv(scenario, copies, ...)`` is an :class:`coop.env.AgentVectorEnv`
with flat observations and same-step autoreset, as SB3 wants it: each
learning vehicle of each copy is one of SB3's environments, its
observation one ``float32`` vector (the layout in ``flat_layout``), its
action a candidate index. ``dones`` end a copy's episode for all its
vehicles at once; ``infos[j]`` carries ``terminal_observation`` and
``TimeLimit.truncated`` as SB3 expects, ``episode`` (``r``: the team's
return, ``l``: its length) at each episode's end, and the copy's metrics.
``action_masks()`` gives the feasible candidates for ``MaskablePPO``.

Importing this module imports stable_baselines3 (``pip install
stable-baselines3``; it is not among coop's test dependencies).
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from . import AgentVectorEnv

__all__ = ["SB3VecEnv"]


class SB3VecEnv(VecEnv):
    """SB3's ``VecEnv`` over ``copies`` copies of variant ``variant`` of
    ``scenario`` (a path or a ``coop.Scenario``); ``seed`` is the first
    copy's first episode's (copy i: ``seed + i``), and the other options
    are :class:`coop.env.VectorEnv`'s (``obs`` is ``"flat"`` here)."""

    def __init__(
        self,
        scenario: Any,
        copies: int,
        variant: Optional[str] = None,
        *,
        seed: Optional[int] = None,
        threads: Optional[int] = None,
        **options: Any,
    ) -> None:
        options.setdefault("obs", "flat")
        if options["obs"] != "flat":
            raise ValueError("SB3VecEnv takes flat observations (obs='flat')")
        self.env = AgentVectorEnv(scenario, copies, variant, seed=seed, threads=threads, autoreset="same_step", **options)
        super().__init__(self.env.num_envs, self.env.single_observation_space, self.env.single_action_space)
        self._actions: Optional[np.ndarray] = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=np.int64)
        self._seed = seed

    def seed(self, seed: Optional[int] = None) -> Sequence[Optional[int]]:
        """The next :meth:`reset` starts copy i at ``seed + i``."""
        self._seed = seed
        return [seed] * self.num_envs

    def reset(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=self._seed)
        self._seed = None
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)

    def step_wait(self):
        assert self._actions is not None, "step_async first"
        obs, rewards, terminated, truncated, info = self.env.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        self._returns += rewards
        self._lengths += 1
        names = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info", "action_mask", "planner_action")]
        infos: List[Dict[str, Any]] = []
        final = info.get("final_obs")
        for j in range(self.num_envs):
            d: Dict[str, Any] = {k: info[k][j].item() for k in names}
            if dones[j]:
                if final is not None:
                    d["terminal_observation"] = final[j]
                d["TimeLimit.truncated"] = bool(truncated[j] and not terminated[j])
                d["episode"] = {"r": float(self._returns[j]), "l": int(self._lengths[j])}
                self._returns[j] = 0.0
                self._lengths[j] = 0
            infos.append(d)
        return obs, rewards.astype(np.float32), dones, infos

    def action_masks(self) -> np.ndarray:
        """``(num_envs, m)`` bool: the candidates each vehicle may fly."""
        return self.env.action_masks()

    def close(self) -> None:
        self.env.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> List[Any]:
        return [getattr(self.env, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> List[Any]:
        if method_name == "action_masks":
            masks = self.action_masks()
            return [masks[i] for i in self._indices(indices)]
        return [getattr(self.env, method_name)(*args, **kwargs)] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> List[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> List[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
