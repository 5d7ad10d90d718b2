"""The interface of a tank motion kind: the tank's displacement and acceleration, and the body
force per unit mass it gives every particle in the tank-fixed frame.

The solver works in the tank-fixed frame: walls are at rest and the fluid feels gravity plus the
inertial forces of the moving frame, in the MPS step (eq. 4) and in the sub-flow field (eq. 8)
alike.  Pressures are therefore what a sensor on the moving wall reads.  A kind gives the body
force per particle (:meth:`Motion.body_force`), so a kind whose force varies over the tank (a
rolling tank: rotated gravity, Euler, centrifugal and Coriolis terms) needs no change of the
kernels that use it.

To add a kind: a module here with a subclass of :class:`Motion` (its ``kind``, its parameters'
schema and :meth:`~Motion.displacement`, :meth:`~Motion.acceleration`, and
:meth:`~Motion.body_force` if the force is not that of a translation), and an entry in
:data:`solver.motion.MOTIONS`.  Conditions between a kind's parameters (one key refused with
another, keys needed unless another is given) are its :attr:`Motion.rules`: the scene schema
states them (:func:`solver.motion.motion_schema`) and :func:`solver.motion.make_motion` checks
them again, with the same one-line :class:`solver.schema.ConfigError`.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from solver.schema import ConfigError

#: what the errors of a motion's parameters name (as :mod:`solver.scene` reports the scene)
WHAT = "scene"


def smoothstep(s):
    """Quintic ramp and its first two derivatives with respect to s (s clipped to [0, 1]).

    A scalar ``s`` (the solver's one time per step) is clipped in plain floats: numpy's clip
    and where on a 0-d array cost about 8 us a call."""
    if np.ndim(s) == 0:
        s = min(max(float(s), 0.0), 1.0)
        inside = float(0.0 < s < 1.0)
    else:
        s = np.clip(s, 0.0, 1.0)
        inside = (s > 0.0) & (s < 1.0)
    r = 10 * s**3 - 15 * s**4 + 6 * s**5
    dr = inside * (30 * s**2 - 60 * s**3 + 30 * s**4)
    ddr = inside * (60 * s - 180 * s**2 + 120 * s**3)
    return r, dr, ddr


@dataclass(frozen=True)
class Rule:
    """A condition between a kind's parameters that their own schemas cannot state.

    It applies where every key of ``given`` is set and none of ``unset`` is (a key is set when
    the scene holds it; a key with a default always is).  Then either ``key``, if set, is
    refused with the line ``scene: motion.<key> = <value> is not allowed: must be <allowed>``,
    or (no ``key``) every key of ``require`` must be set: ``scene: motion: missing required key
    '<first one missing>'``.
    """

    key: str = ""
    allowed: str = ""
    given: tuple[str, ...] = ()
    unset: tuple[str, ...] = ()
    require: tuple[str, ...] = ()

    def applies(self, values) -> bool:
        """Whether ``values`` (parameter -> value, None: not set) break the rule."""

        def is_set(key):
            return values.get(key) is not None

        if not all(map(is_set, self.given)) or any(map(is_set, self.unset)):
            return False
        return is_set(self.key) if self.key else not all(map(is_set, self.require))

    def error(self, values) -> ConfigError:
        """The one-line error of ``values`` that break the rule."""
        if self.key:
            path = f"motion.{self.key}"
            return ConfigError.at(WHAT, path, values[self.key], f"must be {self.allowed}")
        missing = next(key for key in self.require if values.get(key) is None)
        return ConfigError(f"{WHAT}: motion: missing required key {missing!r}")

    def schema(self, kind: str) -> dict:
        """The rule as a JSON-schema branch of the scene's ``motion`` for ``kind``.  A refused
        key gets the schema ``{"not": {}, "const": allowed}``: no value passes, and the
        validator's line (:func:`solver.schema.describe` of it) is ``must be <allowed>``."""
        condition: dict = {"properties": {"kind": {"const": kind}}}
        required = [*self.given, self.key] if self.key else list(self.given)
        if required:
            condition["required"] = required
        if self.unset:
            condition["not"] = {"anyOf": [{"required": [key]} for key in self.unset]}
        if self.key:
            then: dict = {"properties": {self.key: {"not": {}, "const": self.allowed}}}
        else:
            then = {"required": list(self.require)}
        return {"if": condition, "then": then}


class Motion(ABC):
    """A tank motion, by default a horizontal translation ``x_tank(t)`` (a turning tank:
    :class:`solver.motion.roll.Rotation`); built from the gravity (m/s^2) and the kind's
    parameters as keywords (:func:`solver.motion.make_motion` unpacks the scene's ``motion``)."""

    #: the scene's ``motion.kind``
    kind: str = ""
    #: the schema of the kind's parameters (besides ``kind``): name -> JSON schema
    parameters: dict[str, dict] = {}
    #: the parameters without a default
    required: tuple[str, ...] = ()
    #: conditions between the parameters (:class:`Rule`), checked in this order
    rules: tuple[Rule, ...] = ()

    @classmethod
    def check(cls, values):
        """Refuse parameter values (name -> value, None: not set) that break one of
        :attr:`rules`, with the first such rule's one-line :class:`ConfigError`."""
        for rule in cls.rules:
            if rule.applies(values):
                raise rule.error(values)

    def __init__(self, gravity):
        self.gravity = float(gravity)

    @abstractmethod
    def displacement(self, t):
        """Tank displacement x_tank(t) (m), for a scalar or an array of times."""

    @abstractmethod
    def acceleration(self, t):
        """Tank acceleration x_tank''(t) (m/s^2), for a scalar or an array of times."""

    def records(self, t):
        """What a run records of the motion at the times ``t``: variable name -> values (the
        names are in :data:`solver.output.VARIABLES`)."""
        return {
            "tank_displacement": self.displacement(t),
            "tank_acceleration": self.acceleration(t),
        }

    def body_force(self, t, position, velocity, out):
        """Body force per unit mass on each particle in the tank frame (m/s^2) into ``out``
        (shape ``(n, 2)``): ``(-x_tank''(t), -g)`` for a translation, the same everywhere.

        ``position`` and ``velocity`` (tank frame) are there for the kinds whose force depends
        on them; a translation does not read them.
        """
        out[:, 0] = -float(self.acceleration(t))
        out[:, 1] = -self.gravity
        return out
