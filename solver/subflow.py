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
- Free surface.  The wall treatment is that of the MPS step (two wall layers in the equation,
  dummies out).  The Dirichlet particles (``P_ALE = 0``): ``subflow.surface_set: open``
  (default) takes those of eq. (6) (``n* < beta n0``) except the ones with ``n* >= hole_density
  n0`` (0.9) that have a fluid neighbour within ``re_gradient`` inside a cone (half-angle
  ``surface_cone``, 45 degrees) around the direction in which their neighbourhood is thinnest
  (:func:`surface_set`).  Those are holes in the jittering interior: as Dirichlet particles
  they are pressure sinks that draw the neighbouring u_ALE in, and when they rejoin the bulk the
  convergent u_ALE gives a pressure spike over the whole column (measured on the still-water
  column: rms deviation of P_ALE from hydrostatic jumping from 230 Pa to 1-2 kPa for one step,
  several times per 100 steps).  ``mps`` uses the set of eq. (6) unchanged.
- Operators.  Convection: eq. (1) per velocity component over the fluid neighbours, normalised by
  the local weight sum (a non-conservative gradient; wall values would impose a no-slip profile).
  Viscosity: eq. (3) with the walls at rest, as in eq. (4).  Divergence eq. (9) and pressure
  gradient of eq. (11) over fluid and wall particles (walls carry the wall velocity, zero in the
  tank frame), with ``P_j - P_i`` in eq. (1) (the sub-flow moves no particle, so it needs no
  repulsive minimum-pressure stabilisation).  ``subflow.operators: corrected`` (default) adds the
  moment-matrix correction ``M_i^-1``, ``M_i = sum_j w r_ij r_ij^T / r_ij^2``, to both sums so
  that they are exact for linear fields on any arrangement; ``mps`` keeps them as printed (exact
  only on a regular lattice).  Measured on the still-water column (``hydrostatic``, l0 = 7.5 mm,
  whose MPS particles jitter at 0.13 m/s rms after 0.5 s): with the printed operators the
  gradient of the hydrostatic P_ALE is wrong by a fraction of rho g on the disordered nodes and
  u_ALE picks up the jitter (0.09 m/s rms at 1 s); corrected, it stays at 0.01 m/s.
- Poisson matrix.  Eq. (10) uses the Laplacian of eq. (3).  Its compressibility term is our
  addition to the paper, ``subflow.sound_speed`` (default c = 10 m/s, about 3 times the fastest
  flow of the built-in scenes; 0 gives the incompressible eq. (10) with the term of eq. (6),
  relative size ~1e-5).  With c > 0 eq. (10) carries ``kappa (P^{n+1} - P^n) / dt`` of the
  continuity equation, ``kappa = 1 / (rho c^2)`` (:func:`add_pressure_history`), taken at the
  node (the node's own P^n; the ALE convection of P is left out).  Why: the incompressible
  sub-flow stops fluid that reaches a wall within one time step, so at the onset of an impact
  P_ALE jumped by ``rho Delta u l / dt`` for a step (3 -> 14.5 -> 1.6 kPa at 4 mm), a spike
  whose size grows as dt shrinks.  With a sound speed the wall stops the fluid over the time
  sound takes to cross the impact region, with Joukowsky's ``rho c Delta u`` (tested on falling
  still water: within 11 % at 7.5 mm, first order in l0).  A steady pressure is unchanged (P^n
  = P^{n+1} cancels), and the first step from t = 0, which has no history, is incompressible
  (started from P_ALE = 0 instead, still water rings acoustically for more than a second).
  Measured on the 4 mm dam break (P1 every 1 ms, the MPS first impact, 1 / 2 threads): noise
  measure 0.31 / 0.29 of the MPS one (incompressible: 0.58 / 0.55), impulse -1.7 / +0.7 %
  (-12 / -10 %), peak 9.5 kPa (13.1 kPa; MPS 10.4 / 11.0 kPa), 2.9 sub-flow iterations per
  step instead of 9.3.  The choice of c, swept on that run (1 thread; c in m/s: noise ratio,
  impulse): 5: 0.21, +18 %; 7.2: 0.25, +4.6 %; 9.6: 0.30, -3.2 %; 10: 0.31, -1.7 %; 14: 0.38,
  -10 %; 20: 0.42, -11 %; 50: 0.68, -12 %.  In the T = 1.3 s sloshing tank (5 mm, 18 periods)
  the residual about the 5 ms average during impacts is 0.32-0.46 of the MPS one at 10 m/s
  (20 m/s: 0.62-1.07; incompressible 1.0-2.4), the largest P_ALE 9.0 and 13.6 kPa (MPS 18.2
  and 14.1 kPa; incompressible 26.3 and 63.7 kPa), the impulse per period unchanged; the cost
  is a lower 5 ms-averaged peak (per-period median 2.2-2.3 kPa against 2.3-3.6 kPa
  incompressible and 3.3-3.8 kPa MPS) and acoustic ringing after each impact at the
  quarter-wave period of the 6 cm layer, 4 h / c = 24 ms, by up to about 1 kPa (in the dam
  break, P_ALE dips to -1 kPa at 0.8-0.85 s, after the second impact).  At T = 1.7 s the
  residual is 0.6-1.0 of the MPS one (incompressible 1.3-2.1), single samples still reach
  7.5-7.8 kPa (MPS 3.4-4.9 kPa).  At half the
  time step (cfl 0.1; c = 9.6 m/s) the dam-break noise measure is 0.52 of the MPS one
  (incompressible 1.26).
- Poisson solve.  What is valid between the two solves of a step is reused: the neighbour list,
  the matrix buffers, the solver's work space and the deflation aggregates of the MPS set-up
  (the unknowns of eq. (10) include those of eq. (6); ``A Z`` and the coarse matrix are formed
  from the eq. (10) matrix).  ``subflow.tolerance`` (default 1e-4) is looser than the MPS
  solve's 1e-8: the sub-flow moves no particle, so its solve error cannot grow through the
  chaotic particle motion; measured on the 4 mm dam break to 0.6 s, 1e-4 instead of 1e-8 leaves
  the particles and the MPS pressure bit for bit the same and changes P_ALE at P1 by at most
  0.0046 % of its peak, with 6.9 instead of 15.1 iterations per step (incompressible; with the
  sound speed of 10 m/s: 0.019 % and 2.8 instead of 6.4 iterations, and 1e-3 would give
  2.8 %).  The free-surface band
  (below) and the matrix are made in the neighbour pass of :func:`pressure_system`.
- Free surface band.  Nodes with a one-sided neighbourhood make the approximate projection of
  eqs. (9)-(11) unstable: on a disordered arrangement the linear map ``u* -> u^{n+1}`` has
  eigenvalues below -1 (measured -1.34 on the still-water column at l0 = 15 mm after 0.6 s),
  localised at Dirichlet particles and the unknowns beside them.
  ``subflow.surface_velocity: extrapolate`` (default) overwrites ``u_ALE`` on the band
  (Dirichlet particles and unknowns with neighbourhood asymmetry above
  ``subflow.surface_asymmetry``, default 0.1) by its weighted mean over the neighbours inside
  the fluid, the free-surface velocity condition of grid methods
  (MAC); with it the largest eigenvalue is 1.00-1.006.  ``particle`` sets ``u_ALE = u`` there
  (the kinematic condition: nodes on the surface are material; it removed an earlier blow-up by
  a factor of about 3 per step after 320 steps, but it feeds the particle jitter in: eigenvalues
  up to 2.3), ``free`` leaves the band to eqs. (8)-(11).
- Synchronisation.  ``u_ALE = u`` at t = 0; ``subflow.resync_interval`` steps (0 = never, the
  default) re-synchronises it with the particle velocity; ``subflow.relaxation_time`` tau
  (0 = off, the default) relaxes it towards the particle velocity on the time scale tau
  (:func:`relax_towards_particles`).  The drift ``rms|u_ALE - u|`` is written
  per output sample so its size stays visible.
- Runaway particles.  In splashes and thin sheets the approximate projection can still amplify
  u_ALE locally.  :func:`reset_runaways` sets ``u_ALE = u`` on a runaway particle, with the
  limit ``subflow.reset_deviation`` (default 1.0) reference speeds ``sqrt(2 g H)``; the count is
  written per sample (``subflow_resets``).  Without it the dam break (l0 = 4 mm) stopped at
  0.32 s and the T = 1.3 s sloshing tank (5 mm) at 4.2 s; with it both complete.  Runaway
  means ``subflow.reset_criterion: speed`` (default): ``|u_ALE| > |u| + limit``, a sub-flow
  faster than the particle.  ``deviation``, ``|u_ALE - u| > limit``, also resets the sub-flow
  that eq. (10) has just stopped at a wall while the MPS particles still arrive at 2-3 m/s, and
  every such reset hands the arriving momentum back for the next step to stop again: on the
  4 mm dam break to 1 s it reset 1,501 particles (``speed``: 124), and over the first impact at
  P1 its residual was 1.8 times the MPS one in pascals (``speed``: 0.72 times), its noise
  measure 0.71 of the MPS one (``speed``: 0.58) and its impulse 22 % low (``speed``: 12 %).

Status (measured, issue 3): the still-water column is stable and smooth (P_ALE within 0.2 % of
rho g (h - y) with the surface h it shows, temporal standard deviation a small fraction of the
MPS pressure's over [1, 4] s, see tests/test_subflow_hydrostatic.py).  At the dam-break impact
P_ALE meets the issue's noise measure (at most 1/3 of the MPS one) and impulse (within 10 %)
with the sub-flow sound speed above; incompressible, what is left is the impact onset: in the
first 20 ms (per step, 4 mm) the P_ALE residual was 3.0 kPa against 2.6 kPa, from single-step
spikes as fluid arrives at the wall and from changes of the Dirichlet set beside the probe (36 %
of the residual energy in 3.5 % of the steps).  Tried against it, incompressible, and not kept
(per step, 4 mm, residual against 1.06 kPa with the defaults): a free-slip wall in eq. (9),
surface_set ``mps``, hole_density 0.8 (none lowered it by more than 13 %), the band extrapolated
over 2.1 l0 instead of 4 l0 (1.8 kPa), ``surface_velocity: particle`` (3.2 kPa), no convection
term (1.3 kPa).  At a spike (4 mm, t = 0.261 s) the fluid beside the wall at P1 runs up it at
2-4 m/s while its u_ALE still points into the wall at about 1 m/s, the wall particles there
carry about 30 kPa of P_ALE, and the fluid particles touching the wall are Dirichlet (n*/n0 =
0.88-0.90): the pressure falls from 30 kPa to zero within one spacing.

One step from rest (issue 3; "to round-off" withdrawn by issue 17, decision 3).  One sub-flow
step on the resting initial lattice of the still-water column does not leave u_ALE at rest: its
largest component is 0.350, 0.356 and 0.361 g dt at l0 = H/20, H/40 and H/80 (in the bottom
corners), 0.121, 0.119 and 0.185 g dt at least H/4 from the walls and the surface; it does not
shrink with l0 (tests/test_subflow_hydrostatic.py pins these levels).  Why it is not round-off:
the Laplacian of eq. (10) is that of eq. (3), not the product D G of the divergence of eq. (9)
and the gradient of eq. (11).  Its truncated stencils at the surface and at the walls are not
zero on a linear field, while the divergence of the uniform u* there is zero (surface) or not
(walls, which carry zero velocity), so the hydrostatic pressure does not solve eq. (10) on that
lattice and the first P_ALE is only approximately hydrostatic; later steps correct it (the
settled averages above).  The exact projection does not help either: with eq. (10) built as
D G from the corrected operators (a scipy prototype on the H/40 lattice, 1,874 unknowns, direct
solve, not committed) one step leaves 0.0023 g dt (at the Dirichlet particles in the top
corners), but P_ALE on the wall particles is not determined by it (up to 1.4e9 Pa, against
3 kPa hydrostatic) and reaches 0.83 MPa at the fluid particles in the corners; G also has the
checkerboard null space of wide gradient stencils (|G (-1)^(i+j)| = 1e-12 in the interior).
The probes read the wall pressure, so D G would need a sub-flow wall condition of its own (a
Neumann wall pressure) instead of the MPS step's.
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
    out,
):
    """Eq. (8): ``u*_ALE = u_ALE + dt [-((u_ALE - u) . grad) u_ALE + g + nu lap u_ALE]``.

    Writes ``out`` for every particle: fluid particles get the predicted velocity, wall and dummy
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
        if convection and wsum > 0.0:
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
    """Eqs. (9)-(10): the system of eq. (10) and the free-surface band, in one neighbour pass.

    ``out`` gets the right-hand side ``-rho D_i / dt`` of ``-lap P_ALE`` on the unknowns, with
    ``D_i`` the divergence model eq. (9) over fluid and wall neighbours, normalised by ``n0``
    or, with ``local``, by the local sum of weights; ``corrected`` applies the moment-matrix
    correction.  ``diag, row_len, col, val`` get the matrix rows of eq. (10) (the Laplacian of
    eq. (3) with radius ``re_laplacian`` and ``coef = 2d / (lambda n0)``, plus ``shift`` on the
    diagonal), those of :func:`solver.pressure.assemble_poisson` (the diagonal to round-off: its
    sum may be reassociated).  ``band[i]`` is True for the fluid Dirichlet particles and for the
    fluid unknowns whose neighbourhood is one-sided (:func:`asymmetry` above
    ``asymmetry_limit``).  Returns the number of band particles.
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
        xi = position[i, 0]
        yi = position[i, 1]
        s = 0.0
        wsum = 0.0
        # velocity-gradient tensor sums and the moment matrix, for the corrected form (most
        # candidates of the list lie beyond re: skipping them early is 1.8x faster than a
        # branch-free loop).  One pass for the matrix row (operators.poisson_row_at), the
        # divergence (operators.divergence_at) and the asymmetry sums: three passes through those
        # per-particle functions gave the same bits but took 2.0x as long (4,660 particles)
        gux = 0.0
        guy = 0.0
        gvx = 0.0
        gvy = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        ex = 0.0  # sum_j w e_ij, for the asymmetry
        ey = 0.0
        d = shift
        m = start[i]
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            if r2 >= re_laplacian2 or r2 <= 0.0:
                continue
            r = np.sqrt(r2)
            # the matrix row, as in operators.poisson_row_at (pressure.assemble_poisson)
            a = coef * weight_within(r, re_laplacian)
            d += a
            if unknown[j]:
                col[m] = j
                val[m] = -a
                m += 1
            if r2 >= re2:
                continue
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
        diag[i] = d
        row_len[i] = m - start[i]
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
