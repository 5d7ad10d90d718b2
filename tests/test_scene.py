"""Scene configuration: schema, defaults, semantic checks, overrides and loading."""

import copy
import json
import math

import pytest
from conftest import config_node, config_paths
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator

from solver.scene import (
    SCENE_SCHEMA,
    ConfigError,
    apply_overrides,
    builtin_scenes,
    load_scene,
    scene_json,
)
from solver.schema import fill_defaults, validate


def minimal_scene():
    """A valid dam-break-like scene with only the required keys."""
    return {
        "name": "dambreak_test",
        "tank": {"length": 0.584, "height": 0.3},
        "fluid": {"blocks": [{"x0": 0.0, "y0": 0.0, "x1": 0.146, "y1": 0.292}]},
        "resolution": {"l0": 0.01},
        "time": {"end": 0.5, "output_interval": 0.01},
    }


def with_value(path, value):
    """The minimal scene with `value` set at dotted `path` (integer segments index lists)."""
    scene = minimal_scene()
    *parents, last = [int(p) if p.isdigit() else p for p in path.split(".")]
    node = scene
    for part in parents:
        node = node.setdefault(part, {}) if isinstance(node, dict) else node[part]
    node[last] = value
    return scene


def error_of(config, overrides=()):
    """The one-line ConfigError message raised by load_scene."""
    with pytest.raises(ConfigError) as info:
        load_scene(config, overrides)
    message = str(info.value)
    assert len(message.splitlines()) == 1, message
    assert message.startswith("scene: "), message
    return message


# ---- schema and defaults ------------------------------------------------------------


def test_schema_is_valid_draft_2020_12():
    Draft202012Validator.check_schema(SCENE_SCHEMA)


def test_every_object_level_is_closed():
    def objects(schema):
        if isinstance(schema, dict):
            if schema.get("type") == "object":
                yield schema
            for value in schema.values():
                yield from objects(value)
        elif isinstance(schema, list):
            for value in schema:
                yield from objects(value)

    for schema in objects(SCENE_SCHEMA):
        assert "additionalProperties" in schema, schema.get("description")
        assert schema["additionalProperties"] is not True


def test_defaults_filled():
    scene = load_scene(minimal_scene())
    assert scene["method"] == "original"
    assert scene["tank"] == {
        "length": 0.584,
        "height": 0.3,
        "wall_layers": 2,
        "dummy_layers": 2,
        "roof": True,
        "wall_fit": True,
    }
    assert scene["walls"] == {"surface_condition": "no_penetration"}
    assert scene["guards"]["left_tank"] == "stop"
    assert scene["fluid"]["density"] == 1000.0
    assert scene["fluid"]["viscosity"] == 1.0e-6
    assert scene["gravity"] == 9.81
    assert scene["time"] == {
        "end": 0.5,
        "output_interval": 0.01,
        "cfl": 0.2,
        "dt_max": None,
        "dt_min": None,
    }
    assert scene["probes"] == {} and scene["gauges"] == {} and scene["snapshots"] == []
    assert scene["outputs"] == {"surge_front": False, "sensor_faces": {}, "wall_forces": False}
    assert scene["motion"] == {"kind": "none"}
    assert scene["mps"] == {
        "re_number_density": 2.1,
        "re_gradient": 2.1,
        "re_laplacian": 4.0,
        "surface_beta": 0.97,
        "relaxation": 0.2,
        "source": "paper",
        "compressibility": 0.45e-9,
        "gradient_normalisation": "n0",
        "gradient_minimum_pressure": True,
        "clip_negative_pressure": True,
        "neighbour_skin": 0.5,
    }
    assert scene["collision"] == {"enabled": True, "distance": 0.5, "restitution": 0.2}
    assert scene["pressure_solver"] == {
        "method": "deflated_cg",
        "tolerance": 1.0e-8,
        "max_iterations": 5000,
    }
    assert scene["diagnostics"] == {"probe_radius": 2.1, "gauge_halfwidth": 1.0, "gap": 2.0}
    assert scene["guards"] == {"max_speed": None, "left_tank": "stop"}


def test_given_values_kept_and_input_not_mutated():
    config = with_value("mps.surface_beta", 0.95)
    config["probes"] = {"P1": {"x": 0.584, "y": 0.02}}
    before = copy.deepcopy(config)
    scene = load_scene(config)
    assert config == before
    assert scene["mps"]["surface_beta"] == 0.95 and scene["mps"]["re_laplacian"] == 4.0
    assert scene["probes"] == {"P1": {"x": 0.584, "y": 0.02}}
    assert load_scene(scene) == scene  # a resolved scene is a fixed point


def test_fill_defaults_recurses_into_lists_and_mappings():
    point = {
        "type": "object",
        "properties": {"x": {"type": "number"}, "w": {"type": "number", "default": 1.0}},
    }
    schema = {
        "type": "object",
        "properties": {
            "items": {"type": "array", "items": point},
            "named": {"type": "object", "additionalProperties": point, "default": {}},
            "sub": {"type": "object", "properties": {"k": {"default": 3}}, "default": {}},
        },
    }
    config = {"items": [{"x": 1}, {"x": 2, "w": 5}], "named": {"a": {"x": 0}}}
    filled = fill_defaults(config, schema)
    assert filled == {
        "items": [{"x": 1, "w": 1.0}, {"x": 2, "w": 5}],
        "named": {"a": {"x": 0, "w": 1.0}},
        "sub": {"k": 3},
    }
    assert config == {"items": [{"x": 1}, {"x": 2, "w": 5}], "named": {"a": {"x": 0}}}
    assert validate(config, schema, what="study") == filled


def test_validate_names_what():
    schema = {"type": "object", "properties": {"n": {"type": "integer", "minimum": 1}}}
    with pytest.raises(
        ConfigError, match=r"^study: n = 0 is not allowed: must be an integer >= 1$"
    ):
        validate({"n": 0}, schema, what="study")


# ---- schema errors --------------------------------------------------------------------


@pytest.mark.parametrize(
    "path, key",
    [("colour", "colour"), ("tank.lenght", "tank.lenght"), ("mps.re", "mps.re")],
)
def test_unknown_key_rejected(path, key):
    message = error_of(with_value(path, 1))
    assert f"scene: {key} is not allowed: unknown key; allowed keys: " in message


def test_unknown_key_lists_allowed_keys():
    message = error_of(with_value("tank.lenght", 1))
    assert message == (
        "scene: tank.lenght is not allowed: unknown key; "
        "allowed keys: dummy_layers, height, length, roof, wall_fit, wall_layers"
    )


def test_unknown_key_in_list_item():
    message = error_of(with_value("fluid.blocks.0.z0", 0.0))
    assert "fluid.blocks.0.z0 is not allowed: unknown key" in message


@pytest.mark.parametrize(
    "path, value, expected",
    [
        ("tank.length", "long", "tank.length = 'long' is not allowed: must be a number > 0"),
        ("tank", 5, "tank = 5 is not allowed: must be a mapping"),
        ("fluid.blocks", {"x0": 0}, "fluid.blocks = {'x0': 0} is not allowed: must be a list"),
        ("fluid.blocks.0", 5, "fluid.blocks.0 = 5 is not allowed: must be a mapping"),
        ("name", 3, "name = 3 is not allowed: must be a string"),
        ("tank.roof", "yes", "tank.roof = 'yes' is not allowed: must be true or false"),
        ("tank.wall_layers", 2.5, "tank.wall_layers = 2.5 is not allowed: must be an integer"),
        ("tank.wall_layers", 2.0, "tank.wall_layers = 2.0 is not allowed: must be an integer"),
        ("time.dt_max", "auto", "must be a number > 0 or null"),
        ("method", "sph", "method = 'sph' is not allowed: must be one of: original, subflow"),
        ("fluid.blocks", [], "fluid.blocks = [] is not allowed: must be a list with at least 1"),
        ("snapshots", [0.1, -0.1], "snapshots.1 = -0.1 is not allowed: must be a number >= 0"),
        ("mps.gradient_normalisation", "sum", "must be one of: n0, local"),
        (
            "fluid.perturbation",
            0.2,
            "fluid.perturbation = 0.2 is not allowed: must be a number >= 0 and <= 0.1",
        ),
    ],
)
def test_wrong_value_rejected(path, value, expected):
    assert expected in error_of(with_value(path, value))


@pytest.mark.parametrize("l0", [0, 0.0, -0.001])
def test_l0_not_positive_rejected(l0):
    message = error_of(with_value("resolution.l0", l0))
    assert message == f"scene: resolution.l0 = {l0!r} is not allowed: must be a number > 0"


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("path", ["resolution.l0", "gravity", "fluid.blocks.0.x1", "time.end"])
def test_non_finite_rejected(path, value):
    message = error_of(with_value(path, value))
    assert f"scene: {path} = {value!r} is not allowed" in message
    assert "must be a finite number" in message or "must be a number" in message


def test_nan_message():
    message = error_of(with_value("gravity", math.nan))
    assert message == "scene: gravity = nan is not allowed: must be a finite number"


@pytest.mark.parametrize(
    "path, value",
    [
        ("resolution.l0", True),
        ("tank.length", False),
        ("time.cfl", True),
        ("tank.wall_layers", True),
        ("tank.dummy_layers", False),
    ],
)
def test_bool_is_not_a_number(path, value):
    assert f"scene: {path} = {value!r} is not allowed: must be " in error_of(
        with_value(path, value)
    )


@pytest.mark.parametrize("end", [0, -1.0])
def test_time_end_not_positive_rejected(end):
    assert f"time.end = {end!r} is not allowed: must be a number > 0" in error_of(
        with_value("time.end", end)
    )


@pytest.mark.parametrize("cfl", [0, 0.0, 1.5, -0.1])
def test_cfl_out_of_range_rejected(cfl):
    message = error_of(with_value("time.cfl", cfl))
    assert message == f"scene: time.cfl = {cfl!r} is not allowed: must be a number > 0 and <= 1"


def test_cfl_one_accepted():
    assert load_scene(with_value("time.cfl", 1.0))["time"]["cfl"] == 1.0


@pytest.mark.parametrize(
    "path, value",
    [
        ("mps.surface_beta", 1.0),
        ("collision.distance", 1.0),
        ("collision.restitution", 1.1),
        ("pressure_solver.tolerance", 1.0),
        ("pressure_solver.max_iterations", 0),
        ("mps.compressibility", -1e-9),
        ("fluid.viscosity", -1e-6),
        ("guards.max_speed", 0),
    ],
)
def test_bounds_rejected(path, value):
    assert f"scene: {path} = {value!r} is not allowed: must be " in error_of(
        with_value(path, value)
    )


@pytest.mark.parametrize(
    "drop, expected",
    [
        ("name", "scene: missing required key 'name'"),
        ("tank", "scene: missing required key 'tank'"),
        ("resolution.l0", "scene: resolution: missing required key 'l0'"),
        ("fluid.blocks.0.y1", "scene: fluid.blocks.0: missing required key 'y1'"),
    ],
)
def test_missing_required_key(drop, expected):
    scene = minimal_scene()
    *parents, last = [int(p) if p.isdigit() else p for p in drop.split(".")]
    node = scene
    for part in parents:
        node = node[part]
    del node[last]
    assert error_of(scene) == expected


@pytest.mark.parametrize("name", ["1st", "has space", "a-b", "_x"])
def test_probe_name_rule(name):
    message = error_of(with_value("probes", {name: {"x": 0.1, "y": 0.1}}))
    assert "scene: probes." in message and "key must be a string matching" in message


def test_gauge_requires_x():
    assert error_of(with_value("gauges.G1", {})) == "scene: gauges.G1: missing required key 'x'"


def test_motion_kind():
    assert load_scene(with_value("motion.kind", "none"))["motion"] == {"kind": "none"}
    assert "motion.kind = 'spin' is not allowed: must be one of: none, sway, table" in error_of(
        with_value("motion.kind", "spin")
    )
    assert "missing required key 'amplitude'" in error_of(with_value("motion.kind", "sway"))


def test_non_mapping_scene_rejected():
    assert "is not allowed" in error_of([1, 2])


# ---- semantic checks ------------------------------------------------------------------


@pytest.mark.parametrize(
    "path, value, expected",
    [
        ("fluid.blocks.0.x1", 0.6, "fluid.blocks.0.x1 = 0.6 is not allowed: must lie inside"),
        ("fluid.blocks.0.x0", -0.01, "fluid.blocks.0.x0 = -0.01 is not allowed: must lie inside"),
        ("fluid.blocks.0.y1", 0.31, "fluid.blocks.0.y1 = 0.31 is not allowed: must lie inside"),
        ("fluid.blocks.0.x1", -0.1, "fluid.blocks.0.x1 = -0.1 is not allowed: must be > x0"),
        ("fluid.blocks.0.y1", 0.0, "fluid.blocks.0.y1 = 0.0 is not allowed: must be > y0"),
    ],
)
def test_block_outside_tank_rejected(path, value, expected):
    assert expected in error_of(with_value(path, value))


def test_second_block_named_by_index():
    scene = minimal_scene()
    scene["fluid"]["blocks"].append({"x0": 0.3, "y0": 0.0, "x1": 0.7, "y1": 0.05})
    assert "fluid.blocks.1.x1 = 0.7 is not allowed" in error_of(scene)


@pytest.mark.parametrize("path, value", [("fluid.blocks.0.x1", 0.039), ("fluid.blocks.0.y1", 0.03)])
def test_fewer_than_four_particles_rejected(path, value):
    message = error_of(with_value(path, value))
    assert (
        f"scene: {path} = {value!r} is not allowed: block must be at least 4 particles" in message
    )


def test_exactly_four_particles_accepted():
    scene = with_value("fluid.blocks.0", {"x0": 0.1, "y0": 0.0, "x1": 0.14, "y1": 0.04})
    assert load_scene(scene)["fluid"]["blocks"][0]["x1"] == 0.14


@pytest.mark.parametrize(
    "probe, key",
    [({"x": 0.6, "y": 0.1}, "probes.P1.x"), ({"x": 0.1, "y": -0.001}, "probes.P1.y")],
)
def test_probe_outside_rejected(probe, key):
    assert f"scene: {key} = " in error_of(with_value("probes", {"P1": probe}))


def test_probe_on_wall_accepted():
    scene = load_scene(with_value("probes", {"P1": {"x": 0.584, "y": 0.0}}))
    assert scene["probes"]["P1"] == {"x": 0.584, "y": 0.0}


def test_gauge_outside_rejected():
    assert "scene: gauges.H1.x = 0.6 is not allowed" in error_of(with_value("gauges.H1.x", 0.6))


def test_snapshot_after_end_rejected():
    message = error_of(with_value("snapshots", [0.0, 0.25, 0.6]))
    assert "scene: snapshots.2 = 0.6 is not allowed: must be within [0, 0.5]" in message


def test_output_interval_longer_than_end_rejected():
    assert "scene: time.output_interval = 1.0 is not allowed" in error_of(
        with_value("time.output_interval", 1.0)
    )


def test_dt_min_above_dt_max_rejected():
    scene = with_value("time.dt_max", 1e-4)
    scene["time"]["dt_min"] = 1e-3
    assert "scene: time.dt_min = 0.001 is not allowed: must be <= 0.0001" in error_of(scene)
    scene["time"]["dt_min"] = 1e-5
    assert load_scene(scene)["time"]["dt_min"] == 1e-5


def test_l0_too_coarse_rejected():
    assert "scene: resolution.l0 = 0.1 is not allowed: must be <=" in error_of(
        with_value("resolution.l0", 0.1)
    )


# ---- overrides --------------------------------------------------------------------------


def test_override_float_string_and_list_index():
    scene = load_scene(
        minimal_scene(),
        ["resolution.l0=0.004", "method=subflow", "fluid.blocks.0.x1=0.2", "time.dt_max=1e-3"],
    )
    assert scene["resolution"]["l0"] == 0.004 and isinstance(scene["resolution"]["l0"], float)
    assert scene["method"] == "subflow"
    assert scene["fluid"]["blocks"][0]["x1"] == 0.2
    assert scene["time"]["dt_max"] == 1e-3


def test_override_creates_intermediate_mappings():
    scene = load_scene(
        minimal_scene(), ["probes.P1.x=0.584", "probes.P1.y=0.02", "mps.relaxation=0.5"]
    )
    assert scene["probes"] == {"P1": {"x": 0.584, "y": 0.02}}
    assert scene["mps"]["relaxation"] == 0.5


def test_override_yaml_values():
    config = apply_overrides(minimal_scene(), ["snapshots=[0.1, 0.2]", "tank.roof=false"])
    assert config["snapshots"] == [0.1, 0.2] and config["tank"]["roof"] is False
    assert "resolution" in config and minimal_scene()["tank"] == {"length": 0.584, "height": 0.3}


def test_override_does_not_mutate_input():
    config = minimal_scene()
    apply_overrides(config, ["tank.length=1.0", "fluid.blocks.0.x0=0.1"])
    assert config == minimal_scene()


def test_override_unknown_key_rejected_by_validation():
    message = error_of(minimal_scene(), ["tank.lenght=1.0"])
    assert message.startswith("scene: tank.lenght is not allowed: unknown key")


@pytest.mark.parametrize(
    "override",
    ["resolution.l0", "=0.1", " =0.1", "a..b=1", ".a=1", "fluid.blocks.1.x0=0", "fluid.blocks.x=1"],
)
def test_malformed_override_rejected(override):
    message = error_of(minimal_scene(), [override])
    assert f"override {override!r} is not allowed" in message


def test_override_through_scalar_rejected():
    message = error_of(minimal_scene(), ["name.first=1"])
    assert "override 'name.first=1' is not allowed: name = 'dambreak_test'" in message


def test_override_invalid_yaml_rejected():
    assert "override 'name=[1' is not allowed: value is not valid YAML" in error_of(
        minimal_scene(), ["name=[1"]
    )


# ---- loading ----------------------------------------------------------------------------

SCENE_YAML = """\
name: dambreak_file
tank: {length: 0.584, height: 0.3}
fluid:
  blocks:
    - {x0: 0.0, y0: 0.0, x1: 0.146, y1: 0.292}
resolution: {l0: 1e-2}
time: {end: 0.5, output_interval: 0.01}
probes:
  P1: {x: 0.584, y: 0.02}
"""


def test_load_from_yaml_file(tmp_path):
    path = tmp_path / "dambreak.yaml"
    path.write_text(SCENE_YAML)
    scene = load_scene(path, ["method=subflow"])
    assert scene["name"] == "dambreak_file" and scene["method"] == "subflow"
    assert scene["resolution"]["l0"] == 0.01  # 1e-2 is a float, not a string
    assert load_scene(str(path))["probes"]["P1"]["y"] == 0.02
    assert scene_json(load_scene(path, ["method=subflow"])) == scene_json(scene)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("name: [unclosed\n", "invalid YAML"),
        ("- 1\n- 2\n", "top level = list is not allowed: must be a mapping"),
        ("", "top level = NoneType is not allowed: must be a mapping"),
        ("name: a\nname: b\n", "duplicate key 'name'"),
    ],
)
def test_bad_yaml_file_rejected(tmp_path, text, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    message = error_of(path)
    assert expected in message and "bad.yaml" in message


def test_missing_file_rejected(tmp_path):
    assert "no such file or built-in scene" in error_of(tmp_path / "nope.yaml")
    assert "no such file or built-in scene" in error_of("no_such_builtin_scene")


def test_builtin_scenes_load():
    names = builtin_scenes()
    assert names == sorted(names)
    for name in names:
        assert load_scene(name)["name"]


def test_scene_json_is_canonical():
    scene = load_scene(minimal_scene())
    text = scene_json(scene)
    assert json.loads(text) == scene
    assert "\n" not in text
    shuffled = dict(reversed(list(scene.items())))
    assert scene_json(shuffled) == text


# ---- property test ----------------------------------------------------------------------


_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 10),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-300, 1e300]),
    st.text(max_size=6),
)
_junk = st.recursive(
    _scalars,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner, max_size=3)
    ),
    max_leaves=5,
)


@settings(
    max_examples=200, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(st.data())
def test_mutations_give_valid_scene_or_one_line_error(data):
    config = minimal_scene()
    for _ in range(data.draw(st.integers(1, 3))):
        paths = [path for path, _ in config_paths(config)]
        path = data.draw(st.sampled_from(paths))
        action = data.draw(st.sampled_from(["replace", "delete", "add"]))
        parent = config_node(config, path[:-1]) if path else None
        if action == "replace" and path:
            parent[path[-1]] = data.draw(_junk)
        elif action == "delete" and path and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(target := config_node(config, path), dict):
            key = data.draw(st.text(min_size=1, max_size=8) | st.integers() | st.none())
            target[key] = data.draw(_junk)
    try:
        scene = load_scene(config)
    except ConfigError as exc:
        message = str(exc)
        assert message.startswith("scene: ")
        assert len(message.splitlines()) == 1 and "\n" not in message
    else:
        assert isinstance(scene, dict)
        json.loads(scene_json(scene))


def test_pressure_solver_choices_are_the_implemented_solvers():
    # the schema's list is written out in the pressure package; it must not drift
    from solver.pressure import SOLVERS

    method = SCENE_SCHEMA["properties"]["pressure_solver"]["properties"]["method"]
    assert set(method["enum"]) == set(SOLVERS)
