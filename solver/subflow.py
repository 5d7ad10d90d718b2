"""The kernels of the auxiliary sub-flow field of the present method (Sueyoshi et al. eqs. 8-11).

On the particle arrangement of the MPS step, a second velocity field ``u_ALE`` is advanced with a
conventional fractional-step projection; its pressure ``P_ALE`` is the wall pressure the method
reports.  The particles act as moving nodes (ALE): the sub-flow never moves them (paper Fig. 2).
The step that calls these kernels is :class:`solver.methods.subflow.SubflowMethod`.

The choices the paper leaves open, and what we do (each a scene key where the choice is not
clear-cut; the measurements behind them: docs/subflow.md):

- Arrangement: every operator of a step on ``r^n``, as eq. (9) prints.
- Node velocity in eq. (8): ``u^{n+1}``, the velocity with which the nodes travel over the step
  (``subflow.node_velocity``).
- Free surface: the Dirichlet particles of eq. (6) without the holes of the jittering interior
  (``subflow.surface_set: open``, :func:`surface_set`).
- Operators: convection by eq. (1) over the fluid neighbours with the local weight sum (or
  upwind and limited, ``subflow.convection_scheme``);
  viscosity by eq. (3) with the walls at rest; divergence eq. (9) and the gradient of eq. (11)
  over fluid and walls with ``P_j - P_i``, with the moment-matrix correction that makes them
  exact for linear fields (``subflow.operators: corrected``; the sums are those of
  :mod:`solver.operators`).
- Poisson matrix: eq. (10) with the Laplacian of eq. (3) and, our addition, the compressibility
  term ``(P^{n+1} - P^n) / (c dt)^2`` (``subflow.sound_speed``, :func:`add_pressure_history`);
  the first step from t = 0 is incompressible.
- Poisson solve: the neighbour list, matrix buffers, solver work space and deflation aggregates
  of the MPS step are reused, at a looser tolerance (``subflow.tolerance``).
- Or, instead of eqs. (9)-(10), the consistent projection ``(G^T G) P = rho / dt G^T u*`` with
  the gradient of eq. (11) and a wall pressure from the fluid's (``subflow.projection:
  consistent``, :mod:`solver.projection`; issue 39, not the default: docs/subflow.md).
- Free-surface band: ``u_ALE`` on the band is the weighted mean over the neighbours inside the
  fluid (``subflow.surface_velocity: extrapolate``, :func:`extrapolate_band`).
- Synchronisation: ``u_ALE = u`` at t = 0; optionally re-synchronised every
  ``subflow.resync_interval`` steps or relaxed towards the particle velocity on the time scale
  ``subflow.relaxation_time`` (:func:`relax_towards_particles` and its variants).
- Runaway particles: ``u_ALE = u`` where the sub-flow is faster than the particle by more than
  ``subflow.reset_deviation`` reference speeds (:func:`reset_runaways`).
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY, FLUID
from solver.operators import (
    DIM,
    NON_DUMMY,
    SUM_FASTMATH,
    corrected_gradient_at,
    poisson_row_at,
    upwind_convection_at,
    velocity_laplacian_gradient_sums_at,
    weight_within,
    weighted_mean_at,
)


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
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
    body_force,
    dt,
    convection,
    upwind,
    out,
):
    """Eq. (8): ``u*_ALE = u_ALE + dt [-((u_ALE - u) . grad) u_ALE + g + nu lap u_ALE]``.

    The convection term by eq. (1) over the fluid neighbours (centred) or, with ``upwind``, by
    :func:`solver.operators.upwind_convection_at` (upstream neighbours, limited).  Writes
    ``out`` for every particle: fluid particles get the predicted velocity, wall and dummy
    particles the wall velocity (zero in the tank frame).
    """
    re_gradient2 = re_gradient * re_gradient
    re_laplacian2 = re_laplacian * re_laplacian
    for i in prange(position.shape[0]):
        if kind[i] != FLUID:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        ui = velocity_ale[i, 0]
        vi = velocity_ale[i, 1]
        # Laplacian (eq. 3, all neighbours) and gradient of each component (eq. 1, fluid
        # neighbours, local normalisation)
        lap_u, lap_v, gux, guy, gvx, gvy, wsum = velocity_laplacian_gradient_sums_at(
            i,
            position,
            velocity_ale,
            kind,
            start,
            index,
            re_laplacian,
            re_laplacian2,
            re_gradient,
            re_gradient2,
        )
        cx = 0.0
        cy = 0.0
        if convection and upwind:
            cx, cy = upwind_convection_at(
                i, position, velocity_ale, kind, start, index, re_gradient, re_gradient2,
                ui - node_velocity[i, 0], vi - node_velocity[i, 1], dt,
            )  # fmt: skip
        elif convection and wsum > 0.0:
            s = DIM / wsum
            rel_x = ui - node_velocity[i, 0]
            rel_y = vi - node_velocity[i, 1]
            cx = s * (rel_x * gux + rel_y * guy)
            cy = s * (rel_x * gvx + rel_y * gvy)
        out[i, 0] = ui + dt * (-cx + body_force[i, 0] + viscosity * laplacian_coef * lap_u)
        out[i, 1] = vi + dt * (-cy + body_force[i, 1] + viscosity * laplacian_coef * lap_v)


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def pressure_system(
    position,
    velocity_star,
    kind,
    unknown,
    start,
    index,
    near_start,
    near_index,
    re,
    n0,
    local,
    corrected,
    density,
    dt,
    asymmetry_limit,
    re_laplacian,
    coef,
    shift,
    out,
    band,
    diag,
    row_len,
    col,
    val,
):
    """Eqs. (9)-(10): the system of eq. (10) and the free-surface band, row by row.

    ``out`` gets the right-hand side ``-rho D_i / dt`` of ``-lap P_ALE`` on the unknowns, with
    ``D_i`` the divergence model eq. (9) over fluid and wall neighbours, normalised by ``n0``
    or, with ``local``, by the local sum of weights; ``corrected`` applies the moment-matrix
    correction.  ``diag, row_len, col, val`` get the matrix rows of eq. (10) (the Laplacian of
    eq. (3) with radius ``re_laplacian`` and ``coef = 2d / (lambda n0)``, plus ``shift`` on the
    diagonal), those of :func:`solver.pressure.assemble_poisson` (the diagonal to round-off: its
    sum may be reassociated).  ``band[i]`` is True for the fluid Dirichlet particles and for the
    fluid unknowns whose neighbourhood is one-sided (:func:`asymmetry` above
    ``asymmetry_limit``).  Returns the number of band particles.

    Each row is two loops: the matrix row (:func:`solver.operators.poisson_row_at`, branch-free)
    over the neighbour list ``start, index`` and the divergence and asymmetry sums over the
    near list ``near_start, near_index`` (radius at least ``re`` plus the skin,
    :meth:`solver.simulation.Simulation.neighbours`).  One loop over the full list for both
    took 0.74 ms per step on the 5 mm violent state (issue 38).
    """
    count = 0
    re2 = re * re
    re_laplacian2 = re_laplacian * re_laplacian
    for i in prange(position.shape[0]):
        band[i] = False
        row_len[i] = 0
        if not unknown[i]:
            out[i] = 0.0
            diag[i] = 1.0
            if kind[i] == FLUID:
                band[i] = True
                count += 1
            continue
        diag[i], row_len[i], _ = poisson_row_at(
            i,
            position,
            kind,
            unknown,
            start,
            index,
            re_laplacian,
            re_laplacian2,
            coef,
            shift,
            col,
            val,
        )
        xi = position[i, 0]
        yi = position[i, 1]
        s = 0.0
        wsum = 0.0
        # velocity-gradient tensor sums and the moment matrix, for the corrected form
        gux = 0.0
        guy = 0.0
        gvx = 0.0
        gvy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        ex = 0.0  # sum_j w e_ij, for the asymmetry
        ey = 0.0
        for k in range(near_start[i], near_start[i + 1]):
            j = near_index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            if r2 >= re2 or r2 <= 0.0:
                continue
            r = np.sqrt(r2)
            w = weight_within(r, re)  # eq. (2)
            ex += w * dx / r
            ey += w * dy / r
            du = velocity_star[j, 0] - velocity_star[i, 0]
            dv = velocity_star[j, 1] - velocity_star[i, 1]
            f = w / r2
            s += f * (du * dx + dv * dy)
            wsum += w
            gux += f * du * dx
            guy += f * du * dy
            gvx += f * dv * dx
            gvy += f * dv * dy
            mxx += f * dx * dx
            mxy += f * dx * dy
            myy += f * dy * dy
        det = mxx * myy - mxy * mxy
        if corrected and det > 1e-3 * (mxx + myy) ** 2:
            # trace of (sum_j w du_ij r_ij^T / r^2) M^-1: exact for a linear velocity field
            divergence = (gux * myy - guy * mxy + gvy * mxx - gvx * mxy) / det
        else:
            norm = wsum if local else n0
            divergence = DIM * s / norm if norm > 0.0 else 0.0
        out[i] = -density * divergence / dt
        if kind[i] == FLUID:
            lopsided = np.sqrt(ex * ex + ey * ey) / wsum if wsum > 0.0 else 1.0
            if lopsided > asymmetry_limit:
                band[i] = True
                count += 1
    return count


@numba.njit(parallel=True, cache=True)
def add_pressure_history(rhs, pressure, unknown, shift):
    """The history part of the sub-flow compressibility in eq. (10): ``rhs_i += shift P_i^n``.

    With ``kappa = 1 / (rho c^2)``, the continuity equation ``kappa dP/dt = -div u^{n+1}`` taken
    at the node, ``kappa (P^{n+1} - P^n) / dt``, turns eq. (10) into
    ``-lap P^{n+1} + shift P^{n+1} = -rho D / dt + shift P^n`` with ``shift = rho kappa / dt^2
    = 1 / (c dt)^2``; the matrix carries ``shift`` on its diagonal.  Only the unknowns: the
    Dirichlet rows keep ``P_ALE = 0``.
    """
    for i in prange(rhs.shape[0]):
        if unknown[i]:
            rhs[i] += shift * pressure[i]


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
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
    corrected,
    density,
    dt,
    out,
):
    """Eq. (11): ``u_ALE^{n+1} = u*_ALE - dt / rho grad P_ALE`` (eq. 1, ``P_j - P_i``, local sum).

    Fluid particles only; wall and dummy particles keep the wall velocity (zero).
    """
    re2 = re * re
    for i in prange(position.shape[0]):
        if kind[i] != FLUID:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        gx, gy = corrected_gradient_at(
            i,
            position,
            pressure,
            kind,
            NON_DUMMY,
            start,
            index,
            re,
            re2,
            n0,
            local,
            use_minimum,
            corrected,
        )
        out[i, 0] = velocity_star[i, 0] - dt / density * gx
        out[i, 1] = velocity_star[i, 1] - dt / density * gy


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


@numba.njit(cache=True, fastmath=SUM_FASTMATH)
def _direction_sum(position, kind, start, index, re, i):
    """``(sum_j w e_ij, sum_j w)`` over the non-dummy neighbours of ``i`` (kernel eq. 2), with
    ``e_ij`` the unit vector towards ``j``: returns ``(sx, sy, wsum)``."""
    xi = position[i, 0]
    yi = position[i, 1]
    re2 = re * re
    sx = 0.0
    sy = 0.0
    wsum = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 == 0.0 or kind[j] == DUMMY:
            continue
        r = np.sqrt(r2)
        w = weight_within(r, re)
        f = w / r
        sx += f * dx
        sy += f * dy
        wsum += w
    return sx, sy, wsum


@numba.njit(cache=True)
def asymmetry(position, kind, start, index, re, i):
    """``|sum_j w e_ij| / sum_j w`` over the non-dummy neighbours of ``i``: 0 for a full,
    symmetric neighbourhood, about 0.4 at a flat free surface, 1 for a lone pair (or none)."""
    sx, sy, wsum = _direction_sum(position, kind, start, index, re, i)
    return np.sqrt(sx * sx + sy * sy) / wsum if wsum > 0.0 else 1.0


@numba.njit(cache=True)
def covered(position, kind, start, index, re, cone_cosine, i):
    """Whether a fluid neighbour of ``i`` lies within ``re`` inside the cone of half-angle
    ``arccos(cone_cosine)`` around the direction ``-sum_j w e_ij`` in which the neighbourhood of
    ``i`` is thinnest (a symmetric neighbourhood counts as covered).  A particle on the free
    surface has open space in that direction; a hole in the interior does not."""
    xi = position[i, 0]
    yi = position[i, 1]
    sx, sy, wsum = _direction_sum(position, kind, start, index, re, i)
    norm = np.sqrt(sx * sx + sy * sy)
    if wsum == 0.0:
        return False
    if norm <= 1e-6 * wsum:
        return True
    nx = -sx / norm
    ny = -sy / norm
    for k in range(start[i], start[i + 1]):
        j = index[k]
        if kind[j] != FLUID:
            continue
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r = np.sqrt(dx * dx + dy * dy)
        if 0.0 < r < re and dx * nx + dy * ny > cone_cosine * r:
            return True
    return False


@numba.njit(parallel=True, cache=True)
def surface_set(
    position,
    kind,
    unknown,
    number_density,
    hole_density,
    start,
    index,
    re,
    cone_cosine,
    out_unknown,
):
    """Unknowns of eq. (10): those of eq. (6) plus the particles that eq. (6) puts on the free
    surface (``n* < beta n0``) although they are :func:`covered` in the direction of their
    thinnest neighbourhood: holes in the jittering interior, not the surface.  Returns how many
    were taken back."""
    count = 0
    for i in prange(position.shape[0]):
        out_unknown[i] = unknown[i]
        if kind[i] != DUMMY and not unknown[i] and number_density[i] >= hole_density:
            if covered(position, kind, start, index, re, cone_cosine, i):
                out_unknown[i] = True
                count += 1
    return count


@numba.njit(parallel=True, cache=True)
def surface_band(position, kind, unknown, start, index, re, asymmetry_limit, band):
    """The free-surface band of :func:`pressure_system` without the system: ``band[i]`` True for
    the fluid Dirichlet particles and the fluid unknowns with :func:`asymmetry` above
    ``asymmetry_limit`` (the consistent projection, solver.projection, builds its own system).
    Returns the number of band particles."""
    count = 0
    for i in prange(position.shape[0]):
        band[i] = False
        if kind[i] != FLUID:
            continue
        if not unknown[i] or asymmetry(position, kind, start, index, re, i) > asymmetry_limit:
            band[i] = True
            count += 1
    return count


@numba.njit(parallel=True, cache=True)
def extrapolate_band(position, velocity_ale, velocity, kind, band, start, index, re):
    """``u_ALE`` of a surface-band particle: the weighted mean (kernel of eq. 2, radius ``re``) of
    ``u_ALE`` over its fluid neighbours outside the band; the particle velocity ``u`` where it has
    none (a detached drop or a thin jet carries no sub-flow pressure).  Band particles read only
    particles outside the band, so the update is order-independent."""
    for i in prange(position.shape[0]):
        if band[i]:
            weighted_mean_at(
                i, position, velocity_ale, velocity, kind, band, start, index, re, velocity_ale
            )


@numba.njit(parallel=True, cache=True)
def relax_towards_particles(velocity_ale, velocity, kind, factor):
    """``u_ALE += factor (u - u_ALE)`` on the fluid particles (``subflow.relaxation_time``).

    Applied to ``u_ALE^n`` with the particle velocity ``u^n`` before eq. (8), with
    ``factor = min(dt / tau, 1)``: the term ``(u - u_ALE) / tau`` added to the right-hand side
    of eq. (8), integrated explicitly.  The sub-flow describes the flow of the particles on
    their own arrangement, but nothing in eqs. (8)-(11) keeps its momentum that of the
    particles: the free-surface band and the runaway resets change it, and in the sloshing tank
    it drifts below the particles' sloshing momentum (measured: docs/measured.md).  With it the
    sub-flow follows the particle flow on time scales longer than ``tau``, and keeps its own,
    smoother dynamics (impacts, the pressure waves of ``sound_speed``) on shorter ones.
    """
    for i in prange(velocity.shape[0]):
        if kind[i] != FLUID:
            continue
        velocity_ale[i, 0] += factor * (velocity[i, 0] - velocity_ale[i, 0])
        velocity_ale[i, 1] += factor * (velocity[i, 1] - velocity_ale[i, 1])


@numba.njit(parallel=True, cache=True)
def relax_towards_smoothed_particles(
    position, velocity_ale, velocity, kind, skip, start, index, re, factor, smoothed
):
    """``u_ALE += factor (<u>_i - u_ALE)`` on the fluid particles (``subflow.relaxation:
    smoothed``), ``<u>_i`` the kernel-weighted mean (eq. 2's weight, radius ``re``) of the
    particle velocity over the fluid neighbours of i (``u_i`` itself where it has none).

    The per-particle tie of :func:`relax_towards_particles` without the particle-scale jitter
    of ``u``: the weighted mean over the neighbourhood keeps the flow on the kernel's scale and
    averages the jitter of the MPS particles (about 0.13 m/s rms in still water).
    ``skip``: particles left out of the means besides the non-fluid ones (all false in a run);
    ``smoothed``: a scratch array shaped like ``velocity``.
    """
    for i in prange(position.shape[0]):
        if kind[i] == FLUID:
            weighted_mean_at(
                i, position, velocity, velocity, kind, skip, start, index, re, smoothed
            )
    for i in prange(position.shape[0]):
        if kind[i] != FLUID:
            continue
        velocity_ale[i, 0] += factor * (smoothed[i, 0] - velocity_ale[i, 0])
        velocity_ale[i, 1] += factor * (smoothed[i, 1] - velocity_ale[i, 1])


@numba.njit(cache=True)
def relax_mean_towards_particles(velocity_ale, velocity, kind, factor):
    """``u_ALE += factor (<u> - <u_ALE>)`` on the fluid particles, ``<.>`` the mean over the
    fluid (``subflow.relaxation: momentum``); returns the correction added (m/s, x and y).

    The fluid particles have equal mass, so this relaxes the sub-flow's momentum
    ``sum m u_ALE`` towards the particles' ``sum m u`` on the time scale tau and leaves every
    difference between the two fields other than their mean alone: the sub-flow keeps its own
    local, smoother flow, and no particle jitter is copied into it.  The uniform correction is
    divergence free inside the fluid; where it points into a wall eq. (10) stops it, so the
    momentum it restores reaches the walls through P_ALE (the force balance,
    docs/forces.md).  Applied before eq. (8), as :func:`relax_towards_particles`.
    """
    count = 0
    sum_x = 0.0
    sum_y = 0.0
    for i in range(velocity.shape[0]):
        if kind[i] == FLUID:
            count += 1
            sum_x += velocity[i, 0] - velocity_ale[i, 0]
            sum_y += velocity[i, 1] - velocity_ale[i, 1]
    if count == 0:
        return 0.0, 0.0
    shift_x = factor * sum_x / count
    shift_y = factor * sum_y / count
    for i in range(velocity.shape[0]):
        if kind[i] == FLUID:
            velocity_ale[i, 0] += shift_x
            velocity_ale[i, 1] += shift_y
    return shift_x, shift_y


@numba.njit(parallel=True, cache=True)
def reset_runaways(velocity_ale, velocity, kind, limit, excess_speed):
    """``u_ALE = u`` on the runaway fluid particles; returns how many.

    Runaway: with ``excess_speed``, ``|u_ALE| > |u| + limit`` (the sub-flow is faster than the
    particle by more than ``limit``, m/s); otherwise ``|u_ALE - u| > limit``.  The sub-flow
    describes the same flow as the particles, so a sub-flow velocity far beyond the flow's speed
    scale is numerical (it starts in splashes and thin sheets, where the approximate projection
    of eqs. (9)-(11) is not a contraction) and would otherwise grow until the run stops.  A
    sub-flow *slower* than the particle is not: at a wall impact eq. (10) stops the arriving
    fluid within a step, while the MPS particles are still on their way in.
    """
    count = 0
    limit2 = limit * limit
    for i in prange(velocity.shape[0]):
        if kind[i] != FLUID:
            continue
        if excess_speed:
            speed = np.hypot(velocity[i, 0], velocity[i, 1])
            runaway = np.hypot(velocity_ale[i, 0], velocity_ale[i, 1]) > speed + limit
        else:
            du = velocity_ale[i, 0] - velocity[i, 0]
            dv = velocity_ale[i, 1] - velocity[i, 1]
            runaway = du * du + dv * dv > limit2
        if runaway:
            velocity_ale[i, 0] = velocity[i, 0]
            velocity_ale[i, 1] = velocity[i, 1]
            count += 1
    return count
