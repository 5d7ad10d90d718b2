"""The auxiliary sub-flow field of the present method (Sueyoshi et al. eqs. 8-11).

On the particle arrangement of the MPS step, a second velocity field ``u_ALE`` is advanced with a
conventional fractional-step projection; its pressure ``P_ALE`` is the wall pressure the method
reports.  The particles act as moving nodes (ALE): the sub-flow never moves them (paper Fig. 2).

Choices the paper leaves open, and what we do (the alternatives are scene parameters where the
choice is not clear-cut):

- Arrangement.  All sub-flow operators of a step are evaluated on ``r^n``, the positions at the
  start of the MPS step, as eq. (9) prints; the driver saves them before the MPS step moves the
  particles.
- Node velocity in eq. (8).  ``subflow.node_velocity: new`` (default) uses ``u^{n+1}``: by eq. (7)
  the particles travel from ``r^n`` to ``r^{n+1} = r^n + dt u^{n+1}``, so ``u^{n+1}`` *is* the node
  velocity over the step.  ``old`` uses ``u^n``.
- Free surface.  The Dirichlet particles (``P_ALE = 0``) and the wall treatment are those of the
  MPS step (``n* < beta n0``, two wall layers in the equation, dummies out), as the method asks.
- Operators.  Convection: eq. (1) per velocity component over the fluid neighbours, normalised by
  the local weight sum (a non-conservative gradient; wall values would impose a no-slip profile).
  Viscosity: eq. (3) with the walls at rest, as in eq. (4).  Divergence: eq. (9) over fluid and
  wall particles (walls carry the wall velocity, zero in the tank frame).  Pressure gradient of
  eq. (11): eq. (1) with ``P_j - P_i`` (no neighbourhood minimum: the sub-flow moves no particle,
  so it needs no repulsive stabilisation) over fluid and wall particles, local normalisation.
- Poisson matrix.  Eq. (10) uses the Laplacian of eq. (3) and the same compressibility term as
  eq. (6) (relative size ~1e-5; it keeps isolated groups regular without pinning).
- Free surface velocity.  ``subflow.surface_velocity: particle`` (default) sets ``u_ALE = u`` on
  the particles that form the free surface after every step (the kinematic condition: nodes on
  the surface are material; see :func:`surface_follows_particles` for the definition and the
  instability it removes); ``free`` leaves them to eq. (8) alone.
- Synchronisation.  ``u_ALE = u`` at t = 0; ``subflow.resync_interval`` steps (0 = never, the
  default) re-synchronises it with the particle velocity.  The drift ``rms|u_ALE - u|`` is written
  per output sample so its size stays visible.
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY, FLUID
from solver.operators import DIM, weight


@numba.njit(parallel=True, cache=True)
def predict(
    position,
    velocity_ale,
    node_velocity,
    kind,
    start,
    index,
    re_gradient,
    re_laplacian,
    laplacian_coef,
    viscosity,
    gx,
    gy,
    dt,
    convection,
    out,
):
    """Eq. (8): ``u*_ALE = u_ALE + dt [-((u_ALE - u) . grad) u_ALE + g + nu lap u_ALE]``.

    Writes ``out`` for every particle: fluid particles get the predicted velocity, wall and dummy
    particles the wall velocity (zero in the tank frame).
    """
    for i in prange(position.shape[0]):
        if kind[i] != FLUID:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        ui = velocity_ale[i, 0]
        vi = velocity_ale[i, 1]
        # gradient of each component (eq. 1, fluid neighbours, local normalisation)
        gux = 0.0
        guy = 0.0
        gvx = 0.0
        gvy = 0.0
        wsum = 0.0
        lap_u = 0.0
        lap_v = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r = np.sqrt(dx * dx + dy * dy)
            du = velocity_ale[j, 0] - ui
            dv = velocity_ale[j, 1] - vi
            wl = weight(r, re_laplacian)
            lap_u += wl * du
            lap_v += wl * dv
            if kind[j] != FLUID:
                continue
            w = weight(r, re_gradient)
            if w == 0.0:
                continue
            f = w / (r * r)
            gux += f * du * dx
            guy += f * du * dy
            gvx += f * dv * dx
            gvy += f * dv * dy
            wsum += w
        cx = 0.0
        cy = 0.0
        if convection and wsum > 0.0:
            s = DIM / wsum
            rel_x = ui - node_velocity[i, 0]
            rel_y = vi - node_velocity[i, 1]
            cx = s * (rel_x * gux + rel_y * guy)
            cy = s * (rel_x * gvx + rel_y * gvy)
        out[i, 0] = ui + dt * (-cx + gx + viscosity * laplacian_coef * lap_u)
        out[i, 1] = vi + dt * (-cy + gy + viscosity * laplacian_coef * lap_v)


@numba.njit(parallel=True, cache=True)
def source(position, velocity_star, kind, unknown, start, index, re, n0, local, density, dt, out):
    """Eqs. (9)-(10): right-hand side ``-rho D_i / dt`` of ``-lap P_ALE`` on the unknowns.

    ``D_i`` is the divergence model eq. (9) over fluid and wall neighbours, normalised by the
    local sum of weights.  Returns the largest |D| among the unknown fluid particles (1/s).
    """
    dmax = 0.0
    for i in prange(position.shape[0]):
        if not unknown[i]:
            out[i] = 0.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        s = 0.0
        wsum = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            w = weight(np.sqrt(r2), re)
            if w == 0.0:
                continue
            du = velocity_star[j, 0] - velocity_star[i, 0]
            dv = velocity_star[j, 1] - velocity_star[i, 1]
            s += w * (du * dx + dv * dy) / r2
            wsum += w
        norm = wsum if local else n0
        d = DIM * s / norm if norm > 0.0 else 0.0
        out[i] = -density * d / dt
        if kind[i] == FLUID:
            dmax = max(dmax, abs(d))
    return dmax


@numba.njit(parallel=True, cache=True)
def project(
    position,
    velocity_star,
    kind,
    pressure,
    start,
    index,
    re,
    n0,
    local,
    use_minimum,
    density,
    dt,
    out,
):
    """Eq. (11): ``u_ALE^{n+1} = u*_ALE - dt / rho grad P_ALE`` (eq. 1, ``P_j - P_i``, local sum).

    Fluid particles only; wall and dummy particles keep the wall velocity (zero).
    """
    for i in prange(position.shape[0]):
        if kind[i] != FLUID:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        reference = pressure[i]
        if use_minimum:
            for k in range(start[i], start[i + 1]):
                j = index[k]
                if kind[j] != DUMMY and pressure[j] < reference:
                    if np.hypot(position[j, 0] - xi, position[j, 1] - yi) < re:
                        reference = pressure[j]
        gx = 0.0
        gy = 0.0
        wsum = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            w = weight(np.sqrt(r2), re)
            if w == 0.0:
                continue
            f = w * (pressure[j] - reference) / r2
            gx += f * dx
            gy += f * dy
            wsum += w
        norm = wsum if local else n0
        if norm > 0.0:
            gx *= DIM / norm
            gy *= DIM / norm
        out[i, 0] = velocity_star[i, 0] - dt / density * gx
        out[i, 1] = velocity_star[i, 1] - dt / density * gy


@numba.njit(parallel=True, cache=True)
def surface_follows_particles(
    position, velocity_ale, velocity, kind, unknown, start, index, re, asymmetry_limit
):
    """Kinematic free-surface condition: ``u_ALE = u`` on the particles that form the surface.

    The free surface is a material line and the particles define it, so the ALE nodes on it are
    material and the relative velocity of eq. (8) vanishes there.  "On the surface" means a
    free-surface (Dirichlet) fluid particle, or a fluid particle whose neighbourhood is one-sided:
    ``|sum_j w r_ij / |r_ij|| / sum_j w > asymmetry_limit`` (0 for a full neighbourhood, about
    0.4 at a flat surface).  Such a particle can be an unknown of eq. (10) when its number density
    just passes ``beta n0``; with its neighbours on one side only, eq. (9) and the gradient of
    eq. (11) then make a projection that amplifies its own velocity (measured: a factor of about
    3 per step, blowing up a still-water run after 320 steps).  Returns how many were tied.
    """
    count = 0
    for i in prange(position.shape[0]):
        if kind[i] != FLUID:
            continue
        tie = not unknown[i]
        if not tie:
            xi = position[i, 0]
            yi = position[i, 1]
            sx = 0.0
            sy = 0.0
            wsum = 0.0
            for k in range(start[i], start[i + 1]):
                j = index[k]
                if kind[j] == DUMMY:
                    continue
                dx = position[j, 0] - xi
                dy = position[j, 1] - yi
                r = np.sqrt(dx * dx + dy * dy)
                w = weight(r, re)
                if w == 0.0:
                    continue
                sx += w * dx / r
                sy += w * dy / r
                wsum += w
            tie = wsum == 0.0 or np.sqrt(sx * sx + sy * sy) > asymmetry_limit * wsum
        if tie:
            velocity_ale[i, 0] = velocity[i, 0]
            velocity_ale[i, 1] = velocity[i, 1]
            count += 1
    return count


@numba.njit(cache=True)
def velocity_deviation(velocity_ale, velocity, kind):
    """RMS of ``|u_ALE - u|`` over the fluid particles (m/s): how far the sub-flow has drifted."""
    s = 0.0
    n = 0
    for i in range(velocity.shape[0]):
        if kind[i] == FLUID:
            s += (velocity_ale[i, 0] - velocity[i, 0]) ** 2 + (
                velocity_ale[i, 1] - velocity[i, 1]
            ) ** 2
            n += 1
    return np.sqrt(s / n) if n else 0.0
