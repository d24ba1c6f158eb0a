"""JSON Schema checks, with the reference validator (Python's jsonschema):
every message a shipped scenario logs on a ``foxglove.*`` schema validates
against Foxglove's published schema (vendored unchanged in
crates/coop-core/schemas; a Rust test holds them to ../shared), and every
shipped scenario, and its fully resolved form, validates against the
scenario schema ``coop schema`` prints (scenarios/schema.json), which
refuses what the loader refuses key by key."""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

import jsonschema
import mcap.reader as mcap_reader
import pytest

import coop

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


def _foxglove_validators():
    out = {}
    for p in (REPO / "crates/coop-core/schemas").glob("*.json"):
        schema = json.loads(p.read_text())
        out[f"foxglove.{p.stem}"] = jsonschema.Draft202012Validator(schema)
    return out


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_foxglove_message_validates(path, tmp_path, run_cli):
    validators = _foxglove_validators()
    assert {"foxglove.SceneUpdate", "foxglove.Grid", "foxglove.FrameTransforms"} <= set(validators)
    log = tmp_path / "log.mcap"
    # Every kind of message appears within 60 steps (grids every
    # map_every steps and at the last one, scenes and /tf).
    run_cli("run", str(path), "--steps", "60", "-o", str(log))
    checked = {}
    with open(log, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            assert schema.encoding == "jsonschema", channel.topic
            assert channel.message_encoding == "json", channel.topic
            if not schema.name.startswith("foxglove."):
                continue
            v = validators[schema.name]
            errors = list(v.iter_errors(json.loads(message.data)))
            assert not errors, f"{channel.topic} at {message.log_time}: {errors[0].message}"
            checked[schema.name] = checked.get(schema.name, 0) + 1
    assert checked.get("foxglove.FrameTransforms") == 1
    assert checked.get("foxglove.SceneUpdate", 0) > 60


def test_a_region_on_the_earth_logs_location_fixes_that_validate(tmp_path, run_cli):
    """With ``region.origin`` every vehicle's ``foxglove.LocationFix`` (a
    topic each, a fix a step) and the region's corners validate against
    Foxglove's schema, and the result's ``trajectories_latlon`` are those
    fixes, the same read back from the log."""
    validators = _foxglove_validators()
    log = tmp_path / "geo.mcap"
    origin = "region.origin={ lat = 43.65, lon = -70.25 }"
    run_cli("run", str(REPO / "scenarios/high_uncertainty_5.toml"), "--steps", "15", "--set", origin, "-o", str(log))
    fixes = {}
    with open(log, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            if schema.name != "foxglove.LocationFix":
                continue
            m = json.loads(message.data)
            errors = list(validators[schema.name].iter_errors(m))
            assert not errors, f"{channel.topic}: {errors[0].message}"
            fixes.setdefault(channel.topic, []).append((m["latitude"], m["longitude"]))
    assert {f"/cooperative/fix/{i}" for i in range(5)} <= set(fixes)
    assert all(len(fixes[f"/cooperative/outline/{c}"]) == 1 for c in range(4))
    on_earth = coop.load(str(REPO / "scenarios/high_uncertainty_5.toml"), overrides={"region.origin": {"lat": 43.65, "lon": -70.25}})
    r = coop.run(on_earth, steps=15)
    latlon = r["cooperative"].trajectories_latlon
    assert latlon.shape == (5, 16, 2)
    assert [tuple(p) for p in latlon[2]] == fixes["/cooperative/fix/2"]
    # North of the origin is north: 1 m is about 9e-6 degrees of latitude.
    assert abs(latlon[0, 0, 0] - 43.65) < 0.01 and abs(latlon[0, 0, 1] + 70.25) < 0.01
    back = coop.read_log(str(log))["cooperative"].trajectories_latlon
    assert (back == latlon).all()
    assert coop.run(str(REPO / "scenarios/high_uncertainty_5.toml"), steps=3)["cooperative"].trajectories_latlon is None


def test_an_irregular_region_on_the_earth_logs_its_rings_as_fixes_that_validate(tmp_path, run_cli):
    """With ``region.boundary`` and ``region.holes`` the outline topics carry
    the rings instead of the corners: ``outline/0`` a fix per boundary
    vertex, ``outline/1`` the hole's; and the scene draws both."""
    validators = _foxglove_validators()
    log = tmp_path / "area.mcap"
    run_cli(
        "run", str(REPO / "scenarios/high_uncertainty_5.toml"), "--steps", "5",
        "--set", "region.origin={ lat = 43.65, lon = -70.25 }",
        "--set", "region.boundary=[[0, 0], [200, 0], [200, 120], [110, 200], [0, 200]]",
        "--set", "region.holes=[[[120, 40], [160, 40], [160, 80], [120, 80]]]",
        "--set", "map.polygons=[]",
        "-o", str(log),
    )
    rings, area = {}, 0
    with open(log, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            m = json.loads(message.data)
            if schema.name in validators:
                errors = list(validators[schema.name].iter_errors(m))
                assert not errors, f"{channel.topic}: {errors[0].message}"
            if "/outline/" in channel.topic and channel.topic.startswith("/cooperative/"):
                rings.setdefault(channel.topic, []).append(m)
            if channel.topic == "/cooperative/agents":
                area += sum(e["id"] == "area" for e in m["entities"])
    assert sorted(rings) == ["/cooperative/outline/0", "/cooperative/outline/1"]
    assert len(rings["/cooperative/outline/0"]) == 5 and len(rings["/cooperative/outline/1"]) == 4
    assert area == 1


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_swarm_scenes_validate_in_every_dimension(m, tmp_path, run_cli):
    heading = [1.0] + [0.0] * (m - 1)
    formation = f'[formation]\nshape = "v"\nheading = {heading}\n' if m >= 2 else ""
    text = (
        'kind = "swarm"\nsteps = 12\n[swarm]\nmembers = 5\n'
        f"dimensions = {m}\nradius = 0.15\nsensor_range = 0.5\n"
        f'[topology]\nshape = "v"\n{formation}[variants.a]\nbound = 2\n'
    )
    (tmp_path / "s.toml").write_text(text)
    log = tmp_path / "log.mcap"
    run_cli("run", str(tmp_path / "s.toml"), "-o", str(log))
    v = _foxglove_validators()["foxglove.SceneUpdate"]
    scenes = 0
    with open(log, "rb") as f:
        for schema, channel, message in mcap_reader.make_reader(f).iter_messages():
            if schema.name == "foxglove.SceneUpdate":
                errors = list(v.iter_errors(json.loads(message.data)))
                assert not errors, f"M = {m}: {errors[0].message}"
                scenes += 1
    assert scenes == 13


def _scenario_validator():
    schema = json.loads((REPO / "scenarios/schema.json").read_text())
    jsonschema.Draft7Validator.check_schema(schema)
    return jsonschema.Draft7Validator(schema)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_and_their_resolved_form_validate(path):
    v = _scenario_validator()
    text = path.read_text()
    assert text.startswith("#:schema ./schema.json\n")
    resolved = coop.load(str(path)).resolved_toml
    for what, t in [("file", text), ("resolved", resolved)]:
        errors = [e.message for e in v.iter_errors(tomllib.loads(t))]
        assert not errors, f"{path.name} ({what}): {errors}"


def _typo(s):
    s["vehicles"]["sped"] = 2.0


def _wrong_type(s):
    s["vehicles"]["count"] = "five"


def _unknown_strategy(s):
    s["variants"]["cooperative"]["strategy"] = "planer"


def _missing_steps(s):
    del s["steps"]


def _unknown_kind(s):
    s["kind"] = "serch"


def _two_weights(s):
    s["planner"]["weights"] = [0.5, 0.5]


def _search_keys_in_a_swarm(s):
    s["region"] = {"width": 10.0, "height": 10.0}


def _unknown_step_function(s):
    s["variants"]["partial_gf"]["step"] = "g_x"


@pytest.mark.parametrize(
    "scenario, change",
    [
        ("low_uncertainty", _typo),
        ("low_uncertainty", _wrong_type),
        ("low_uncertainty", _unknown_strategy),
        ("low_uncertainty", _missing_steps),
        ("low_uncertainty", _unknown_kind),
        ("low_uncertainty", _two_weights),
        ("swarm_async", _search_keys_in_a_swarm),
        ("swarm_async", _unknown_step_function),
    ],
    ids=lambda x: getattr(x, "__name__", x).lstrip("_"),
)
def test_what_the_loader_refuses_key_by_key_the_schema_refuses(scenario, change, tmp_path, run_cli):
    v = _scenario_validator()
    s = copy.deepcopy(tomllib.loads((REPO / f"scenarios/{scenario}.toml").read_text()))
    assert v.is_valid(s)
    # The loader takes the scenario as written back (a TOML writer is not
    # in the standard library; JSON's literals are TOML's for these values)
    # and refuses it changed, as the schema does.
    good = tmp_path / "good.toml"
    good.write_text(_to_toml(s))
    run_cli("validate", str(good))
    change(s)
    assert not v.is_valid(s)
    bad = tmp_path / "bad.toml"
    bad.write_text(_to_toml(s))
    p = run_cli("validate", str(bad), check=False)
    assert p.returncode == 2, p.stdout + p.stderr


def _to_toml(value, prefix=""):
    """A small TOML writer for scenario tables: scalars and arrays inline,
    tables (and arrays of tables) as sections."""
    lines, sections = [], []
    for k, v in value.items():
        key = json.dumps(k) if not k.replace("_", "").isalnum() else k
        full = f"{prefix}.{key}" if prefix else key
        if isinstance(v, dict):
            sections.append(f"[{full}]\n" + _to_toml(v, full))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for x in v:
                sections.append(f"[[{full}]]\n" + _to_toml(x, full))
        else:
            lines.append(f"{key} = {json.dumps(v)}")
    return "\n".join(lines) + "\n" + "".join(sections)
