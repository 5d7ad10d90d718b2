"""The kinematic wall condition: no fluid particle ends a step beyond the wall surface.

The wall and dummy particles of the MPS method (Koshizuka & Oka 1996) hold the fluid back only
through the pressure of eq. (6) on the wall layers and the collision model, and neither acts on a
particle that is already past the wall surface: the collision distance of 0.5 l0 reaches a fluid
particle only once it is closer than 0.5 l0 to a wall particle, i.e. beyond the surface, and a
lone splashing particle has zero pressure.  ``walls.surface_condition = "no_penetration"``
imposes the kinematic condition of a fixed impermeable wall, ``u . n = 0`` on the surface: after
the correction of eq. (7) a fluid particle beyond the surface ``[0, length] x [0, height]`` (the
tank frame: the walls are at rest there) is put back onto it and its outward normal velocity is
removed; its tangential velocity is kept (the wall is slip for this correction; viscosity and the
wall particles give the no-slip stress).  This is the reflecting wall of particle methods
(Revenga, Zuniga & Espanol 1998, Int. J. Mod. Phys. C 9, 1319) with zero restitution.
docs/walls.md has the measurements that chose it.
"""

import numba

from solver.kinds import FLUID
from solver.schema import enum, mapping


@numba.njit(cache=True)
def wall_surface(position, velocity, kind, length, height, roof, reach, correct):
    """Deepest penetration of a fluid particle beyond the wall surface; with ``correct``, undo it.

    The surface is ``x = 0``, ``x = length``, ``y = 0`` and, with a ``roof``, ``y = height``;
    in an open tank the side walls end at ``y = height``.  With ``correct``
    (``no_penetration``) a particle beyond it, but not by more than ``reach`` (the depth of the
    wall and dummy layers), is put back on it and its outward normal velocity is set to zero.
    One beyond the layers has left the tank: that is for the guard
    (``guards.left_tank``), not for this condition, which would hide a blow-up.  Returns
    ``(count, deepest)``: how many fluid particles were beyond (a corner particle counts once)
    and the largest distance beyond (m, 0 if none), both measured before the correction.  One
    serial O(N) pass: cheap next to the pressure solve.
    """
    count = 0
    deepest = 0.0
    for i in range(position.shape[0]):
        if kind[i] != FLUID:
            continue
        x = position[i, 0]
        y = position[i, 1]
        # an open tank has side walls only up to its height: above them a particle is free
        sides = roof or y <= height
        depth = -y
        if sides:
            depth = max(depth, -x, x - length)
        if roof:
            depth = max(depth, y - height)
        if depth <= 0.0:
            continue
        count += 1
        deepest = max(deepest, depth)
        if not correct or depth > reach:
            continue
        if sides and x < 0.0:
            position[i, 0] = 0.0
            velocity[i, 0] = max(velocity[i, 0], 0.0)
        elif sides and x > length:
            position[i, 0] = length
            velocity[i, 0] = min(velocity[i, 0], 0.0)
        if y < 0.0:
            position[i, 1] = 0.0
            velocity[i, 1] = max(velocity[i, 1], 0.0)
        elif roof and y > height:
            position[i, 1] = height
            velocity[i, 1] = min(velocity[i, 1], 0.0)
    return count, deepest


# -- schema piece of the scene (solver.scene assembles them) ------------------------------
WALLS_SCHEMA = mapping(
    "Wall surface condition (solver.walls).",
    {
        "surface_condition": enum(
            "no_penetration: a fluid particle beyond the wall surface after a step is "
            "put back on it without outward normal velocity (u.n = 0); none: only the "
            "wall particles' pressure and the collision model hold the fluid "
            "(docs/walls.md).",
            ["no_penetration", "none"],
            "no_penetration",
        ),
    },
    default={},
)
