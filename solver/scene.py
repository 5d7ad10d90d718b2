"""Scene configuration: schema, defaults, overrides, loading and semantic checks.

A scene is a YAML mapping (or a dict) validated against `SCENE_SCHEMA`; unknown keys are
rejected, defaults are filled in and every problem is reported as one `ConfigError` line.
Lengths are in m, times in s; keys documented "in l0" are multiples of the particle spacing.
"""

from __future__ import annotations

import copy
import json
import os
import re
from collections.abc import Iterable, Mapping
from importlib.resources import files
from pathlib import Path
from typing import Any

import yaml

from solver.cost import TIME_SCHEMA
from solver.geometry import FLUID_SCHEMA, RESOLUTION_SCHEMA, TANK_SCHEMA
from solver.guards import GUARDS_SCHEMA
from solver.methods import METHODS
from solver.motion import MOTIONS, motion_schema, read_table
from solver.pressure.linsolve import SOLVER_SCHEMA
from solver.probes import (
    DIAGNOSTICS_SCHEMA,
    GAUGES_SCHEMA,
    OUTPUTS_SCHEMA,
    PROBES_SCHEMA,
    probe_walls,
)
from solver.schema import ConfigError, enum, mapping, number, validate
from solver.walls import WALLS_SCHEMA

__all__ = [
    "SCENES_DIR",
    "SCENE_SCHEMA",
    "ConfigError",
    "apply_overrides",
    "builtin_scenes",
    "load_scene",
    "scene_json",
    "validate_scene",
]

SCENES_DIR = Path(files("solver.data") / "scenes")
"""The built-in scenes (``data/scenes/``, package data of ``solver.data``)."""

WHAT = "scene"
MIN_PARTICLES_ACROSS = 4
_TOL = 1e-9


def _method_sections() -> dict[str, dict]:
    """Every registered method's scene sections (each method's own schema pieces)."""
    sections: dict[str, dict] = {}
    for cls in METHODS.values():
        sections.update(cls.schema_pieces)
    return sections


SCENE_SCHEMA: dict[str, Any] = mapping(
    "2D MPS sloshing scene.",
    {
        "name": {"type": "string", "description": "Scene name."},
        "description": {"type": "string", "description": "Free text."},
        "method": enum(
            "Pressure method, one of the registered ones (solver.methods): "
            + ", ".join(METHODS)
            + ".",
            list(METHODS),
            "original",
        ),
        "tank": TANK_SCHEMA,
        "fluid": FLUID_SCHEMA,
        "gravity": number("Gravitational acceleration, downwards (m/s2).", minimum=0, default=9.81),
        "resolution": RESOLUTION_SCHEMA,
        "time": TIME_SCHEMA,
        "probes": PROBES_SCHEMA,
        "gauges": GAUGES_SCHEMA,
        "snapshots": {
            "type": "array",
            "description": "Times of particle snapshots (s).",
            "items": number("Snapshot time (s).", minimum=0),
            "default": [],
        },
        "outputs": OUTPUTS_SCHEMA,
        "motion": motion_schema(),
        **_method_sections(),
        "walls": WALLS_SCHEMA,
        "pressure_solver": mapping("Pressure Poisson solver.", SOLVER_SCHEMA, default={}),
        "diagnostics": DIAGNOSTICS_SCHEMA,
        "guards": GUARDS_SCHEMA,
    },
    required=["name", "tank", "fluid", "resolution", "time"],
)
SCENE_SCHEMA["$schema"] = "https://json-schema.org/draft/2020-12/schema"


# --------------------------------------------------------------------------------------
# semantic checks


def _fail(path: str, value: Any, allowed: str) -> ConfigError:
    return ConfigError.at(WHAT, path, value, allowed)


#: the motion keys that name a file: found next to the scene file that names them
MOTION_FILES = ("file", "spectrum_file", "rao_file")


def _check_semantics(scene: dict) -> None:
    length, height = scene["tank"]["length"], scene["tank"]["height"]
    l0 = scene["resolution"]["l0"]
    time = scene["time"]

    if any(scene["motion"].get(key) for key in MOTION_FILES[1:]):
        # a spectrum or RAO table is read, and refused in one line, when the scene is loaded
        from solver.motion import make_motion

        make_motion(scene["motion"], scene["gravity"])

    columns = {"table": ("t", "x"), "roll_table": ("t", "theta_deg")}
    if scene["motion"]["kind"] in columns:
        try:
            read_table(scene["motion"]["file"], columns[scene["motion"]["kind"]])
        except (OSError, ValueError) as exc:
            reason = str(exc).split(": ", 1)[-1].splitlines()[0]
            raise _fail("motion.file", scene["motion"]["file"], reason) from None

    subflow = scene.get("subflow") or {}
    if subflow.get("projection") == "consistent":
        # the consistent projection needs a gradient linear in P (solver.projection)
        for key in ("gradient_minimum_pressure", "clip_negative_pressure"):
            if subflow[key]:
                raise _fail(
                    f"subflow.{key}",
                    True,
                    "must be false with subflow.projection: consistent (its pressure equation "
                    "is built from a gradient linear in P, and the projection uses P as solved)",
                )

    if l0 > length / MIN_PARTICLES_ACROSS or l0 > height / MIN_PARTICLES_ACROSS:
        limit = min(length, height) / MIN_PARTICLES_ACROSS
        raise _fail(
            "resolution.l0",
            l0,
            f"must be <= {limit:g} m (a quarter of the tank length and height)",
        )

    tank = {"x": (length, "tank.length"), "y": (height, "tank.height")}
    for i, block in enumerate(scene["fluid"]["blocks"]):
        where = f"fluid.blocks.{i}"
        for axis, (size, size_key) in tank.items():
            lo, hi = block[f"{axis}0"], block[f"{axis}1"]
            if not hi > lo:
                raise _fail(f"{where}.{axis}1", hi, f"must be > {axis}0 = {lo!r}")
            for key, value in ((f"{axis}0", lo), (f"{axis}1", hi)):
                if not 0 <= value <= size:
                    raise _fail(
                        f"{where}.{key}",
                        value,
                        f"must lie inside the tank, 0 <= {axis} <= {size!r} ({size_key})",
                    )
            if (hi - lo) / l0 < MIN_PARTICLES_ACROSS - _TOL:
                raise _fail(
                    f"{where}.{axis}1",
                    hi,
                    f"block must be at least {MIN_PARTICLES_ACROSS} particles across in "
                    f"{axis}: {axis}1 - {axis}0 >= {MIN_PARTICLES_ACROSS * l0:g} m "
                    f"({MIN_PARTICLES_ACROSS} * resolution.l0)",
                )

    for name, probe in scene["probes"].items():
        for axis, (size, size_key) in tank.items():
            if not 0 <= probe[axis] <= size:
                raise _fail(
                    f"probes.{name}.{axis}",
                    probe[axis],
                    f"must lie inside the tank, 0 <= {axis} <= {size!r} ({size_key})",
                )
    _check_sensor_faces(scene)
    for name, gauge in scene["gauges"].items():
        if not 0 <= gauge["x"] <= length:
            raise _fail(
                f"gauges.{name}.x",
                gauge["x"],
                f"must lie inside the tank, 0 <= x <= {length!r} (tank.length)",
            )

    end = time["end"]
    for i, t in enumerate(scene["snapshots"]):
        if not t <= end:
            raise _fail(f"snapshots.{i}", t, f"must be within [0, {end!r}] (time.end)")
    if not time["output_interval"] <= end:
        raise _fail(
            "time.output_interval", time["output_interval"], f"must be <= {end!r} (time.end)"
        )
    dt_min, dt_max = time["dt_min"], time["dt_max"]
    if dt_min is not None and dt_max is not None and dt_min > dt_max:
        raise _fail("time.dt_min", dt_min, f"must be <= {dt_max!r} (time.dt_max)")

    stabilised = scene.get("stabilised", {})
    if (
        scene["method"] == "stabilised"
        and stabilised.get("free_surface") == "space_potential"
        and stabilised.get("laplacian") == "higher_order"
    ):
        raise _fail(
            "stabilised.free_surface",
            "space_potential",
            "needs stabilised.laplacian: standard (its matrix entry is written for eq. 3)",
        )

    motion = scene["motion"]
    own = MOTIONS[motion["kind"]].parameters
    for key in motion:
        if key != "kind" and key not in own:
            raise _fail(
                f"motion.{key}", motion[key], f"not a parameter of motion kind {motion['kind']!r}"
            )


def _check_sensor_faces(scene: dict) -> None:
    """``outputs.sensor_faces``: each names a probe on one tank wall, its face on that wall."""
    tank = scene["tank"]
    length, height, roof = tank["length"], tank["height"], tank["roof"]
    probes = scene["probes"]
    for name, diameter in scene["outputs"]["sensor_faces"].items():
        where = f"outputs.sensor_faces.{name}"
        if name not in probes:
            known = ", ".join(probes) or "none"
            raise _fail(where, diameter, f"{name} is not a probe of the scene; probes: {known}")
        x, y = probes[name]["x"], probes[name]["y"]
        walls = probe_walls(x, y, length, height, roof)
        if len(walls) != 1:
            roof_text = f" or y = {height!r} (roof)" if roof else ""
            said = "a corner, on two walls" if walls else "on no wall"
            raise _fail(
                where,
                diameter,
                f"a sensor face needs a probe on one tank wall: x = 0 or x = {length!r} (an "
                f"end wall, vertical face) or y = 0 (floor){roof_text} (horizontal face); "
                f"probe {name} at ({x!r}, {y!r}) is {said}",
            )
        wall, (ex, _) = walls[0]
        along, size, axis = (x, length, "x") if ex else (y, height, "y")
        if along - 0.5 * diameter < -_TOL or along + 0.5 * diameter > size + _TOL:
            limit = 2.0 * min(along, size - along)
            raise _fail(
                where,
                diameter,
                f"the face must lie on the {wall} wall, 0 <= {axis} <= {size!r}: a diameter "
                f"<= {limit:g} m for probe {name} at {axis} = {along!r}",
            )


def validate_scene(config: Mapping[str, Any]) -> dict:
    """Validate a scene mapping (schema + semantic checks); return the resolved copy."""
    scene = validate(config, SCENE_SCHEMA, what=WHAT)
    _check_semantics(scene)
    return scene


# --------------------------------------------------------------------------------------
# YAML, overrides, loading


class _Loader(yaml.SafeLoader):
    """Safe YAML loader that also reads `1e-3` as a float (YAML 1.2) and rejects
    duplicate keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, str | int | float | bool) or key is None:
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r}", key_node.start_mark
                    )
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _yaml_load(text: str) -> Any:
    return yaml.load(text, Loader=_Loader)  # _Loader is a SafeLoader subclass


def _yaml_problem(exc: yaml.YAMLError) -> str:
    problem = getattr(exc, "problem", None) or getattr(exc, "context", None) or str(exc)
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    if mark is not None:
        problem = f"{problem} (line {mark.line + 1}, column {mark.column + 1})"
    return problem


def builtin_scenes() -> list[str]:
    """Names of the built-in scenes (stems of data/scenes/*.yaml), sorted."""
    return sorted(path.stem for path in SCENES_DIR.glob("*.yaml"))


def apply_overrides(config: Mapping[str, Any], overrides: Iterable[str]) -> dict:
    """Return a copy of `config` with `dotted.key=value` overrides applied.

    Values are read as YAML (`0.004` -> float, `subflow` -> str, `[1, 2]` -> list);
    missing intermediate mappings are created and integer segments index lists.
    """
    result = copy.deepcopy(dict(config))
    for override in overrides:
        text = str(override)
        key, sep, raw = text.partition("=")
        parts = key.strip().split(".")
        if not sep or not all(part.strip() for part in parts):
            raise ConfigError(
                f"{WHAT}: override {text!r} is not allowed: must have the form dotted.key=value"
            )
        parts = [part.strip() for part in parts]
        try:
            value = _yaml_load(raw)
        except yaml.YAMLError as exc:
            raise ConfigError(
                f"{WHAT}: override {text!r} is not allowed: value is not valid YAML: "
                f"{_yaml_problem(exc)}"
            ) from None
        node: Any = result
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[: depth + 1])
            if isinstance(node, dict):
                if last:
                    node[part] = value
                else:
                    node = node.setdefault(part, {})
            elif isinstance(node, list):
                if not (part.isdecimal() and int(part) < len(node)):
                    raise ConfigError(
                        f"{WHAT}: override {text!r} is not allowed: {where} is not an index "
                        f"of a list with {_items(len(node))}"
                    )
                if last:
                    node[int(part)] = value
                else:
                    node = node[int(part)]
            else:
                parent = ".".join(parts[:depth])
                raise ConfigError(
                    f"{WHAT}: override {text!r} is not allowed: {parent} = {node!r} is not a "
                    "mapping or list"
                )
    return result


def _items(count: int) -> str:
    return f"{count} item" if count == 1 else f"{count} items"


def _read_source(source: Any) -> dict:
    if isinstance(source, Mapping):
        return copy.deepcopy(dict(source))
    if not isinstance(source, str | os.PathLike):
        raise ConfigError(
            f"{WHAT}: source {source!r} is not allowed: must be a mapping, a YAML file "
            "or a built-in scene name"
        )
    path = Path(source)
    if not path.is_file():
        text = os.fspath(source)
        builtin = SCENES_DIR / f"{text}.yaml"
        if isinstance(source, str) and re.fullmatch(r"[\w.-]+", text) and builtin.is_file():
            path = builtin
        else:
            names = ", ".join(builtin_scenes()) or "none"
            raise ConfigError(
                f"{WHAT}: {text!r} is not allowed: no such file or built-in scene; "
                f"built-in scenes: {names}"
            )
    try:
        data = _yaml_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError(f"{WHAT}: {path}: invalid YAML: {_yaml_problem(exc)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{WHAT}: {path}: cannot be read: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(
            f"{WHAT}: {path}: top level = {type(data).__name__} is not allowed: must be a mapping"
        )
    motion = data.get("motion")
    for key in MOTION_FILES:
        if isinstance(motion, dict) and isinstance(motion.get(key), str):
            # a motion table is found next to the scene file that names it
            motion[key] = os.fspath((path.parent / motion[key]).resolve())
    return data


def load_scene(source: Any, overrides: Iterable[str] = ()) -> dict:
    """Load, override and validate a scene; return the fully resolved new dict.

    `source` is a mapping, a path to a YAML file or a built-in scene name.
    """
    config = _read_source(source)
    config = apply_overrides(config, overrides)
    return validate_scene(config)


def scene_json(scene: Mapping[str, Any]) -> str:
    """Canonical JSON (sorted keys, compact) of a resolved scene."""
    try:
        return json.dumps(scene, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{WHAT}: cannot be written as JSON: {exc}") from None
