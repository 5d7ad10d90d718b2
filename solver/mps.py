"""One step of the original MPS method (Koshizuka & Oka 1996; Sueyoshi et al. eqs. 4-7).

The sequence (driven by :mod:`solver.simulation`):

1. :func:`explicit_step`, eq. (4): ``u* = u^n + dt (g + nu lap u^n)`` with eq. (3), then
   ``r* = r^n + dt u*`` (fluid particles only; walls are fixed in the tank frame).
2. :func:`collide`: the collision model of the Koshizuka-lab sample code keeps particles from
   interpenetrating (pairs closer than ``distance * l0`` that approach each other exchange momentum
   with a coefficient of restitution).
3. Number density at ``r*`` (eq. 5), free surface and pressure Poisson equation (eq. 6): see
   :mod:`solver.pressure`.
4. :func:`correct`, eq. (7): ``u^{n+1} = u* - dt/rho grad P^{n+1}`` with the gradient model eq. (1)
   in which ``phi_i`` is replaced by the minimum pressure among the neighbours of ``i`` (Koshizuka
   & Oka 1996): every pair then repels, which keeps the particle distribution stable.  Finally
   ``r^{n+1} = r* + dt (u^{n+1} - u*)``, i.e. ``r^n + dt u^{n+1}``.
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY, FLUID
from solver.operators import (
    ALL_NEIGHBOURS,
    NON_DUMMY,
    SUM_FASTMATH,
    gradient_at,
    laplacian_sum_vector_at,
    symmetric_gradient_at,
    symmetric_space_potential_gradient_at,
)


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def explicit_step(
    position,
    velocity,
    kind,
    start,
    index,
    re_laplacian,
    laplacian_coef,
    viscosity,
    body_force,
    dt,
    accel,
):
    """Eq. (4) in place: viscosity by eq. (3) (walls at rest in the tank frame) plus body force.

    ``laplacian_coef = 2d / (lambda n0)``; ``body_force[i]`` is the body force per unit mass on
    particle i (gravity plus, in a moving tank, the inertial forces of the tank-fixed frame,
    :meth:`solver.motion.base.Motion.body_force`).  The viscous term reads the
    velocities of step n, so it is computed for all particles (into the (N, 2) scratch ``accel``)
    before any is updated.
    """
    n = position.shape[0]
    re2 = re_laplacian * re_laplacian
    if viscosity > 0.0:
        for i in prange(n):
            if kind[i] != FLUID:
                continue
            sx, sy = laplacian_sum_vector_at(
                i, position, velocity, kind, ALL_NEIGHBOURS, start, index, re_laplacian, re2
            )
            accel[i, 0] = viscosity * laplacian_coef * sx
            accel[i, 1] = viscosity * laplacian_coef * sy
    else:
        accel[:] = 0.0
    for i in prange(n):
        if kind[i] != FLUID:
            continue
        velocity[i, 0] += dt * (body_force[i, 0] + accel[i, 0])
        velocity[i, 1] += dt * (body_force[i, 1] + accel[i, 1])
        position[i, 0] += dt * velocity[i, 0]
        position[i, 1] += dt * velocity[i, 1]


@numba.njit(parallel=True, cache=True)
def collide(position, velocity, kind, start, index, distance, restitution, dt, scratch):
    """Collision model (Koshizuka-lab MPS sample code; Koshizuka et al. 2018, sec. 2.3).

    For a fluid particle ``i`` and any neighbour ``j`` closer than ``distance`` that approaches it,
    the relative normal velocity is reversed with coefficient ``restitution`` for equal masses
    (wall particles do not move).  Updates are gathered into ``scratch`` first (Jacobi style, so
    the result does not depend on the particle order), then the positions move by the velocity
    change times ``dt``.  Returns the number of fluid particles that collided.
    """
    n = position.shape[0]
    count = 0
    for i in prange(n):
        scratch[i, 0] = velocity[i, 0]
        scratch[i, 1] = velocity[i, 1]
        if kind[i] != FLUID:
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        # most particles have no neighbour that close: a branch-free scan (which vectorises)
        # finds them, and only the others take the loop below
        r2min = distance * distance
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            r2min = min(r2min, r2 if r2 > 0.0 else r2min)
        if r2min >= distance * distance:
            continue
        hit = 0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            if r2 >= distance * distance or r2 == 0.0:
                continue
            r = np.sqrt(r2)
            du = velocity[i, 0] - velocity[j, 0]
            dv = velocity[i, 1] - velocity[j, 1]
            approach = (du * dx + dv * dy) / r
            if approach > 0.0:
                # equal masses: velocity change (1 + e) m_j / (m_i + m_j) * approach along r_ij
                impulse = 0.5 * (1.0 + restitution) * approach
                scratch[i, 0] -= impulse * dx / r
                scratch[i, 1] -= impulse * dy / r
                hit = 1
        count += hit
    for i in prange(n):
        if kind[i] != FLUID:
            continue
        position[i, 0] += dt * (scratch[i, 0] - velocity[i, 0])
        position[i, 1] += dt * (scratch[i, 1] - velocity[i, 1])
        velocity[i, 0] = scratch[i, 0]
        velocity[i, 1] = scratch[i, 1]
    return count


@numba.njit(parallel=True, cache=True)
def dynamic_stabilisation(
    position, velocity, kind, start, index, distance, coefficient, dt, scratch
):
    """Pairwise position correction against clumping, after the dynamic stabilisation (DS) of
    Tsuruta, Khayyer & Gotoh (2013, Comput. Fluids 82, 158-164).

    Every pair of a fluid particle ``i`` and a non-dummy neighbour ``j`` closer than
    ``distance`` is pushed apart along ``r_ij``: ``dr_i = -coefficient s (distance - r) r_ij /
    r`` with the share ``s = 1/2`` of a fluid pair (each particle takes half, so the pair's
    centre and momentum stay) and ``s = 1`` against a wall particle (which does not move).  The
    velocity takes the same change over the step, ``du_i = dr_i / dt``, as in DS, which corrects
    both.  A simplified form of DS: the published one sets the displacement from the pair's
    normal and tangential distances (``sqrt(d^2 - r_perp^2) - r_par``); here it is the overlap
    along the pair.  Jacobi style (from the positions before; ``scratch`` holds the changes).
    Returns the number of fluid particles moved.
    """
    n = position.shape[0]
    d2 = distance * distance
    for i in prange(n):
        scratch[i, 0] = 0.0
        scratch[i, 1] = 0.0
        if kind[i] != FLUID:
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            if r2 >= d2 or r2 <= 0.0:
                continue
            r = np.sqrt(r2)
            share = 0.5 if kind[j] == FLUID else 1.0
            f = coefficient * share * (distance - r) / r
            scratch[i, 0] -= f * dx
            scratch[i, 1] -= f * dy
    count = 0
    for i in prange(n):
        if kind[i] != FLUID or (scratch[i, 0] == 0.0 and scratch[i, 1] == 0.0):
            continue
        position[i, 0] += scratch[i, 0]
        position[i, 1] += scratch[i, 1]
        velocity[i, 0] += scratch[i, 0] / dt
        velocity[i, 1] += scratch[i, 1] / dt
        count += 1
    return count


@numba.njit(parallel=True, cache=True)
def correct(
    position,
    velocity,
    kind,
    pressure,
    start,
    index,
    re_gradient,
    n0,
    local,
    use_minimum,
    density,
    dt,
    scratch,
    symmetric=False,
    space_potential=False,
):
    """Eq. (7) with the gradient model eq. (1) and the neighbourhood minimum pressure.

    For a fluid particle ``i``: ``P_min = min(P_i, P_j)`` over the non-dummy neighbours within
    ``re_gradient``; ``grad P_i = (d / N_i) sum_j w (P_j - P_min) r_ij / |r_ij|^2`` with
    ``N_i = n0``
    (Koshizuka & Oka) or the local weight sum (``local``, eq. 1 as printed); without
    ``use_minimum`` the reference is ``P_i`` as printed in eq. (1).  With ``symmetric`` the
    gradient is the pairwise-antisymmetric form of the stabilised method instead
    (:func:`solver.operators.symmetric_gradient_at`, always normalised by ``n0``), and with
    ``space_potential`` also the term of a particle's space potential particle
    (:func:`solver.operators.space_potential_gradient_at`, Tsuruta et al. 2015).  Then
    ``u^{n+1} = u* - dt/rho grad P`` and ``r^{n+1} = r* + dt (u^{n+1} - u*)``.
    The velocity changes go to the (N, 2) ``scratch`` first: positions must not move while other
    particles still read them.  Returns the largest fluid speed after the correction (m/s).
    """
    n = position.shape[0]
    re2 = re_gradient * re_gradient
    for i in prange(n):
        if kind[i] != FLUID:
            continue
        if symmetric and space_potential:
            gx, gy = symmetric_space_potential_gradient_at(
                i, position, pressure, kind, start, index, re_gradient, re2, n0
            )
        elif symmetric:
            gx, gy = symmetric_gradient_at(
                i, position, pressure, kind, NON_DUMMY, start, index, re_gradient, re2, n0
            )
        else:
            gx, gy = gradient_at(
                i,
                position,
                pressure,
                kind,
                NON_DUMMY,
                start,
                index,
                re_gradient,
                re2,
                n0,
                local,
                use_minimum,
            )
        scratch[i, 0] = -dt / density * gx
        scratch[i, 1] = -dt / density * gy
    vmax2 = 0.0
    for i in prange(n):
        if kind[i] != FLUID:
            continue
        velocity[i, 0] += scratch[i, 0]
        velocity[i, 1] += scratch[i, 1]
        position[i, 0] += dt * scratch[i, 0]
        position[i, 1] += dt * scratch[i, 1]
        vmax2 = max(vmax2, velocity[i, 0] ** 2 + velocity[i, 1] ** 2)
    return np.sqrt(vmax2)
