"""The typed configuration (solver.config): every built-in scene resolves into frozen objects
whose fields are exactly the schema's keys, with the resolved values."""

import dataclasses
import pickle

import pytest

from solver import config
from solver.scene import SCENE_SCHEMA, builtin_scenes, load_scene


def _check(obj, value, schema, path):
    if isinstance(value, dict) and schema.get("properties"):
        assert dataclasses.is_dataclass(obj), path
        names = [f.name for f in dataclasses.fields(obj)]
        assert names == list(schema["properties"]), path
        for key in names:
            sub = schema["properties"][key]
            if key in value:
                _check(getattr(obj, key), value[key], sub, f"{path}.{key}")
            else:  # a parameter of another motion kind
                assert getattr(obj, key) is None, f"{path}.{key}"
    elif isinstance(value, dict):
        assert set(obj) == set(value), path
        for key in value:
            _check(obj[key], value[key], schema["additionalProperties"], f"{path}.{key}")
    elif isinstance(value, list):
        assert isinstance(obj, tuple) and len(obj) == len(value), path
        for i, item in enumerate(value):
            _check(obj[i], item, schema.get("items", {}), f"{path}.{i}")
    else:
        assert obj == value, path
        if schema.get("type") == "number" and value is not None:
            assert isinstance(obj, float), path


@pytest.mark.parametrize("name", builtin_scenes())
def test_every_builtin_scene_resolves_to_its_values(name):
    scene = load_scene(name)
    typed = config.resolve(scene)
    _check(typed, scene, SCENE_SCHEMA, name)
    assert typed.resolution.l0 == scene["resolution"]["l0"]
    assert typed.time.cfl == scene["time"]["cfl"]


def test_the_configuration_is_immutable_and_pickles():
    typed = config.resolve(load_scene("sloshing_T1.3"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        typed.time.cfl = 0.5
    with pytest.raises(TypeError):
        typed.probes["P9"] = typed.probes["P1_left"]
    with pytest.raises(AttributeError):
        typed.probes.extra = 1
    assert pickle.loads(pickle.dumps(typed)) == typed


def test_an_integer_written_for_a_number_reads_as_a_float():
    typed = config.resolve(load_scene("dambreak", ["time.end=1", "tank.wall_layers=3"]))
    assert typed.time.end == 1.0 and isinstance(typed.time.end, float)
    assert typed.tank.wall_layers == 3 and isinstance(typed.tank.wall_layers, int)
