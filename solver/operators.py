"""MPS particle-interaction models (Koshizuka & Oka 1996; Sueyoshi et al. eqs. 1-3, 5, 9).

Two levels.  The per-particle functions (``*_at``) give one operator at particle ``i`` from its
neighbour list; numba compiles them inline into their callers, with the caller's fast-math
flags, so each caller keeps the floating-point behaviour it had when the loop was its own.  The
kernels of :mod:`solver.mps` and :mod:`solver.subflow` and the whole-array kernels at the end of
this module (number density, gradient, Laplacian, divergence) call them: the tests of the
whole-array kernels test what the methods run.  Every sum has one weight, :func:`weight_within`
(eq. 2), behind the two guarded forms :func:`weight` (from the distance) and :func:`weight_r2`
(from the squared distance, branch-free).

A neighbour list ``(start, index)`` comes from :mod:`solver.neighbours`; every kernel recomputes
the distance and applies its own radius ``re`` (``re2 = re * re``), so one list built with the
largest radius serves every operator; the caller passes the shorter *near* list to the kernels
of the short radii (:meth:`solver.simulation.Simulation.neighbours`), which find the same
neighbours in it in the same order.  Which neighbours ``j`` take part in a sum is a
``selection`` of particle kinds (:data:`ALL_NEIGHBOURS`, :data:`NON_DUMMY`, :data:`FLUID_ONLY`);
the whole-array kernels take a boolean ``participates[j]`` instead, and ``rows[i]`` says whether
the operator is evaluated at ``i``.
"""

import os

# Numba's OpenMP worker threads spin while they wait for the next parallel loop.  On this
# project's shared 2-core machine a spinning thread takes the core that the working thread (or
# another job) needs: with one other busy process, the 2-thread dam break ran 1.8x slower than
# with passive waiting, and two concurrent runs stalled each other for minutes.  Passive waiting
# costs about 15 % on an idle machine.  It must be set before the first parallel kernel runs
# (libgomp reads it when numba loads it); an explicit setting in the environment wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba import prange  # noqa: E402

from solver.kinds import DUMMY, FLUID  # noqa: E402

DIM = 2

#: fast-math flags of the neighbour-loop kernels: LLVM may reorder their floating-point sums (and
#: nothing else: every pair term is computed exactly), which lets it vectorise the loops
SUM_FASTMATH = {"reassoc"}

#: neighbour selections: which neighbours ``j`` of a particle take part in a sum
ALL_NEIGHBOURS = 0
#: fluid and wall particles (the dummy layers only complete the number density)
NON_DUMMY = 1
#: fluid particles only
FLUID_ONLY = 2


# -- the kernel of eq. (2) ---------------------------------------------------------------------
@numba.njit(inline="always")
def weight_within(r, re):
    """Kernel of eq. (2) inside its support, ``w(r) = re / r - 1`` for ``0 < r < re``.

    The one place the weight is written; :func:`weight` and :func:`weight_r2` add the support.
    """
    return re / r - 1.0


@numba.njit(inline="always")
def weight(r, re):
    """Kernel of eq. (2): ``w(r) = re / r - 1`` for ``r <= re``, 0 beyond."""
    if r >= re or r <= 0.0:
        return 0.0
    return weight_within(r, re)


@numba.njit(inline="always")
def weight_r2(r2, re, re2, include):
    """``weight(sqrt(r2), re)`` if ``include``, else 0, from the squared distance, branch-free.

    Outside the radius the square root and division still run (on ``re2``, harmlessly) so that
    a loop over neighbours vectorises.
    """
    inside = include & (r2 < re2) & (r2 > 0.0)  # & not and: no short-circuit branch
    w = weight_within(np.sqrt(r2 if inside else re2), re)
    return w if inside else 0.0


@numba.njit(inline="always")
def takes_part(kind, j, selection):
    """Whether neighbour ``j`` (of kind ``kind[j]``) is in ``selection``."""
    if selection == FLUID_ONLY:
        return kind[j] == FLUID
    if selection == NON_DUMMY:
        return kind[j] != DUMMY
    return True


# -- per-particle operators --------------------------------------------------------------------
@numba.njit(inline="always")
def number_density_at(i, position, start, index, re, re2):
    """Particle number density, eq. (5): ``n_i = sum_{j != i} w(r_ij)`` over all neighbours."""
    xi = position[i, 0]
    yi = position[i, 1]
    s = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        s += weight_r2(dx * dx + dy * dy, re, re2, True)
    return s


@numba.njit(inline="always")
def laplacian_sum_at(i, position, value, kind, selection, start, index, re, re2):
    """The sum of the Laplacian model eq. (3), ``sum_j w(r_ij) (phi_j - phi_i)``, of a scalar
    field; the Laplacian is ``2d / (lambda n0)`` times it."""
    xi = position[i, 0]
    yi = position[i, 1]
    phi = value[i]
    s = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        w = weight_r2(dx * dx + dy * dy, re, re2, takes_part(kind, j, selection))
        s += w * (value[j] - phi)
    return s


@numba.njit(inline="always")
def laplacian_sum_vector_at(i, position, values, kind, selection, start, index, re, re2):
    """:func:`laplacian_sum_at` of each component of an (N, 2) field: returns ``(sx, sy)``."""
    xi = position[i, 0]
    yi = position[i, 1]
    ui = values[i, 0]
    vi = values[i, 1]
    sx = 0.0
    sy = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        w = weight_r2(dx * dx + dy * dy, re, re2, takes_part(kind, j, selection))
        sx += w * (values[j, 0] - ui)
        sy += w * (values[j, 1] - vi)
    return sx, sy


@numba.njit(inline="always")
def gradient_at(i, position, value, kind, selection, start, index, re, re2, n0, local, use_minimum):
    """Gradient model, eq. (1): ``(d / N_i) sum_j w (phi_j - phi_ref) r_ij / |r_ij|^2``.

    ``phi_ref`` is ``phi_i`` as printed in eq. (1) or, with ``use_minimum``, the minimum of
    ``phi`` over ``i`` and its selected neighbours within ``re`` (Koshizuka & Oka 1996: every pair
    then repels, the pressure gradient of eq. 7).  ``N_i`` is ``n0`` or, with ``local``, the local
    weight sum.  One pass: ``sum_j f_j (phi_j - phi_ref) r_ij = sum_j f_j phi_j r_ij - phi_ref
    sum_j f_j r_ij`` with ``f_j = w / r^2``, ``phi_ref`` found along the way.  Returns
    ``(gx, gy)``, zero where ``N_i`` is not positive.
    """
    xi = position[i, 0]
    yi = position[i, 1]
    pmin = value[i]
    sx = 0.0
    sy = 0.0
    spx = 0.0
    spy = 0.0
    wsum = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or not takes_part(kind, j, selection):
            continue
        pj = value[j]
        if use_minimum and pj < pmin:
            pmin = pj
        if r2 <= 0.0:  # weight(0, re) == 0
            continue
        w = weight_within(np.sqrt(r2), re)
        f = w / r2
        sx += f * dx
        sy += f * dy
        spx += f * pj * dx
        spy += f * pj * dy
        wsum += w
    gx = spx - pmin * sx
    gy = spy - pmin * sy
    norm = wsum if local else n0
    if norm > 0.0:
        gx *= DIM / norm
        gy *= DIM / norm
    else:
        gx = 0.0
        gy = 0.0
    return gx, gy


@numba.njit(inline="always")
def symmetric_gradient_at(i, position, value, kind, selection, start, index, re, re2, n0):
    """Pairwise-antisymmetric gradient: ``(d / n0) sum_j w (phi_i + phi_j) r_ij / |r_ij|^2``.

    The sum of eq. (1) with ``phi_j - phi_i`` replaced by ``phi_i + phi_j``, the form of SPH's
    momentum-conserving pressure force at uniform density (Monaghan 1992, Annu. Rev. Astron.
    Astrophys. 30, 543-574) written with the MPS kernel (eq. 2): the pair term is antisymmetric
    in ``i, j``, so the pressure forces of a pair are equal and opposite and the fluid's
    momentum changes only through the walls.  Both forms agree where
    ``sum_j w r_ij / |r_ij|^2 = 0`` (the interior of a regular lattice), so it is exact there
    for a linear field; elsewhere the extra term
    ``2 phi_i sum_j w r_ij / r^2`` pushes particles from crowded to sparse regions when
    ``phi >= 0``.  Its adjoint is minus the divergence of eq. (9) with the same ``n0``
    normalisation.  Returns ``(gx, gy)``.
    """
    xi = position[i, 0]
    yi = position[i, 1]
    phi = value[i]
    gx = 0.0
    gy = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 <= 0.0 or not takes_part(kind, j, selection):
            continue
        f = weight_within(np.sqrt(r2), re) / r2 * (phi + value[j])
        gx += f * dx
        gy += f * dy
    return DIM * gx / n0, DIM * gy / n0


@numba.njit(inline="always")
def corrected_gradient_at(
    i, position, value, kind, selection, start, index, re, re2, n0, local, use_minimum, corrected
):
    """Gradient model eq. (1) in the form of the sub-flow (eq. 11), optionally corrected.

    ``sum_j w (phi_j - phi_ref) r_ij / |r_ij|^2`` over the selected neighbours within ``re``,
    ``phi_ref = phi_i`` (or, with ``use_minimum``, the neighbourhood minimum, found in a first
    pass); with ``corrected`` (and a well-conditioned moment matrix) multiplied by ``M_i^-1``,
    ``M_i = sum_j w r_ij r_ij^T / |r_ij|^2``, which makes it exact for a linear field on any
    arrangement, else by ``d / N_i`` (``N_i`` is ``n0`` or, with ``local``, the local weight
    sum; the raw sum where ``N_i`` is not positive).  Returns ``(gx, gy)``.
    """
    xi = position[i, 0]
    yi = position[i, 1]
    reference = value[i]
    if use_minimum:
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if takes_part(kind, j, selection) and value[j] < reference:
                if np.hypot(position[j, 0] - xi, position[j, 1] - yi) < re:
                    reference = value[j]
    gx = 0.0
    gy = 0.0
    wsum = 0.0
    mxx = 0.0
    mxy = 0.0
    myy = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 == 0.0 or not takes_part(kind, j, selection):
            continue
        w = weight_r2(r2, re, re2, True)
        f = w / r2
        gx += f * (value[j] - reference) * dx
        gy += f * (value[j] - reference) * dy
        wsum += w
        mxx += f * dx * dx
        mxy += f * dx * dy
        myy += f * dy * dy
    det = mxx * myy - mxy * mxy
    if corrected and det > 1e-3 * (mxx + myy) ** 2:
        # first-order consistent: grad = M^-1 sum_j w (P_j - P_i) r_ij / r^2 with the moment
        # matrix M = sum_j w r_ij r_ij^T / r^2 (equals sum w / d on a full lattice)
        cx = (myy * gx - mxy * gy) / det
        cy = (mxx * gy - mxy * gx) / det
        gx = cx
        gy = cy
    else:
        norm = wsum if local else n0
        if norm > 0.0:
            gx *= DIM / norm
            gy *= DIM / norm
    return gx, gy


@numba.njit(inline="always")
def gradient_factor(mxx, mxy, myy, norm, corrected):
    """The factor ``T`` of the gradient ``T sum_j w (phi_j - phi_i) r_ij / r^2`` from the moment
    sums ``M = sum_j w r_ij r_ij^T / r^2``: ``M^-1`` with ``corrected`` and a well-conditioned
    ``M`` (the moment-matrix correction, exact for linear fields), else ``d / norm`` (eq. 1;
    1 where ``norm`` is not positive).  Returns ``(txx, txy, tyy)`` of the symmetric ``T``; as
    :func:`corrected_gradient_at` applies it (that one keeps its own arithmetic, bit for bit)."""
    det = mxx * myy - mxy * mxy
    if corrected and det > 1e-3 * (mxx + myy) ** 2:
        return myy / det, -mxy / det, mxx / det
    scale = DIM / norm if norm > 0.0 else 1.0
    return scale, 0.0, scale


@numba.njit(inline="always")
def velocity_laplacian_gradient_sums_at(
    i, position, values, kind, start, index, re_laplacian, re_laplacian2, re_gradient, re_gradient2
):
    """The sums of eq. (3) and eq. (1) for both components of an (N, 2) field, in one pass.

    Returns ``(lap_u, lap_v, gux, guy, gvx, gvy, wsum)``: the Laplacian sums of
    :func:`laplacian_sum_vector_at` over all neighbours within ``re_laplacian``, and, over the
    fluid neighbours within ``re_gradient``, the gradient sums ``sum_j f du dx, sum_j f du dy,
    sum_j f dv dx, sum_j f dv dy`` (``f = w / |r_ij|^2``, ``(du, dv) = u_j - u_i``) with their
    weight sum: the gradient of eq. (1) with the local normalisation is ``d / wsum`` times them.
    The viscous and convective terms of the sub-flow's eq. (8) (one pass: two passes would let
    LLVM vectorise, and so reorder, the Laplacian sum).
    """
    xi = position[i, 0]
    yi = position[i, 1]
    ui = values[i, 0]
    vi = values[i, 1]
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
        r2 = dx * dx + dy * dy
        du = values[j, 0] - ui
        dv = values[j, 1] - vi
        wl = weight_r2(r2, re_laplacian, re_laplacian2, True)
        lap_u += wl * du
        lap_v += wl * dv
        if r2 >= re_gradient2 or r2 == 0.0 or not takes_part(kind, j, FLUID_ONLY):
            continue
        w = weight_r2(r2, re_gradient, re_gradient2, True)
        f = w / r2
        gux += f * du * dx
        guy += f * du * dy
        gvx += f * dv * dx
        gvy += f * dv * dy
        wsum += w
    return lap_u, lap_v, gux, guy, gvx, gvy, wsum


@numba.njit(inline="always")
def upwind_convection_at(i, position, values, kind, start, index, re, re2, rel_x, rel_y, dt):
    """First-order upwind ALE convection ``((u_ALE - u) . grad) u_ALE`` of eq. (8) at ``i``,
    with the relative velocity ``(rel_x, rel_y)``, limited so that one step of it makes no new
    extremum.  Returns ``(cx, cy)``.

    The gradient of each component is the least-squares (moment-matrix corrected) form of
    eq. (1), ``M_U^-1 sum_j w (u_j - u_i) r_ij / r^2``, over the *upstream* fluid neighbours
    ``U = {j : r_ij . rel < 0}`` within ``re`` only: exact for a linear field when ``M_U`` is
    well conditioned (else the MPS normalisation ``d / sum_U w``; no convection without an
    upstream neighbour).  Upwinding is the standard cure of the centred explicit advection,
    which amplifies every mode (e.g. LeVeque 2002, Finite Volume Methods for Hyperbolic
    Problems, ch. 4 and 8).  The limiter: ``-dt c`` of each component is clipped to the range
    of ``u_j - u_i`` over ``U``, so ``u_i - dt c`` stays within the upstream values (a
    max-principle bound; it acts where ``dt |rel|`` exceeds the upstream distances).
    """
    if rel_x == 0.0 and rel_y == 0.0:
        return 0.0, 0.0
    xi = position[i, 0]
    yi = position[i, 1]
    ui = values[i, 0]
    vi = values[i, 1]
    gux = 0.0
    guy = 0.0
    gvx = 0.0
    gvy = 0.0
    wsum = 0.0
    mxx = 0.0
    mxy = 0.0
    myy = 0.0
    du_lo = 0.0
    du_hi = 0.0
    dv_lo = 0.0
    dv_hi = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        if kind[j] != FLUID:
            continue
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 == 0.0 or dx * rel_x + dy * rel_y >= 0.0:
            continue
        w = weight_r2(r2, re, re2, True)
        f = w / r2
        du = values[j, 0] - ui
        dv = values[j, 1] - vi
        gux += f * du * dx
        guy += f * du * dy
        gvx += f * dv * dx
        gvy += f * dv * dy
        mxx += f * dx * dx
        mxy += f * dx * dy
        myy += f * dy * dy
        wsum += w
        du_lo = min(du_lo, du)
        du_hi = max(du_hi, du)
        dv_lo = min(dv_lo, dv)
        dv_hi = max(dv_hi, dv)
    if wsum == 0.0:
        return 0.0, 0.0
    txx, txy, tyy = gradient_factor(mxx, mxy, myy, wsum, True)
    ax = txx * gux + txy * guy
    ay = txy * gux + tyy * guy
    bx = txx * gvx + txy * gvy
    by = txy * gvx + tyy * gvy
    cx = rel_x * ax + rel_y * ay
    cy = rel_x * bx + rel_y * by
    # the step's change -dt c within the upstream range of u_j - u_i
    cx = -min(max(-dt * cx, du_lo), du_hi) / dt
    cy = -min(max(-dt * cy, dv_lo), dv_hi) / dt
    return cx, cy


@numba.njit(inline="always")
def divergence_at(
    i, position, velocity, kind, selection, start, index, re, re2, n0, local, corrected
):
    """Divergence model, eq. (9): ``(d / N_i) sum_j w (u_j - u_i) . r_ij / |r_ij|^2``.

    Over the selected neighbours within ``re`` (``re2`` is the cutoff of the squared distance);
    ``N_i`` is ``n0`` or, with ``local``, the local weight sum as printed in eq. (9), 0 where it
    is not positive.  With ``corrected`` (and a well-conditioned moment matrix
    ``M_i = sum_j w r_ij r_ij^T / |r_ij|^2``) the trace of ``(sum_j w du_ij r_ij^T / r^2)
    M_i^-1`` instead, exact for a linear velocity field on any arrangement.
    """
    xi = position[i, 0]
    yi = position[i, 1]
    s = 0.0
    wsum = 0.0
    gux = 0.0
    guy = 0.0
    gvx = 0.0
    gvy = 0.0
    mxx = 0.0
    mxy = 0.0
    myy = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        if not takes_part(kind, j, selection):
            continue
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 <= 0.0:
            continue
        r = np.sqrt(r2)
        w = weight_within(r, re)
        du = velocity[j, 0] - velocity[i, 0]
        dv = velocity[j, 1] - velocity[i, 1]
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
        return (gux * myy - guy * mxy + gvy * mxx - gvx * mxy) / det
    norm = wsum if local else n0
    return DIM * s / norm if norm > 0.0 else 0.0


@numba.njit(inline="always")
def number_density_rate_at(i, position, velocity, kind, selection, start, index, re, re2):
    """Rate of the number density, ``Dn_i/Dt = sum_j (dw/dr)(r_ij) (r_ij . u_ij) / |r_ij|``.

    With ``w = re / r - 1`` (eq. 2), ``dw/dr = -re / r^2``, so ``Dn_i/Dt = -sum_j re (r_ij .
    u_ij) / r^3`` (``u_ij = u_j - u_i``): the higher-order source (HS) of Khayyer & Gotoh (2009,
    Coast. Eng. 56, 419-440), the analytic time derivative of eq. (5).  In the continuum limit
    ``-(1 / n0) Dn/Dt`` is the velocity divergence (for ``u = eps r``: ``2 eps`` in 2D); on the
    square lattice it is ``eps sum_j re / r / n0``, larger (2.85 eps at ``re = 2.1 l0``).  Over
    the selected neighbours within ``re``.
    """
    xi = position[i, 0]
    yi = position[i, 1]
    s = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        if not takes_part(kind, j, selection):
            continue
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 <= 0.0:
            continue
        du = velocity[j, 0] - velocity[i, 0]
        dv = velocity[j, 1] - velocity[i, 1]
        s += re / (r2 * np.sqrt(r2)) * (du * dx + dv * dy)
    return -s


@numba.njit(inline="always")
def symmetric_space_potential_gradient_at(i, position, value, kind, start, index, re, re2, n0):
    """:func:`symmetric_gradient_at` over the non-dummy neighbours plus
    :func:`space_potential_gradient_at`, from one loop over the row: each pair's distance and
    weight serve both sums (the stabilised method's gradient of eq. 7 with its space potential
    particles).  Returns ``(gx, gy)``."""
    xi = position[i, 0]
    yi = position[i, 1]
    phi = value[i]
    gx = 0.0
    gy = 0.0
    s = 0.0
    cx = 0.0
    cy = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 <= 0.0:
            continue
        w = weight_within(np.sqrt(r2), re)
        s += w
        cx += w * dx
        cy += w * dy
        if kind[j] != DUMMY:
            f = w / r2 * (phi + value[j])
            gx += f * dx
            gy += f * dy
    sx, sy = _space_potential_term(s, cx, cy, phi, re, n0)
    return DIM * gx / n0 + sx, DIM * gy / n0 + sy


@numba.njit(inline="always")
def _space_potential_term(s, cx, cy, phi, re, n0):
    """The space potential particle's gradient term (:func:`space_potential_gradient_at`) from
    the row's sums: the weight ``s = n_i`` and the weighted centroid ``(cx, cy) = sum_j w
    r_ij``.  ``(0, 0)`` where the neighbourhood is full or the centroid is at the particle."""
    c = np.sqrt(cx * cx + cy * cy)
    if s >= n0 or c <= 0.0:
        return 0.0, 0.0
    ws = n0 - s
    f = -DIM * phi * ws * (ws + 1.0) / (re * n0 * c)  # w_s / r_s = w_s (w_s + 1) / re
    return f * cx, f * cy


@numba.njit(inline="always")
def space_potential_gradient_at(i, position, start, index, re, re2, n0, phi):
    """Gradient term of the space potential particle (SPP) of Tsuruta, Khayyer & Gotoh (2015,
    Int. J. Comput. Fluid Dyn. 29, 100-119), for the pairwise-antisymmetric gradient.

    A particle whose number density (eq. 5, every neighbour within ``re``, dummies included)
    falls short of ``n0`` gets one virtual neighbour of pressure 0 with the missing weight
    ``w_s = n0 - n_i``, at the distance ``r_s = re / (w_s + 1)`` where eq. (2) gives that weight,
    on the side opposite the weighted centroid of its neighbours.  Its term of
    :func:`symmetric_gradient_at` is ``(d / n0) w_s (phi_i + 0) e_s / r_s``; returned as
    ``(gx, gy)`` (0 where the neighbourhood is full or the centroid is at the particle).
    """
    xi = position[i, 0]
    yi = position[i, 1]
    s = 0.0
    cx = 0.0
    cy = 0.0
    for k in range(start[i], start[i + 1]):
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        if r2 >= re2 or r2 <= 0.0:
            continue
        w = weight_within(np.sqrt(r2), re)
        s += w
        cx += w * dx
        cy += w * dy
    return _space_potential_term(s, cx, cy, phi, re, n0)


@numba.njit(inline="always")
def poisson_row_at(
    i,
    position,
    kind,
    unknown,
    start,
    index,
    re,
    re2,
    coef,
    shift,
    col,
    val,
    higher_order=False,
    missing_n0=0.0,
    velocity=None,
):
    """Row ``i`` of ``-lap P + shift P`` with the Laplacian of eq. (3) as a matrix.

    ``coef = 2d / (lambda n0)``.  Every non-dummy neighbour within ``re`` adds ``coef w`` to the
    diagonal; the unknown ones also get the entry ``-coef w``, written to ``col, val`` from slot
    ``start[i]`` on (Dirichlet neighbours, ``P = 0``, need none).  Returns ``(diagonal, row
    length)``.

    ``higher_order``: the higher-order Laplacian (HL) of Khayyer & Gotoh (2010, Appl. Ocean Res.
    32:124-131) instead, ``lap phi_i = (1 / n0) sum_j C (5 - d) re / r_ij^3 (phi_j - phi_i)``
    (the divergence of the kernel gradient, second derivatives of ``w = re / r - 1``, no
    lambda), with ``coef = C (5 - d) re / n0``
    (:func:`solver.geometry.higher_order_laplacian_coefficient`): the pair entry is ``coef /
    r^3`` in place of ``coef w``, over the same neighbours (non-dummy, ``0 < r < re``).

    ``missing_n0 > 0`` (eq. 3 only): the space potential particle of Tsuruta, Khayyer & Gotoh
    (2015, Int. J. Comput. Fluid Dyn. 29, 100-119).  A neighbour of pressure 0 and weight ``w``
    adds ``coef w`` to the diagonal and nothing else; the virtual particle of row ``i`` carries
    the weight its neighbourhood misses, ``missing_n0 - n_i`` with ``n_i`` the number density
    (eq. 5) of this kernel over every neighbour within ``re``, dummies included (so that walls
    count as full): ``diag += coef max(missing_n0 - n_i, 0)``.  The missing part of the support
    is read as fluid at ``P = 0``; the entry vanishes in a full neighbourhood and grows
    continuously as it empties.

    ``velocity`` (an (N, 2) array, or None): also the number-density rate of
    :func:`number_density_rate_at` over the same pairs (non-dummy, ``0 < r < re``), from the
    same distances, in the same loop (the stabilised method's mixed source; its own pass took
    0.48 ms per step at 5 mm, issue 38).  Returns ``(diagonal, row length, rate)``, the rate 0
    without ``velocity``.
    """
    xi = position[i, 0]
    yi = position[i, 1]
    d = shift
    m = start[i]
    missing = missing_n0 > 0.0
    n = 0.0
    rate = 0.0
    for k in range(start[i], start[i + 1]):
        # branch-free (the outcome of each test below is a coin toss for the branch predictor):
        # a candidate outside the radius takes r = re, where w(re, re) = 0 exactly; every
        # candidate is written to the next free slot m <= k of the row, which only an entry
        # keeps (0.39-0.40 ms against 0.41 with branches, 5 mm violent state, issue 38)
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        r2 = dx * dx + dy * dy
        inside = (r2 < re2) & (r2 > 0.0)  # & not and: no short-circuit branch
        r2 = r2 if inside else re2
        r = np.sqrt(r2)
        w = weight_within(r, re)
        if missing:
            n += w
        a = coef / (r2 * r) if higher_order else coef * w
        entry = inside & (kind[j] != DUMMY)
        a = a if entry else 0.0
        d += a
        col[m] = j
        val[m] = -a
        m += 1 if entry & unknown[j] else 0
        if velocity is not None:
            du = velocity[j, 0] - velocity[i, 0]
            dv = velocity[j, 1] - velocity[i, 1]
            pair = re / (r2 * r) * (du * dx + dv * dy)
            rate -= pair if entry else 0.0
    if missing and n < missing_n0:
        d += coef * (missing_n0 - n)
    return d, m - start[i], rate


@numba.njit(inline="always")
def weighted_mean_at(i, position, values, fallback, kind, skip, start, index, re, out):
    """``out[i]``: the mean of ``values`` over the fluid neighbours j of i with ``skip[j]``
    false, weighted by the kernel of eq. (2) (radius ``re``); ``fallback[i]`` without any."""
    xi = position[i, 0]
    yi = position[i, 1]
    re2 = re * re
    su = 0.0
    sv = 0.0
    wsum = 0.0
    for k in range(start[i], start[i + 1]):
        # branch-free, from the squared distance (np.hypot, a library call, and the branches
        # took 0.23 ms per step for the band of the 5 mm violent state, issue 38)
        j = index[k]
        dx = position[j, 0] - xi
        dy = position[j, 1] - yi
        w = weight_r2(dx * dx + dy * dy, re, re2, (kind[j] == FLUID) & (not skip[j]))
        su += w * values[j, 0]
        sv += w * values[j, 1]
        wsum += w
    if wsum > 0.0:
        out[i, 0] = su / wsum
        out[i, 1] = sv / wsum
    else:
        out[i, 0] = fallback[i, 0]
        out[i, 1] = fallback[i, 1]


# -- whole-array kernels -----------------------------------------------------------------------
@numba.njit(cache=True)
def _kinds_taking_part(participates):
    """A kind array in which the ``participates`` particles are :data:`NON_DUMMY`, the others
    dummy: what the per-particle operators select by."""
    kind = np.empty(participates.shape[0], np.int8)
    for j in range(participates.shape[0]):
        kind[j] = FLUID if participates[j] else DUMMY
    return kind


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def number_density(position, rows, start, index, re, out):
    """Particle number density, eq. (5), at the ``rows`` (:func:`number_density_at`)."""
    re2 = re * re
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i] = 0.0
            continue
        out[i] = number_density_at(i, position, start, index, re, re2)


@numba.njit(parallel=True, cache=True)
def gradient(
    position, value, participates, rows, start, index, re, n0, local, out, symmetric=False
):
    """Gradient model, eq. (1), ``out[i] = (d / N_i) sum_j w (phi_j - phi_i) r_ij / |r_ij|^2``.

    ``N_i`` is ``n0`` (Koshizuka & Oka 1996) or, with ``local``, ``sum_j w(r_ij)`` as printed in
    Sueyoshi et al.'s eq. (1) (:func:`gradient_at`, as in the pressure gradient of
    :func:`solver.mps.correct`).  Exact for a linear field in the interior of a regular lattice.
    With ``symmetric``, the pairwise-antisymmetric form of the stabilised method instead
    (:func:`symmetric_gradient_at`, normalised by ``n0``; ``local`` is ignored).
    """
    kind = _kinds_taking_part(participates)
    re2 = re * re
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        if symmetric:
            gx, gy = symmetric_gradient_at(
                i, position, value, kind, NON_DUMMY, start, index, re, re2, n0
            )
        else:
            gx, gy = gradient_at(
                i, position, value, kind, NON_DUMMY, start, index, re, re2, n0, local, False
            )
        out[i, 0] = gx
        out[i, 1] = gy


@numba.njit(parallel=True, cache=True)
def laplacian(position, value, participates, rows, start, index, re, n0, lam, out):
    """Laplacian model, eq. (3): ``out[i] = 2d / (lambda n0) sum_j w(r_ij) (phi_j - phi_i)``.

    Eq. (3) prints ``2d / lambda``; the ``1 / n0`` of Koshizuka & Oka (1996) is needed for the
    model to be consistent (``lambda`` is a weighted mean of ``r^2``, ``n0`` the sum of weights).
    The sum is :func:`laplacian_sum_at`, that of the viscous terms of eqs. (4) and (8).
    """
    kind = _kinds_taking_part(participates)
    coef = 2.0 * DIM / (lam * n0)
    re2 = re * re
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i] = 0.0
            continue
        out[i] = coef * laplacian_sum_at(i, position, value, kind, NON_DUMMY, start, index, re, re2)


@numba.njit(parallel=True, cache=True)
def divergence(position, velocity, participates, rows, start, index, re, out):
    """Divergence model, eq. (9): ``(d / sum_j w) sum_j w (u_j - u_i) . r_ij / |r_ij|^2``.

    Normalised by the local sum of weights, as printed in eq. (9) (:func:`divergence_at`, as in
    :func:`solver.subflow.pressure_system`).  Exact for a linear velocity field in the interior
    of a regular lattice.
    """
    kind = _kinds_taking_part(participates)
    re2 = re * re
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i] = 0.0
            continue
        out[i] = divergence_at(
            i, position, velocity, kind, NON_DUMMY, start, index, re, re2, 0.0, True, False
        )


@numba.njit(parallel=True, cache=True)
def number_density_rate(position, velocity, participates, rows, start, index, re, out):
    """``Dn_i/Dt`` of the higher-order source (:func:`number_density_rate_at`) at the ``rows``."""
    kind = _kinds_taking_part(participates)
    re2 = re * re
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i] = 0.0
            continue
        out[i] = number_density_rate_at(
            i, position, velocity, kind, NON_DUMMY, start, index, re, re2
        )
