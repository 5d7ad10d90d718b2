"""Tank motion kinds: a registry from the scene's ``motion.kind`` to its class, and the schema
of the scene's ``motion`` mapping built from the kinds' parameters.

- ``none``: the tank at rest (:mod:`solver.motion.none`);
- ``sway``: a sine with a smooth ramp (:mod:`solver.motion.sway`);
- ``table``: a displacement table from a CSV file (:mod:`solver.motion.table`);
- ``irregular``: a sway, and ``irregular_roll``: a roll about a fixed axis, each drawn with a
  seed from a spectrum: JONSWAP, a table, or a JONSWAP wave spectrum times a tabulated RAO
  (:mod:`solver.motion.irregular`);
- ``roll``: a sinusoidal roll about a fixed axis with a smooth start, and ``roll_table``: an
  angle table (:mod:`solver.motion.roll`).

The frame, the body force and how to add a kind: :mod:`solver.motion.base`.
"""

from collections.abc import Mapping
from typing import Any

from solver.motion.base import Motion, Rule, smoothstep
from solver.motion.irregular import IrregularRoll, IrregularSway, SpectralSum
from solver.motion.none import NoMotion
from solver.motion.roll import Roll, RollTable, Rotation
from solver.motion.sway import Sway
from solver.motion.table import TableMotion, read_table
from solver.schema import enum, mapping

#: ``motion.kind`` -> class
MOTIONS: dict[str, type[Motion]] = {
    cls.kind: cls
    for cls in (NoMotion, Sway, TableMotion, Roll, RollTable, IrregularSway, IrregularRoll)
}


def make_motion(motion, gravity):
    """The :class:`Motion` of the scene's ``motion`` (its typed configuration, or a mapping),
    with gravity ``gravity`` (m/s^2); a parameter left out of a mapping takes its default.  The
    kind's :attr:`~Motion.rules` are checked first (one-line :class:`solver.schema.ConfigError`)."""
    if isinstance(motion, Mapping):
        cls = MOTIONS[motion["kind"]]
        values = {key: motion.get(key, sub.get("default")) for key, sub in cls.parameters.items()}
    else:
        cls = MOTIONS[motion.kind]
        values = {key: getattr(motion, key) for key in cls.parameters}
    cls.check(values)
    return cls(gravity, **values)


def motion_schema() -> dict:
    """The schema of the scene's ``motion``: ``kind`` and, per kind, its own parameters (the
    parameters of the other kinds are rejected for it, its defaults are filled per kind) and
    its :attr:`~Motion.rules`."""
    properties: dict[str, dict] = {
        "kind": enum("Prescribed tank motion.", list(MOTIONS), "none"),
    }
    branches = []
    for kind, cls in MOTIONS.items():
        parameters = cls.parameters
        properties.update(
            {key: {"description": sub.get("description", "")} for key, sub in parameters.items()}
        )
        if parameters or cls.required:
            then: dict[str, Any] = {"properties": parameters}
            if cls.required:
                then["required"] = list(cls.required)
            branches.append({"if": {"properties": {"kind": {"const": kind}}}, "then": then})
        branches.extend(rule.schema(kind) for rule in cls.rules)
    schema = mapping("Tank motion.", properties, default={})
    if branches:
        schema["allOf"] = branches
    return schema


__all__ = [
    "MOTIONS",
    "IrregularRoll",
    "IrregularSway",
    "Motion",
    "NoMotion",
    "Roll",
    "RollTable",
    "Rotation",
    "Rule",
    "SpectralSum",
    "Sway",
    "TableMotion",
    "make_motion",
    "motion_schema",
    "read_table",
    "smoothstep",
]
