"""The typed configuration: a validated scene resolved once into immutable objects.

:func:`solver.scene.load_scene` validates a scene against the schema that the components
declare beside their code (:data:`solver.scene.SCENE_SCHEMA`: geometry, probes, walls, guards,
motion kinds, methods, pressure solvers) and fills its defaults; :func:`resolve` then turns the
resolved mapping into frozen dataclasses whose classes are made from that same schema, so a key
exists in the typed object exactly when the schema has it.  The wrappers read attributes
(``config.time.cfl``, ``config.subflow.sound_speed``) instead of string keys, and nothing can
change a run's configuration once it started.

- a mapping with ``properties`` becomes a frozen dataclass (class name from its path:
  ``Tank``, ``FluidBlocksItem``, ``PressureSolver``); a property that the scene does not hold
  (a parameter of another motion kind) is None;
- a mapping of user-chosen names (probes, gauges) becomes a read-only mapping of name -> object;
- a list becomes a tuple;
- ``number`` values become float, ``integer`` int, ``boolean`` bool.

The resolved dict stays the run's canonical form (``scene_json``, the netCDF attributes); the
typed object is derived from it and rebuilt from it after a checkpoint is read.
"""

import dataclasses
import sys
from collections.abc import Mapping
from typing import Any

_PYTHON_TYPES = {"number": float, "integer": int, "boolean": bool, "string": str}


class FrozenMapping(Mapping):
    """A read-only mapping (probes, gauges: name -> object) that pickles."""

    __slots__ = ("_items",)

    def __init__(self, items):
        object.__setattr__(self, "_items", dict(items))

    def __getitem__(self, key):
        return self._items[key]

    def __iter__(self):
        return iter(self._items)

    def __len__(self):
        return len(self._items)

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is read-only")

    def __reduce__(self):
        return (FrozenMapping, (self._items,))

    def __repr__(self):
        return f"FrozenMapping({self._items!r})"


def _camel(path):
    return "".join(part.replace("_", " ").title().replace(" ", "") for part in path)


def _kinds(schema):
    """The JSON types a schema allows, as a list."""
    kinds = schema.get("type")
    return [kinds] if isinstance(kinds, str) else list(kinds or [])


def _field_type(schema):
    kinds = _kinds(schema)
    types = [_PYTHON_TYPES[k] for k in kinds if k in _PYTHON_TYPES]
    if schema.get("properties"):
        return Any
    if "array" in kinds:
        return tuple
    if "object" in kinds:
        return Mapping
    if not types:
        return Any
    annotation = types[0] if len(types) == 1 else Any
    return annotation | None if "null" in kinds else annotation


class _Types:
    """The dataclasses of one schema, made once, by path."""

    def __init__(self, schema, module):
        self.module = module
        self.schema = schema
        self.classes = {}
        self._make(schema, ("scene",))

    def _make(self, schema, path):
        properties = schema.get("properties", {})
        name = _camel(path[1:]) or "Scene"
        fields = [
            (key, _field_type(sub), dataclasses.field(default=None))
            for key, sub in properties.items()
        ]
        cls = dataclasses.make_dataclass(name, fields, frozen=True, slots=True)
        cls.__module__ = self.module.__name__
        cls.__qualname__ = name
        cls.__doc__ = schema.get("description", "")
        setattr(self.module, name, cls)  # picklable by name
        self.classes[path] = (cls, schema)
        for key, sub in properties.items():
            self._children(sub, path + (key,))
        return cls

    def _children(self, schema, path):
        if not isinstance(schema, Mapping):
            return
        if schema.get("properties"):
            self._make(schema, path)
        elif isinstance(schema.get("additionalProperties"), Mapping):
            self._children(schema["additionalProperties"], path[:-1] + (path[-1] + "_item",))
        elif isinstance(schema.get("items"), Mapping):
            self._children(schema["items"], path + ("item",))

    def value(self, schema, value, path):
        if isinstance(value, Mapping):
            if schema.get("properties"):
                cls, own = self.classes[path]
                return cls(
                    **{
                        key: self.value(own["properties"][key], item, path + (key,))
                        for key, item in value.items()
                    }
                )
            item = schema.get("additionalProperties", {})
            inner = path[:-1] + (path[-1] + "_item",)
            return FrozenMapping({k: self.value(item, v, inner) for k, v in value.items()})
        if isinstance(value, list):
            item = schema.get("items", {})
            return tuple(self.value(item, v, path + ("item",)) for v in value)
        if value is not None and "number" in _kinds(schema) and not isinstance(value, bool):
            return float(value)
        return value


_TYPES = None


def _types():
    global _TYPES
    if _TYPES is None:
        from solver.scene import SCENE_SCHEMA

        _TYPES = _Types(SCENE_SCHEMA, sys.modules[__name__])
    return _TYPES


def resolve(scene):
    """The typed, immutable configuration of a resolved scene (:func:`solver.scene.load_scene`)."""
    types = _types()
    return types.value(types.schema, scene, ("scene",))


def __getattr__(name):
    # the generated classes are made on first use; unpickling a checkpoint asks for them by name
    if name.startswith("__"):
        raise AttributeError(name)
    made = vars(_types().module)
    if name in made:
        return made[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
