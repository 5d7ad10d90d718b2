"""Blow-up checks: a run that goes unstable stops itself and says why and when."""

import numba
import numpy as np

from solver.kinds import FLUID, OUT
from solver.schema import enum, mapping, number

OK = 0
NOT_FINITE = 1
LEFT_TANK = 2
TOO_FAST = 3
SUBFLOW_TOO_FAST = 4
SUBFLOW_PRESSURE = 5

REASONS = {
    NOT_FINITE: "non-finite position, velocity or pressure",
    LEFT_TANK: "a particle left the tank",
    TOO_FAST: "a particle exceeded the speed bound",
    SUBFLOW_TOO_FAST: "the sub-flow velocity exceeded the speed bound",
    SUBFLOW_PRESSURE: "the sub-flow pressure exceeded the pressure bound",
}


def pressure_bound(density, max_speed, gravity, height):
    """Largest credible pressure (Pa): 100 times ``rho (v_max^2 + g H)``.

    ``v_max`` is the speed bound of the run and ``H`` the tank height: a stagnation pressure at
    the speed bound plus the hydrostatic head of a full tank, with a factor 100 for impact
    peaks.  Only a blow-up gets there.
    """
    return 100.0 * density * (max_speed**2 + abs(gravity) * height)


@numba.njit(cache=True)
def check_subflow(velocity_ale, pressure_ale, kind, max_speed, max_pressure):
    """The sub-flow field's own blow-up check: ``(code, particle index)``; (OK, -1) if none.

    Non-finite values, a fluid ``|u_ALE|`` above ``max_speed`` or ``|P_ALE|`` above
    ``max_pressure`` (:func:`pressure_bound`).
    """
    vmax2 = max_speed * max_speed
    for i in range(kind.shape[0]):
        p = pressure_ale[i]
        if not np.isfinite(p):
            return NOT_FINITE, i
        if abs(p) > max_pressure:
            return SUBFLOW_PRESSURE, i
        if kind[i] != FLUID:
            continue
        u = velocity_ale[i, 0]
        v = velocity_ale[i, 1]
        if not (np.isfinite(u) and np.isfinite(v)):
            return NOT_FINITE, i
        if u * u + v * v > vmax2:
            return SUBFLOW_TOO_FAST, i
    return OK, -1


@numba.njit(cache=True)
def check_state(position, velocity, pressure, kind, xmin, xmax, ymin, ymax, max_speed):
    """First problem found among the fluid particles: ``(code, particle index)``; (OK, -1) if none.

    NaN/Inf anywhere, a fluid particle beyond the outer edge of the wall layers, or a fluid speed
    above ``max_speed``.
    """
    vmax2 = max_speed * max_speed
    for i in range(position.shape[0]):
        if not (np.isfinite(position[i, 0]) and np.isfinite(position[i, 1])):
            return NOT_FINITE, i
        if not np.isfinite(pressure[i]):
            return NOT_FINITE, i
        if kind[i] != FLUID:
            continue
        if not (np.isfinite(velocity[i, 0]) and np.isfinite(velocity[i, 1])):
            return NOT_FINITE, i
        x = position[i, 0]
        y = position[i, 1]
        if x < xmin or x > xmax or y < ymin or y > ymax:
            return LEFT_TANK, i
        if velocity[i, 0] ** 2 + velocity[i, 1] ** 2 > vmax2:
            return TOO_FAST, i
    return OK, -1


@numba.njit(parallel=True, cache=True)
def limit_speed(velocity, kind, speed_cap):
    """Scale down every fluid velocity above ``speed_cap`` to ``speed_cap``; returns how many.

    The treatment of splashing particles: the Courant time step is floored at ``dt_min``, and a
    particle faster than ``cfl l0 / dt_min`` (typically a lone droplet excited by a collision or a
    spurious pressure spike) is slowed to that speed instead of collapsing the time step of the
    whole run.  The count is recorded per output sample so its effect stays visible.
    """
    count = 0
    cap2 = speed_cap * speed_cap
    for i in numba.prange(velocity.shape[0]):
        if kind[i] != FLUID:
            continue
        v2 = velocity[i, 0] ** 2 + velocity[i, 1] ** 2
        if v2 > cap2:
            s = speed_cap / np.sqrt(v2)
            velocity[i, 0] *= s
            velocity[i, 1] *= s
            count += 1
    return count


@numba.njit(cache=True)
def remove_escaped(position, velocity, kind, xmin, xmax, ymin, ymax, park_x, park_y):
    """Remove every fluid particle beyond the outer edge of the wall layers from the run.

    ``guards.left_tank = "remove"`` (issue 24; DualSPHysics excludes such "out" particles in the
    same way): the particle becomes :data:`solver.kinds.OUT`, comes to rest at ``(park_x,
    park_y)``, far from all others, and no kernel sees it again.  Returns how many were removed.
    """
    count = 0
    for i in range(position.shape[0]):
        if kind[i] != FLUID:
            continue
        x = position[i, 0]
        y = position[i, 1]
        if x < xmin or x > xmax or y < ymin or y > ymax:
            kind[i] = OUT
            position[i, 0] = park_x
            position[i, 1] = park_y
            velocity[i, 0] = 0.0
            velocity[i, 1] = 0.0
            count += 1
    return count


# -- schema piece of the scene (solver.scene assembles them) ------------------------------
GUARDS_SCHEMA = mapping(
    "Run-time safety limits.",
    {
        "max_speed": number(
            "Abort above this particle speed (m/s); null = automatic.",
            nullable=True,
            exclusiveMinimum=0,
            default=None,
        ),
        "left_tank": enum(
            "A fluid particle beyond the outer edge of the wall layers: stop the run "
            "(status unstable), or remove it from the run and go on (counted per "
            "sample in removed_particles, with a warning).",
            ["stop", "remove"],
            "stop",
        ),
    },
    default={},
)
