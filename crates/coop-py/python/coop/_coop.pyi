"""Type stubs of coop's Rust extension (re-exported by ``coop``)."""

import os
from typing import Any, Dict, Iterator, List, Literal, Mapping, Optional, Protocol, Sequence, Tuple, Union, final, overload

import numpy as np
import numpy.typing as npt

__all__ = [
    "BUILTIN_STRATEGIES",
    "CoopError",
    "Interrupted",
    "LogError",
    "Observation",
    "Problem",
    "Result",
    "RunError",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "Variant",
    "__version__",
    "_VectorEnv",
    "OBSERVE_PARTS",
    "_scenario_from_parts",
    "cli",
    "load",
    "read_log",
    "run",
    "sweep_rows",
]

__version__: str
#: The strategies a learning environment's vehicle can be left to (all but ``external``).
BUILTIN_STRATEGIES: Tuple[str, ...]
OBSERVE_PARTS: Tuple[str, ...]

_FloatArray = npt.NDArray[np.float64]
_IntArray = npt.NDArray[np.int64]
_BoolArray = npt.NDArray[np.bool_]
# One candidate index (0..m, or -1) per deciding vehicle.
_Actions = Union[Sequence[int], npt.NDArray[np.integer[Any]]]
_PathLike = Union[str, "os.PathLike[str]"]
_Overrides = Optional[Mapping[str, Any]]

class CoopError(Exception):
    """Base class of every error coop raises."""

class ScenarioError(CoopError, ValueError):
    """A scenario that cannot run; str() gives the CLI's lines."""

    problems: List[Problem]

class LogError(CoopError, OSError):
    """An MCAP log that cannot be written or read, or is not a coop log."""

class RunError(CoopError):
    """A run that could not start or finish."""

class Interrupted(RunError, KeyboardInterrupt):
    """A run stopped by Ctrl-C; nothing was written."""

@final
class Problem:
    """One problem of a scenario."""

    @property
    def path(self) -> str: ...
    @property
    def line(self) -> Optional[int]: ...
    @property
    def from_override(self) -> bool: ...
    @property
    def message(self) -> str: ...
    def __new__(cls, path: str, line: Optional[int], from_override: bool, message: str) -> Problem: ...

@final
class Scenario:
    """A validated scenario (search or swarm)."""

    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> Literal["search", "swarm"]: ...
    @property
    def seed(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def variants(self) -> List[str]: ...
    @property
    def path(self) -> Optional[str]: ...
    @property
    def overrides(self) -> Dict[str, str]: ...
    @property
    def resolved_toml(self) -> str: ...
    def get(self, key: str, default: Any = None) -> Any: ...
    def with_overrides(self, overrides: _Overrides) -> Scenario: ...

_ScenarioLike = Union[Scenario, _PathLike]

@final
class Variant:
    """One variant of a result."""

    @property
    def name(self) -> str: ...
    @property
    def final(self) -> Dict[str, Any]: ...
    @property
    def series(self) -> Dict[str, npt.NDArray[Any]]: ...
    @property
    def arrays(self) -> Dict[str, _FloatArray]: ...
    def metric(self, name: str) -> npt.NDArray[Any]: ...
    @property
    def trajectories(self) -> Optional[_FloatArray]: ...
    @property
    def trajectories_latlon(self) -> Optional[_FloatArray]: ...
    @property
    def headings(self) -> Optional[_FloatArray]: ...
    @property
    def final_map(self) -> Optional[_FloatArray]: ...
    @property
    def target_map(self) -> Optional[_FloatArray]: ...
    @property
    def target_tracks(self) -> Optional[_FloatArray]: ...
    @property
    def engagements(self) -> Optional[_FloatArray]: ...
    @property
    def recharges(self) -> Optional[_FloatArray]: ...
    @property
    def positions(self) -> Optional[_FloatArray]: ...
    @property
    def distances(self) -> Optional[_FloatArray]: ...
    def to_pandas(self) -> Any: ...

@final
class Result:
    """What a run produced, or what a log holds."""

    @property
    def scenario(self) -> str: ...
    @property
    def kind(self) -> Literal["search", "swarm"]: ...
    @property
    def seed(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def resolved_toml(self) -> str: ...
    @property
    def variants(self) -> List[str]: ...
    @property
    def log_path(self) -> Optional[str]: ...
    @property
    def channels(self) -> List[Dict[str, Any]]: ...
    def summary(self) -> Dict[str, Any]: ...
    def variant(self, name: str) -> Variant: ...
    def __getitem__(self, name: str, /) -> Variant: ...
    def __contains__(self, name: str, /) -> bool: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[Variant]: ...
    def finals(self) -> Dict[str, Dict[str, Any]]: ...
    def to_pandas(self) -> Any: ...
    def final_to_pandas(self) -> Any: ...
    def a_priori_map(self) -> _FloatArray: ...
    def load_scenario(self) -> Scenario: ...

@final
class Observation:
    """What the k vehicles deciding at one step see (read-only arrays).

    m candidates per vehicle, in turn order (0 the hardest right turn,
    m - 1 the hardest left); T terms of the variant's J.
    """

    @property
    def step(self) -> int: ...
    @property
    def vehicles(self) -> _IntArray:
        """(k,) the deciding vehicles' ids."""
    @property
    def pose(self) -> _FloatArray:
        """(k, 3) x, y, heading of the pose each chooses from."""
    @property
    def candidates(self) -> _FloatArray:
        """(k, m, 3) each candidate's pose."""
    @property
    def turn(self) -> _FloatArray:
        """(k, m) each candidate's turn, radians."""
    @property
    def feasible(self) -> _BoolArray:
        """(k, m) whether the boundary rule allows the candidate."""
    @property
    def term_names(self) -> List[str]: ...
    @property
    def raw_terms(self) -> _FloatArray:
        """(k, m, T) raw terms, NaN for infeasible candidates."""
    @property
    def terms(self) -> _FloatArray:
        """(k, m, T) terms normalised as the planner does, NaN for infeasible candidates."""
    @property
    def weights(self) -> _FloatArray:
        """(k, T) the variant's weights."""
    @property
    def force(self) -> _FloatArray:
        """(k, 2) the rivaling force F_i."""

class _Policy(Protocol):
    """Anything with ``decide(observation) -> actions``."""

    def decide(self, observation: Observation, /) -> _Actions: ...

@final
class Simulation:
    """One variant of a scenario, advanced step by step.

    Without a policy, a search variant of any strategy steps exactly as
    ``coop run`` does; with ``policy`` (asked on every ``step()`` without
    actions), or for an ``external`` variant, it is driven: it plans
    ``planner.lookahead`` steps ahead whatever its strategy.
    """

    def __new__(
        cls,
        scenario: _ScenarioLike,
        variant: Optional[str] = None,
        seed: Optional[int] = None,
        policy: Optional[_Policy] = None,
    ) -> Simulation: ...
    @property
    def kind(self) -> Literal["search", "swarm"]: ...
    @property
    def variant(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def policy(self) -> Optional[_Policy]: ...
    @property
    def step_index(self) -> int: ...
    @property
    def done(self) -> bool: ...
    @overload
    def step(self, n: Optional[int] = None, actions: Optional[_Actions] = None) -> None: ...
    @overload
    def step(self, actions: _Actions, /) -> None: ...
    def observe(self) -> Observation: ...
    def reset(self, seed: Optional[int] = None) -> None: ...
    def metrics(self) -> Dict[str, Any]: ...
    @property
    def positions(self) -> _FloatArray: ...
    # search
    @property
    def poses(self) -> _FloatArray: ...
    @property
    def plans(self) -> _FloatArray: ...
    @property
    def forces(self) -> _FloatArray: ...
    @property
    def team_map(self) -> _FloatArray: ...
    def vehicle_map(self, i: int) -> _FloatArray: ...
    @property
    def vehicle_maps(self) -> _FloatArray: ...
    @property
    def map_shape(self) -> Tuple[int, int, float]: ...
    # swarm
    @property
    def trajectories(self) -> _FloatArray: ...
    @property
    def distances(self) -> _FloatArray: ...
    @property
    def parents(self) -> List[Optional[int]]: ...

@final
class _VectorEnv:
    """The engine's batch of learning environments; ``coop.env`` wraps it
    (``VectorEnv``, ``parallel_env``). ``batch`` holds ``num_envs``,
    ``seed``, ``autoreset``, ``threads`` and ``max_memory``; ``config``
    holds ``patch``, ``patch_cell``, ``max_others``, ``others_range``,
    ``reward``, ``builtin``, ``steps``, ``log_dir`` and ``infeasible``
    (``VectorEnv``'s arguments of the same names)."""

    def __new__(
        cls,
        scenario: _ScenarioLike,
        variant: Optional[str],
        batch: Dict[str, Any],
        config: Dict[str, Any],
    ) -> _VectorEnv: ...
    @property
    def variant(self) -> str: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def reward_kind(self) -> str: ...
    @property
    def learners(self) -> List[int]: ...
    @property
    def dims(self) -> Tuple[int, int, int, int, int]: ...
    @property
    def term_names(self) -> List[str]: ...
    @property
    def metric_names(self) -> List[str]: ...
    @property
    def region(self) -> Tuple[float, float, float]: ...
    def reset(self, seed: Optional[int] = None) -> Tuple[Dict[str, npt.NDArray[Any]], Dict[str, npt.NDArray[Any]]]: ...
    def reset_each(self, seeds: Sequence[int]) -> Tuple[Dict[str, npt.NDArray[Any]], Dict[str, npt.NDArray[Any]]]: ...
    def reset_done(self) -> Tuple[Dict[str, npt.NDArray[Any]], Dict[str, npt.NDArray[Any]], List[bool]]: ...
    def step(self, actions: _IntArray) -> Tuple[Dict[str, npt.NDArray[Any]], Dict[str, npt.NDArray[Any]]]: ...
    def team_map(self, i: int) -> _FloatArray: ...
    def poses(self, i: int) -> _FloatArray: ...
    def flush(self) -> None: ...

def load(source: _PathLike, overrides: _Overrides = None) -> Scenario: ...
def run(
    scenario: _ScenarioLike,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    log: Optional[_PathLike] = None,
    threads: Optional[int] = None,
    policies: Optional[Mapping[str, _Policy]] = None,
    max_memory: Optional[int] = None,
) -> Result: ...
def read_log(path: _PathLike) -> Result: ...
def cli(argv: List[str]) -> int: ...
def sweep_rows(
    scenario: _ScenarioLike,
    seeds: Sequence[int],
    overrides: Union[None, Mapping[str, Any], Sequence[Mapping[str, Any]]] = None,
    threads: Optional[int] = None,
    steps: Optional[int] = None,
) -> List[Dict[str, Any]]: ...
def _scenario_from_parts(
    text: str, overrides: List[Tuple[str, str]], origin: Optional[str], default_name: Optional[str]
) -> Scenario: ...
