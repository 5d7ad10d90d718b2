"""Generic configuration validation: JSON Schema (draft 2020-12) plus one-line errors.

`validate` fills schema defaults, checks the config with a Draft 2020-12 validator and
reports the most relevant problem as a `ConfigError` whose message is one line:

    scene: resolution.l0 = -0.001 is not allowed: must be a number > 0
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any

import jsonschema
from jsonschema import Draft202012Validator
from jsonschema.exceptions import ValidationError, best_match

__all__ = [
    "ConfigError",
    "boolean",
    "describe",
    "enum",
    "fill_defaults",
    "format_path",
    "integer",
    "mapping",
    "named_mapping",
    "number",
    "point",
    "validate",
]

NAME_PATTERN = "^[A-Za-z][A-Za-z0-9_]*$"

_MAX_VALUE_CHARS = 80

_TYPE_WORDS = {
    "number": "a number",
    "integer": "an integer",
    "boolean": "true or false",
    "object": "a mapping",
    "array": "a list",
    "string": "a string",
    "null": "null",
}

_BOUNDS = (
    ("minimum", ">="),
    ("exclusiveMinimum", ">"),
    ("maximum", "<="),
    ("exclusiveMaximum", "<"),
)


def _is_strict_integer(_checker: Any, instance: Any) -> bool:
    return isinstance(instance, int) and not isinstance(instance, bool)


# Draft 2020-12 counts 2.0 as an integer; a config integer must be written as one.
_Validator = jsonschema.validators.extend(
    Draft202012Validator,
    type_checker=Draft202012Validator.TYPE_CHECKER.redefine("integer", _is_strict_integer),
)


class ConfigError(ValueError):
    """Invalid configuration; the message is a single line naming key, value and rule."""

    def __init__(self, message: str) -> None:
        super().__init__(_one_line(message))

    @classmethod
    def at(cls, what: str, path: Sequence[Any] | str, value: Any, allowed: str) -> ConfigError:
        """Build `{what}: {path} = {value!r} is not allowed: {allowed}`."""
        return cls(_line(what, path, value, allowed))


def _line(what: str, path: Sequence[Any] | str, value: Any, allowed: str) -> str:
    return f"{what}: {format_path(path)} = {_short_repr(value)} is not allowed: {allowed}"


def _one_line(text: str) -> str:
    lines = str(text).splitlines()
    return " ".join(line.strip() for line in lines if line.strip()) if len(lines) > 1 else text


def _short_repr(value: Any) -> str:
    text = repr(value)
    if len(text) > _MAX_VALUE_CHARS:
        text = text[: _MAX_VALUE_CHARS - 3] + "..."
    return text


def _segment(part: Any) -> str:
    if isinstance(part, str) and part and part.isprintable() and "." not in part:
        return part
    if isinstance(part, int) and not isinstance(part, bool):
        return str(part)
    return _short_repr(part)


def format_path(path: Sequence[Any] | str) -> str:
    """Dotted path of a key (`fluid.blocks.0.x1`); `(top level)` for the root."""
    if isinstance(path, str):
        return path or "(top level)"
    return ".".join(_segment(part) for part in path) or "(top level)"


# --------------------------------------------------------------------------------------
# defaults


def fill_defaults(config: Any, schema: Mapping[str, Any]) -> Any:
    """Return a deep copy of `config` with every schema `default` filled in recursively."""
    result = copy.deepcopy(config)
    _fill(result, schema)
    return result


def _fill(instance: Any, schema: Any) -> None:
    if not isinstance(schema, Mapping):
        return
    if isinstance(instance, dict):
        properties = schema.get("properties", {})
        for key, sub in properties.items():
            if key not in instance and isinstance(sub, Mapping) and "default" in sub:
                instance[key] = copy.deepcopy(sub["default"])
            if key in instance:
                _fill(instance[key], sub)
        extra = schema.get("additionalProperties")
        if isinstance(extra, Mapping):
            for key, value in instance.items():
                if key not in properties:
                    _fill(value, extra)
    elif isinstance(instance, list):
        items = schema.get("items")
        if isinstance(items, Mapping):
            for value in instance:
                _fill(value, items)
    # Conditional parts (e.g. per-kind parameters): fill the branch that applies.
    for sub in schema.get("allOf", ()):
        _fill(instance, sub)
    if "if" in schema:
        branch = "then" if _Validator(schema["if"]).is_valid(instance) else "else"
        _fill(instance, schema.get(branch))


# --------------------------------------------------------------------------------------
# validation


def validate(config: Any, schema: Mapping[str, Any], what: str = "scene") -> dict:
    """Fill defaults, validate against `schema` and return the new config.

    Raises ConfigError (one line) for the most relevant schema violation, or for any
    NaN / infinite number anywhere in the config.
    """
    filled = fill_defaults(config, schema)
    try:
        error = best_match(_Validator(schema).iter_errors(filled))
    except Exception as exc:  # a pathological config must still give a one-line error
        raise ConfigError(f"{what}: cannot be validated: {exc}") from None
    if error is not None:
        raise ConfigError(_message(error, what))
    for path, value in _walk(filled, ()):
        if not _is_finite(value):
            raise ConfigError.at(what, path, value, "must be a finite number")
    return filled


def _walk(value: Any, path: tuple) -> Iterator[tuple[tuple, Any]]:
    if isinstance(value, Mapping):
        for key, sub in value.items():
            yield from _walk(sub, (*path, key))
    elif isinstance(value, list | tuple):
        for index, sub in enumerate(value):
            yield from _walk(sub, (*path, index))
    else:
        yield path, value


def _is_finite(value: Any) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, int):
        try:
            float(value)
        except OverflowError:
            return False
        return True
    if isinstance(value, float):
        return math.isfinite(value)
    return True


def _message(error: ValidationError, what: str) -> str:
    path = list(error.absolute_path)
    schema = error.schema if isinstance(error.schema, Mapping) else {}
    instance = error.instance
    if "propertyNames" in error.relative_schema_path:
        return (
            f"{what}: {format_path([*path, instance])} is not allowed: "
            f"key {describe(schema, fallback='is not a valid name')}"
        )
    if error.validator == "required" and isinstance(instance, Mapping):
        missing = [key for key in error.validator_value if key not in instance]
        key = missing[0] if missing else error.validator_value[0]
        where = f"{format_path(path)}: " if path else ""
        return f"{what}: {where}missing required key {key!r}"
    if error.validator == "additionalProperties" and isinstance(instance, Mapping):
        known = schema.get("properties", {})
        patterns = list(schema.get("patternProperties", {}))
        extra = [
            key
            for key in instance
            if key not in known
            and not (isinstance(key, str) and any(re.search(p, key) for p in patterns))
        ]
        if extra:
            allowed = ", ".join(sorted(known)) or "none"
            return (
                f"{what}: {format_path([*path, extra[0]])} is not allowed: "
                f"unknown key; allowed keys: {allowed}"
            )
    if error.validator in ("minItems", "maxItems"):
        allowed = _items_rule(schema)
    else:
        allowed = describe(schema, fallback=error.message)
    return _line(what, path, instance, allowed)


def _items_rule(schema: Mapping[str, Any]) -> str:
    parts = []
    if "minItems" in schema:
        parts.append(f"at least {_items(schema['minItems'])}")
    if "maxItems" in schema:
        parts.append(f"at most {_items(schema['maxItems'])}")
    return "must be a list with " + " and ".join(parts)


def _items(count: int) -> str:
    return f"{count} item" if count == 1 else f"{count} items"


def describe(schema: Mapping[str, Any], fallback: str = "") -> str:
    """Plain-words rule of a schema fragment (`must be a number > 0 and <= 1`)."""
    if "enum" in schema:
        return "must be one of: " + ", ".join(_word(v) for v in schema["enum"])
    if "const" in schema:
        return f"must be {_word(schema['const'])}"
    types = schema.get("type", [])
    types = [types] if isinstance(types, str) else list(types)
    bounds = " and ".join(f"{symbol} {schema[key]}" for key, symbol in _BOUNDS if key in schema)
    parts = []
    for name in types:
        word = _TYPE_WORDS.get(name, name)
        if name in ("number", "integer") and bounds:
            word = f"{word} {bounds}"
        elif name == "string" and "pattern" in schema:
            word = f"{word} matching the pattern {schema['pattern']!r}"
        parts.append(word)
    if parts:
        return "must be " + " or ".join(parts)
    if bounds:
        return f"must be {bounds}"
    if "pattern" in schema:
        return f"must match the pattern {schema['pattern']!r}"
    return fallback or "does not match the schema"


def _word(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


# --------------------------------------------------------------------------------------
# schema building blocks: each component writes its schema piece with these


def number(description: str, *, nullable: bool = False, **rules: Any) -> dict:
    """Number property; `rules` are JSON-Schema keywords (`default`, `exclusiveMinimum`...)."""
    kind = ["number", "null"] if nullable else "number"
    return {"type": kind, "description": description} | rules


def integer(description: str, **rules: Any) -> dict:
    return {"type": "integer", "description": description} | rules


def boolean(description: str, default: bool) -> dict:
    return {"type": "boolean", "description": description, "default": default}


def enum(description: str, values: list[str], default: str) -> dict:
    return {"type": "string", "enum": values, "description": description, "default": default}


def mapping(description: str, properties: dict, required: Iterable[str] = (), **rules: Any) -> dict:
    """Closed mapping: only the listed keys are allowed."""
    schema = {
        "type": "object",
        "description": description,
        "properties": properties,
        "additionalProperties": False,
    }
    if required:
        schema["required"] = list(required)
    return schema | rules


def named_mapping(description: str, value_schema: dict) -> dict:
    """Mapping from a user-chosen name (letter, then letters/digits/_) to `value_schema`."""
    return {
        "type": "object",
        "description": description,
        "propertyNames": {"type": "string", "pattern": NAME_PATTERN},
        "additionalProperties": value_schema,
        "default": {},
    }


def point(description: str, *axes: str) -> dict:
    coords = {axis: number(f"{axis} coordinate (m)") for axis in axes}
    return mapping(description, coords, required=axes)
