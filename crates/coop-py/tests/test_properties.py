"""Property tests over scenario overrides: any override set either loads
and runs, or raises `ScenarioError` naming a key; never another exception."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import coop

from conftest import scenario_path

scalars = st.one_of(
    st.integers(min_value=-3, max_value=12),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=0.0, max_value=5.0),
    st.booleans(),
    st.sampled_from(["planner", "random", "zamboni", "line", "v", "tree", "g_a", "g_f", "partial", "total", "x"]),
    st.text(max_size=5),
)
#: Anything at all: most of it must be refused.
anything = st.one_of(scalars, st.lists(scalars, max_size=4))


def floats(lo: float, hi: float) -> st.SearchStrategy:
    return st.floats(min_value=lo, max_value=hi)


def ints(lo: int, hi: int) -> st.SearchStrategy:
    return st.integers(min_value=lo, max_value=hi)


weights = st.tuples(floats(0.0, 1.0), floats(0.0, 1.0), floats(0.01, 1.0)).map(
    lambda w: [x / sum(w) for x in w]
)

#: Values a user might plausibly try for each key (many valid, some not);
#: keys that do not exist get only arbitrary values.
SEARCH = {
    "steps": ints(1, 5),
    "seed": ints(0, 2**63 - 1),
    "region.cell_size": st.sampled_from([0.5, 1.0, 2.0, 3.0, 4.0]),
    "map.learning_rate": floats(0.0, 1.0),
    "map.decay": floats(0.0, 0.2),
    "vehicles.count": ints(1, 6),
    "vehicles.speed": floats(0.5, 6.0),
    "vehicles.turn_limit_deg": floats(1.0, 90.0),
    "vehicles.headings": ints(1, 7),
    "vehicles.swath": floats(1.0, 12.0),
    "vehicles.start_jitter": floats(0.0, 20.0),
    "planner.lookahead": ints(1, 5),
    "planner.weights": weights,
    "planner.ahead_length": floats(1.0, 80.0),
    "rivaling.k1": floats(0.0, 100.0),
    "rivaling.alpha": floats(0.1, 3.0),
    "comms.period": ints(1, 10),
    "comms.delay": ints(0, 5),
    "comms.loss": floats(0.0, 1.0),
    "comms.range": floats(1.0, 300.0),
    "record.map_every": ints(1, 20),
    "variants.cooperative.strategy": st.sampled_from(["planner", "random", "zamboni", "coverage", "greedy"]),
    "variants.cooperative.weights": weights,
    "vehicles.speeed": anything,
    "planner": anything,
    "region.width.x": anything,
}
SWARM = {
    "steps": ints(1, 5),
    "swarm.members": ints(2, 12),
    "swarm.dimensions": ints(1, 4),
    "swarm.radius": floats(0.05, 0.2),
    "swarm.sensor_range": floats(0.25, 0.9),
    "swarm.comfortable_distance": floats(0.6, 3.0),
    "swarm.tolerance": floats(1e-9, 1e-2),
    "topology.shape": st.sampled_from(["line", "v", "line", "v", "tree", "star"]),
    "initial.spacing": st.lists(floats(1.1, 3.5), min_size=2, max_size=2).map(sorted),
    "initial.spread_deg": floats(0.0, 60.0),
    "leader.motion": st.sampled_from(["stationary", "stationary", "velocity", "waypoints"]),
    "leader.velocity": st.lists(floats(-0.2, 0.2), min_size=2, max_size=2),
    "variants.partial_gf.step": st.sampled_from(["g_a", "g_f"]),
    "variants.partial_gf.beta": floats(1.1, 4.0),
    "variants.partial_gf.eta": floats(0.05, 1.0),
    "variants.partial_gf.bound": ints(1, 10),
    "variants.partial_gf.asynchrony": st.sampled_from(["synchronous", "partial", "total"]),
    "variants.partial_gf.gain": floats(0.3, 1.0),
    "formation.shape": st.sampled_from(["line", "v"]),
    "swarm.member": anything,
}


def overrides(table: dict) -> st.SearchStrategy:
    """Up to three keys, each with a plausible value (three times in four)
    or an arbitrary one."""
    keys = st.lists(st.sampled_from(sorted(table)), unique=True, max_size=3)
    return keys.flatmap(
        lambda ks: st.fixed_dictionaries({k: st.one_of(table[k], table[k], table[k], anything) for k in ks})
    )


def check(path: str, overrides: dict) -> None:
    try:
        scenario = coop.load(path, overrides)
    except coop.ScenarioError as e:
        assert e.problems, "a ScenarioError lists its problems"
        for p in e.problems:
            assert isinstance(p.message, str) and p.message
        assert any(p.path for p in e.problems) or any("TOML" in p.message for p in e.problems)
        return
    steps = min(scenario.steps, 3)
    result = coop.run(scenario, steps=steps, threads=1)
    summary = result.summary()
    assert list(summary["variants"]) == scenario.variants
    for v in result:
        assert len(v.series["step"]) == steps + 1
        for x in v.final.values():
            assert x is None or isinstance(x, (bool, int, float))
            if isinstance(x, float):
                assert not math.isnan(x)


# No example database: a test run leaves nothing behind in the tree.
SETTINGS = settings(max_examples=100, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(overrides(SEARCH))
def test_search_overrides(overrides):
    check(scenario_path("low_uncertainty"), overrides)


@SETTINGS
@given(overrides(SWARM))
def test_swarm_overrides(overrides):
    check(scenario_path("swarm_async"), overrides)


@settings(max_examples=40, deadline=None, database=None)
@given(st.text(max_size=60))
def test_arbitrary_text(text):
    try:
        coop.load(text + "\n")
    except coop.ScenarioError as e:
        assert e.problems
