"""Pressure Poisson equation: assembly in CSR form and its CG solvers.

The Poisson equations of the MPS step (eq. 6) and of the sub-flow field (eq. 10) share this
module.  With the Laplacian model eq. (3), ``coef = 2d / (lambda n0)``, a row of the system reads

    coef * sum_j w_ij (P_i - P_j) + (rho * compressibility / dt^2) * P_i = rhs_i

for every *unknown* particle ``i`` (fluid or wall, not on the free surface).  Dummy particles take
no part (they are neither unknowns nor Dirichlet neighbours: a zero normal gradient across the
dummy layers).  Free-surface particles are Dirichlet, ``P = 0``: they add to the diagonal of their
unknown neighbours but are not unknowns.  Non-unknown rows are kept as identity rows with a zero
right-hand side, so the system has one row per particle and warm starts need no index map.

Singularity: a group of unknowns with no Dirichlet neighbour (for example a closed pocket of fluid
with no free surface) makes a singular block when the compressibility term is zero.  The
compressibility term (default 0.45e-9 1/Pa, the Koshizuka-lab sample code; water is 4.6e-10 1/Pa)
makes every row strictly diagonally dominant and removes the problem; when it is switched off,
:func:`pin_isolated_groups` finds such groups (union-find over the matrix graph) and makes the first
particle of each a Dirichlet particle, which fixes the free additive constant of its pressure.

Solvers (``pressure_solver.method``, :data:`SOLVERS`), chosen by measurement: ``deflated_cg``
(default) deflates Jacobi-PCG by an aggregation coarse space built from the matrix at every
set-up: at l0 = 2 mm the dam break needs 16 iterations per step instead of about 170 at
tolerance 1e-8, and the set-up costs about as much as five matrix products.  ``jacobi_cg`` is
plain Jacobi-PCG; ``sgs_cg`` (symmetric Gauss-Seidel preconditioner), ``amg_cg`` (pyamg
smoothed aggregation) and ``direct`` (SuperLU) are the alternatives ``python -m solver bench
--solvers`` measures against them (at a 2.5 mm dam-break impact, per step: deflated 19.7 ms,
Jacobi 46.8, AMG 110, SGS 122, direct 356).  The CG solvers warm-start from the previous
pressure; all keep identity rows identity, serve any number of right-hand sides per set-up and
report the true relative residual ``||b - A x|| / ||b||`` recomputed from the caller's matrix.
A CG iteration is two parallel passes (the update of ``x, r, z``, then the new direction
``p`` with ``A p = A z + beta A p_old`` in the same pass as the matrix product), which keeps the
number of thread synchronisations low on a shared 2-core machine.
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY
from solver.operators import SUM_FASTMATH


@numba.njit(parallel=True, cache=True)
def free_surface(kind, number_density, n0, beta, out_unknown):
    """Free-surface detection: Dirichlet where ``n_i < beta n0`` (Koshizuka & Oka 1996).

    ``out_unknown[i]`` is True for fluid and wall particles in the bulk (unknowns of the system).
    Returns the number of free-surface (Dirichlet) particles among fluid and wall particles.
    """
    count = 0
    for i in prange(kind.shape[0]):
        if kind[i] == DUMMY:
            out_unknown[i] = False
        elif number_density[i] < beta * n0:
            out_unknown[i] = False
            count += 1
        else:
            out_unknown[i] = True
    return count


@numba.njit(parallel=True, cache=True)
def assemble_poisson(
    position, kind, unknown, start, index, re, coef, diagonal_shift, diag, row_len, col, val
):
    """CSR rows of ``-laplacian(P) + shift * P`` (eq. 3) for the unknowns; identity elsewhere.

    ``col``/``val`` have the capacity of the neighbour list: row ``i`` uses the slots
    ``start[i] .. start[i] + row_len[i]``.
    """
    re2 = re * re
    for i in prange(position.shape[0]):
        row_len[i] = 0
        if not unknown[i]:
            diag[i] = 1.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        d = diagonal_shift
        m = start[i]
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            if r2 >= re2 or r2 <= 0.0:  # weight(r, re) == 0
                continue
            a = coef * (re / np.sqrt(r2) - 1.0)
            d += a
            if unknown[j]:
                col[m] = j
                val[m] = -a
                m += 1
        diag[i] = d
        row_len[i] = m - start[i]


@numba.njit(cache=True)
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True)
def pin_isolated_groups(unknown, diag, start, row_len, col, val):
    """Make one particle Dirichlet in every group of unknowns without a Dirichlet neighbour.

    A row touches a Dirichlet particle exactly when its diagonal exceeds the sum of its
    off-diagonal magnitudes.  Returns the number of groups pinned (0 when none were singular).
    """
    n = unknown.shape[0]
    parent = np.arange(n)
    for i in range(n):
        if not unknown[i]:
            continue
        for k in range(start[i], start[i] + row_len[i]):
            a = _find(parent, i)
            b = _find(parent, col[k])
            if a != b:
                parent[max(a, b)] = min(a, b)
    anchored = np.zeros(n, np.bool_)
    for i in range(n):
        if not unknown[i]:
            continue
        off = 0.0
        for k in range(start[i], start[i] + row_len[i]):
            off -= val[k]
        if diag[i] > off * (1.0 + 1e-12):
            anchored[_find(parent, i)] = True
    pinned = 0
    for i in range(n):
        if unknown[i] and _find(parent, i) == i and not anchored[i]:
            # i is the lowest index of its group: it becomes the group's pressure reference
            unknown[i] = False
            pinned += 1
    return pinned


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def _residual(diag, start, row_len, col, val, rhs, x, out):
    """``out = rhs - A x``; returns ``||out||^2``."""
    rr = 0.0
    for i in prange(diag.shape[0]):
        s = diag[i] * x[i]
        for k in range(start[i], start[i] + row_len[i]):
            s += val[k] * x[col[k]]
        ri = rhs[i] - s
        out[i] = ri
        rr += ri * ri
    return rr


@numba.njit(parallel=True, cache=True)
def _prepare(rhs, unknown, x):
    """Zero ``x`` off the unknowns; returns ``||rhs||^2``."""
    bb = 0.0
    for i in prange(rhs.shape[0]):
        if not unknown[i]:
            x[i] = 0.0
        bb += rhs[i] * rhs[i]
    return bb


@numba.njit(parallel=True, cache=True)
def _jacobi(diag, r, z):
    """``z = D^-1 r``; returns ``r . z``."""
    rz = 0.0
    for i in prange(r.shape[0]):
        zi = r[i] / diag[i]
        z[i] = zi
        rz += r[i] * zi
    return rz


@numba.njit(parallel=True, cache=True)
def _cg_update(diag, alpha, p, w, x, r, z):
    """``x += alpha p``, ``r -= alpha w``, ``z = D^-1 r``; returns ``(||r||^2, r . z)``."""
    rr = 0.0
    rz = 0.0
    for i in prange(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * w[i]
        r[i] = ri
        zi = ri / diag[i]
        z[i] = zi
        rr += ri * ri
        rz += ri * zi
    return rr, rz


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def _cg_direction(diag, start, row_len, col, val, beta, z, p, w):
    """``p = z + beta p`` and ``w = A p`` as ``A z + beta w`` (one pass); returns ``p . w``.

    ``beta == 0`` starts afresh (``p = z``, ``w = A z``) whatever ``p`` and ``w`` hold.
    """
    pw = 0.0
    for i in prange(diag.shape[0]):
        q = diag[i] * z[i]
        for k in range(start[i], start[i] + row_len[i]):
            q += val[k] * z[col[k]]
        if beta == 0.0:
            wi = q
            pi = z[i]
        else:
            wi = q + beta * w[i]
            pi = z[i] + beta * p[i]
        w[i] = wi
        p[i] = pi
        pw += pi * wi
    return pw


@numba.njit(cache=True)
def _sgs_apply(diag, start, row_len, col, val, r, y, z):
    """``z = M^-1 r`` for symmetric Gauss-Seidel, ``M = (D + L) D^-1 (D + U)``; returns ``r . z``.

    A forward sweep ``(D + L) y = r`` and a backward sweep ``(D + U) z = D y`` in particle
    (cell) order; both are sequential, so this preconditioner runs on one thread.
    """
    n = diag.shape[0]
    for i in range(n):
        s = r[i]
        for k in range(start[i], start[i] + row_len[i]):
            j = col[k]
            if j < i:
                s -= val[k] * y[j]
        y[i] = s / diag[i]
    rz = 0.0
    for i in range(n - 1, -1, -1):
        s = diag[i] * y[i]
        for k in range(start[i], start[i] + row_len[i]):
            j = col[k]
            if j > i:
                s -= val[k] * z[j]
        z[i] = s / diag[i]
        rz += r[i] * z[i]
    return rz


@numba.njit(parallel=True, cache=True)
def _xr_update(alpha, p, w, x, r):
    """``x += alpha p``, ``r -= alpha w``; returns ``||r||^2``."""
    rr = 0.0
    for i in prange(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * w[i]
        r[i] = ri
        rr += ri * ri
    return rr


@numba.njit(cache=True)
def _pcg(diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work, sgs):
    """Preconditioned CG, warm-started from ``x`` (solved in place): Jacobi, or symmetric
    Gauss-Seidel (:func:`_sgs_apply`) when ``sgs`` is true (``work`` then has 5 rows).

    Stops when ``||rhs - A x|| <= tolerance * ||rhs||``.  Returns ``(iterations, relative
    residual)``; the residual is recomputed from ``x`` at the end (and the iteration restarts
    from it in the rare case that the recursive residual drifted).  A Jacobi iteration is two
    parallel passes: ``x, r, z`` and then ``p, w = A p``, with ``A p = A z + beta A p_old`` so
    that the matrix product needs no separate pass.
    """
    r = work[0]
    p = work[1]
    w = work[2]
    z = work[3] if work.shape[0] > 3 else np.empty_like(r)
    y = work[4] if sgs else z
    bnorm2 = _prepare(rhs, unknown, x)
    if bnorm2 == 0.0:
        x[:] = 0.0
        return 0, 0.0
    target = tolerance * tolerance * bnorm2
    iterations = 0
    rr = _residual(diag, start, row_len, col, val, rhs, x, r)
    while rr > target and iterations < max_iterations:
        if sgs:
            rz = _sgs_apply(diag, start, row_len, col, val, r, y, z)
        else:
            rz = _jacobi(diag, r, z)
        pw = _cg_direction(diag, start, row_len, col, val, 0.0, z, p, w)
        while iterations < max_iterations and pw > 0.0:
            iterations += 1
            if sgs:
                rr = _xr_update(rz / pw, p, w, x, r)
                if rr <= target:
                    break
                rz_new = _sgs_apply(diag, start, row_len, col, val, r, y, z)
            else:
                rr, rz_new = _cg_update(diag, rz / pw, p, w, x, r, z)
                if rr <= target:
                    break
            pw = _cg_direction(diag, start, row_len, col, val, rz_new / rz, z, p, w)
            rz = rz_new
        rr = _residual(diag, start, row_len, col, val, rhs, x, r)
        if not pw > 0.0:
            break
    return iterations, np.sqrt(rr / bnorm2)


@numba.njit(cache=True)
def pcg_jacobi(diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work):
    """Jacobi-preconditioned conjugate gradients (:func:`_pcg`); ``work`` is (3, N) or (4, N)."""
    return _pcg(
        diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work, False
    )


# -- deflation: aggregation coarse space -------------------------------------------------------


@numba.njit(parallel=True, cache=True)
def _attach(start, row_len, col, val, unknown, seed, agg):
    """Pass 2 of :func:`aggregate`; returns the number of unknowns with no seeded neighbour."""
    orphans = 0
    for i in prange(row_len.shape[0]):
        if not unknown[i] or seed[i] or row_len[i] == 0:
            continue
        best = -1
        strongest = 0.0
        for k in range(start[i], start[i] + row_len[i]):
            j = col[k]
            if seed[j] and -val[k] > strongest:
                strongest = -val[k]
                best = agg[j]
        agg[i] = best
        if best < 0:
            orphans += 1
    return orphans


@numba.njit(cache=True)
def aggregate(start, row_len, col, val, unknown, theta, agg, seed):
    """Greedy aggregation of the unknowns (Vanek, Mandel & Brezina 1996), returns their number.

    ``j`` is a strong neighbour of ``i`` when ``|a_ij| >= theta max_k |a_ik|``.  Pass 1: an unknown
    whose strong neighbours are all free becomes a seed and takes them into its aggregate.  Pass
    2: every other unknown joins the pass-1 aggregate it is most strongly connected to.  Unknowns
    without off-diagonal entries (and non-unknowns) stay out (``agg = -1``): for them the Jacobi
    step is exact.  ``seed`` (boolean, length N) marks the pass-1 members on return.
    """
    n = unknown.shape[0]
    agg[:] = -1
    seed[:] = False
    na = 0
    for i in range(n):
        if not unknown[i] or agg[i] >= 0 or row_len[i] == 0:
            continue
        s = start[i]
        e = s + row_len[i]
        amax = 0.0
        for k in range(s, e):
            amax = max(amax, -val[k])
        t = theta * amax
        free = True
        for k in range(s, e):
            if -val[k] >= t and agg[col[k]] >= 0:
                free = False
                break
        if not free:
            continue
        agg[i] = na
        seed[i] = True
        for k in range(s, e):
            if -val[k] >= t:
                agg[col[k]] = na
                seed[col[k]] = True
        na += 1
    if _attach(start, row_len, col, val, unknown, seed, agg) > 0:
        for i in range(n):  # no pass-1 neighbour (not expected): an aggregate of its own
            if unknown[i] and row_len[i] > 0 and agg[i] < 0:
                agg[i] = na
                na += 1
    return na


@numba.njit(cache=True)
def _members_unknown(agg, unknown):
    """Whether every particle in an aggregate (``agg >= 0``) is an unknown."""
    for i in range(agg.shape[0]):
        if agg[i] >= 0 and not unknown[i]:
            return False
    return True


@numba.njit(parallel=True, cache=True)
def _copy_rows(start, row_len, col, val, ext_start, ext_col, ext_val):
    """Copy the ``A`` entries of every row to ``ext_start[i]`` of the solver's own arrays."""
    for i in prange(row_len.shape[0]):
        s = start[i]
        out = ext_start[i]
        for q in range(row_len[i]):
            ext_col[out + q] = col[s + q]
            ext_val[out + q] = val[s + q]


@numba.njit(inline="always")
def _az_row(i, diag, start, row_len, col, val, agg, mk, base, end, ext_col, ext_val):
    """Row ``i`` of ``A Z`` at ``ext_col/ext_val[base:]`` (column ``n + c`` for aggregate
    ``c``): ``sum_{j in aggregate c} a_ij`` for each aggregate the row touches, the diagonal
    included.  Returns the number of entries, or -1 if they would pass ``end``.  ``mk[c]`` is
    the slot of aggregate ``c`` during the row (-1 before and after)."""
    n = diag.shape[0]
    m = 0
    fits = True
    if agg[i] >= 0:
        if base < end:
            ext_col[base] = n + agg[i]
            ext_val[base] = diag[i]
            mk[agg[i]] = base
            m = 1
        else:
            fits = False
    for k in range(start[i], start[i] + row_len[i]):
        if not fits:
            break
        c = agg[col[k]]
        if c < 0:
            continue
        q = mk[c]
        if q >= 0:
            ext_val[q] += val[k]
        elif base + m < end:
            q = base + m
            mk[c] = q
            ext_col[q] = n + c
            ext_val[q] = val[k]
            m += 1
        else:
            fits = False
    for q in range(base, base + m):
        mk[ext_col[q] - n] = -1
    return m if fits else -1


@numba.njit(parallel=True, cache=True)
def _coarse_rows(
    diag, start, row_len, col, val, agg, marker, ext_start, ext_end, ext_col, ext_val, az_len
):
    """Rows of ``A Z`` (:func:`_az_row`) right after the ``A`` entries of each extended row,
    so that one pass over ``ext_start[i] .. + row_len[i] + az_len[i]`` applies ``A z - A Z y``
    to ``[z; -y]``.  A row whose entries would pass ``ext_end[i]`` gets ``az_len[i] = -1``;
    returns the number of such rows.  ``marker`` is a (threads, n_aggregates) scratch of -1."""
    short = 0
    for i in prange(diag.shape[0]):
        mk = marker[numba.get_thread_id()]
        base = ext_start[i] + row_len[i]
        m = _az_row(i, diag, start, row_len, col, val, agg, mk, base, ext_end[i], ext_col, ext_val)
        az_len[i] = m
        if m < 0:
            short += 1
    return short


@numba.njit(cache=True)
def _overflow_rows(diag, start, row_len, col, val, agg, marker, az_len, row_start):
    """Move the rows that :func:`_coarse_rows` left short (``az_len < 0``) to the spare tail
    of the caller's arrays (after ``start[n]``), ``A`` entries then ``A Z``, and point
    ``row_start`` at them (it holds ``start`` for the other rows).  Returns False if the tail is
    too small."""
    n = diag.shape[0]
    cursor = start[n]
    end = col.shape[0]
    mk = marker[0]
    for i in range(n):
        row_start[i] = start[i]
    for i in range(n):
        if az_len[i] >= 0:
            continue
        if cursor + row_len[i] > end:
            return False
        for q in range(row_len[i]):
            col[cursor + q] = col[start[i] + q]
            val[cursor + q] = val[start[i] + q]
        m = _az_row(i, diag, start, row_len, col, val, agg, mk, cursor + row_len[i], end, col, val)
        if m < 0:
            return False
        row_start[i] = cursor
        az_len[i] = m
        cursor += row_len[i] + m
    return True


@numba.njit(cache=True)
def _coarse_envelope(agg, ext_start, row_len, az_len, ext_col, first, env_ptr):
    """Envelope of ``E = Z^T A Z``: ``first[I]``, the lowest aggregate coupled to aggregate
    ``I``, and ``env_ptr`` (row ``I`` of the factor at ``env[env_ptr[I] : env_ptr[I + 1]]``);
    returns the envelope size.  Aggregates are numbered in particle order, so ``E`` is banded."""
    n = agg.shape[0]
    na = first.shape[0]
    for c in range(na):
        first[c] = c
    for i in range(n):
        big = agg[i]
        if big < 0:
            continue
        for q in range(ext_start[i] + row_len[i], ext_start[i] + row_len[i] + az_len[i]):
            first[big] = min(first[big], ext_col[q] - n)
    env_ptr[0] = 0
    for c in range(na):
        env_ptr[c + 1] = env_ptr[c] + c - first[c] + 1
    return env_ptr[na]


@numba.njit(cache=True)
def _coarse_matrix(
    agg,
    ext_start,
    row_len,
    az_len,
    ext_col,
    ext_val,
    first,
    env_ptr,
    env,
    azt_ptr,
    azt_row,
    azt_val,
):
    """``(A Z)^T`` by coarse rows and the Cholesky factor of ``E = Z^T A Z`` in the envelope
    of :func:`_coarse_envelope`; returns False if ``E`` is not numerically positive definite."""
    n = agg.shape[0]
    na = first.shape[0]
    azt_ptr[:] = 0
    for i in range(n):
        for q in range(ext_start[i] + row_len[i], ext_start[i] + row_len[i] + az_len[i]):
            azt_ptr[ext_col[q] - n + 1] += 1
    for c in range(na):
        azt_ptr[c + 1] += azt_ptr[c]
    env[:] = 0.0
    for i in range(n):
        big = agg[i]
        base = env_ptr[big] - first[big] if big >= 0 else 0
        for q in range(ext_start[i] + row_len[i], ext_start[i] + row_len[i] + az_len[i]):
            c = ext_col[q] - n
            v = ext_val[q]
            slot = azt_ptr[c]  # the cursor of coarse row c; shifted back below
            azt_row[slot] = i
            azt_val[slot] = v
            azt_ptr[c] = slot + 1
            if 0 <= big and c <= big:
                env[base + c] += v
    for c in range(na, 0, -1):
        azt_ptr[c] = azt_ptr[c - 1]
    azt_ptr[0] = 0
    # envelope Cholesky, row by row: fill-in stays inside the envelope
    for big in range(na):
        fi = first[big]
        bi = env_ptr[big] - fi
        for c in range(fi, big):
            fc = first[c]
            bc = env_ptr[c] - fc
            s = env[bi + c]
            for k in range(max(fi, fc), c):
                s -= env[bi + k] * env[bc + k]
            env[bi + c] = s / env[bc + c]
        s = env[bi + big]
        for k in range(fi, big):
            s -= env[bi + k] * env[bi + k]
        if not s > 0.0:
            return False
        env[bi + big] = np.sqrt(s)
    return True


@numba.njit(cache=True)
def _coarse_solve(first, env_ptr, env, g):
    """Solve ``E y = g`` in place with the envelope Cholesky factor of ``E``."""
    na = g.shape[0]
    for big in range(na):
        fi = first[big]
        bi = env_ptr[big] - fi
        s = g[big]
        for k in range(fi, big):
            s -= env[bi + k] * g[k]
        g[big] = s / env[bi + big]
    for big in range(na - 1, -1, -1):
        fi = first[big]
        bi = env_ptr[big] - fi
        y = g[big] / env[bi + big]
        g[big] = y
        for k in range(fi, big):
            g[k] -= env[bi + k] * y


@numba.njit(parallel=True, cache=True)
def _restrict(azt_ptr, azt_row, azt_val, z, g):
    """``g = (A Z)^T z``, by coarse rows (each sum in the same order on any thread count)."""
    for c in prange(g.shape[0]):
        s = 0.0
        for q in range(azt_ptr[c], azt_ptr[c + 1]):
            s += azt_val[q] * z[azt_row[q]]
        g[c] = s


@numba.njit(parallel=True, cache=True)
def _project_start(agg, ext_start, row_len, az_len, ext_col, ext_val, y, x, r):
    """``x += Z y``, ``r -= A Z y``; returns ``||r||^2``."""
    n = x.shape[0]
    rr = 0.0
    for i in prange(n):
        if agg[i] >= 0:
            x[i] += y[agg[i]]
        s = r[i]
        for q in range(ext_start[i] + row_len[i], ext_start[i] + row_len[i] + az_len[i]):
            s -= ext_val[q] * y[ext_col[q] - n]
        r[i] = s
        rr += s * s
    return rr


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def _deflated_direction(diag, agg, ext_start, row_len, az_len, ext_col, ext_val, beta, v, p, w):
    """``p = z - Z y + beta p`` and ``w = A p = A z - A Z y + beta w``; returns ``p . w``.

    ``v = [z; -y]`` with ``y = E^-1 (A Z)^T z``, which makes ``p`` A-orthogonal to the aggregate
    space; one pass over each extended row ``[A | A Z]``.  ``beta == 0`` starts afresh.
    """
    n = diag.shape[0]
    pw = 0.0
    for i in prange(n):
        zi = v[i]
        q = diag[i] * zi
        for k in range(ext_start[i], ext_start[i] + row_len[i] + az_len[i]):
            q += ext_val[k] * v[ext_col[k]]
        if agg[i] >= 0:
            zi += v[n + agg[i]]
        if beta == 0.0:
            wi = q
            pi = zi
        else:
            wi = q + beta * w[i]
            pi = zi + beta * p[i]
        w[i] = wi
        p[i] = pi
        pw += pi * wi
    return pw


@numba.njit(cache=True)
def _coarse_step(azt_ptr, azt_row, azt_val, first, env_ptr, env, v, g):
    """``v[n:] = -E^-1 (A Z)^T z`` for ``z = v[:n]``."""
    n = v.shape[0] - g.shape[0]
    _restrict(azt_ptr, azt_row, azt_val, v, g)
    _coarse_solve(first, env_ptr, env, g)
    for c in range(g.shape[0]):
        v[n + c] = -g[c]


@numba.njit(cache=True)
def pcg_deflated(
    diag,
    start,
    row_len,
    col,
    val,
    rhs,
    unknown,
    x,
    tolerance,
    max_iterations,
    agg,
    ext_start,
    az_len,
    ext_col,
    ext_val,
    azt_ptr,
    azt_row,
    azt_val,
    first,
    env_ptr,
    env,
    work,
    v,
    g,
):
    """Deflated Jacobi-PCG (Saad, Yeung, Erhel & Guyomarc'h 2000) on the aggregate space ``Z``.

    The start is projected so that ``Z^T r = 0``; every search direction is made A-orthogonal to
    ``Z`` (``p = z - Z E^-1 (A Z)^T z``, ``E = Z^T A Z`` by its Cholesky factor), so CG only
    sees the spectrum left after the smooth (aggregate-wise constant) error is removed.  ``x``
    is warm-started and solved in place; ``work`` is (3, N), ``v`` has N + n_aggregates entries
    and ``g`` n_aggregates.  Stops on ``||rhs - A x|| <= tolerance ||rhs||``, the residual
    recomputed at the end from the caller's matrix.  Two parallel passes per iteration, as in
    :func:`pcg_jacobi`.
    """
    r = work[0]
    p = work[1]
    w = work[2]
    n = x.shape[0]
    z = v[:n]
    bnorm2 = _prepare(rhs, unknown, x)
    if bnorm2 == 0.0:
        x[:] = 0.0
        return 0, 0.0
    target = tolerance * tolerance * bnorm2
    iterations = 0
    rr = _residual(diag, start, row_len, col, val, rhs, x, r)
    while rr > target and iterations < max_iterations:
        # x += Z E^-1 Z^T r, r -= A Z E^-1 Z^T r: now Z^T r = 0
        g[:] = 0.0
        for i in range(n):
            if agg[i] >= 0:
                g[agg[i]] += r[i]
        _coarse_solve(first, env_ptr, env, g)
        rr = _project_start(agg, ext_start, row_len, az_len, ext_col, ext_val, g, x, r)
        if rr <= target:
            break
        rz = _jacobi(diag, r, z)
        _coarse_step(azt_ptr, azt_row, azt_val, first, env_ptr, env, v, g)
        pw = _deflated_direction(
            diag, agg, ext_start, row_len, az_len, ext_col, ext_val, 0.0, v, p, w
        )
        while iterations < max_iterations and pw > 0.0:
            iterations += 1
            rr, rz_new = _cg_update(diag, rz / pw, p, w, x, r, z)
            if rr <= target:
                break
            _coarse_step(azt_ptr, azt_row, azt_val, first, env_ptr, env, v, g)
            pw = _deflated_direction(
                diag, agg, ext_start, row_len, az_len, ext_col, ext_val, rz_new / rz, v, p, w
            )
            rz = rz_new
        rr = _residual(diag, start, row_len, col, val, rhs, x, r)
        if not pw > 0.0:
            break
    return iterations, np.sqrt(rr / bnorm2)


@numba.njit(parallel=True, cache=True)
def mps_source(number_density, unknown, n0, density, dt, relaxation, out):
    """Right-hand side of eq. (6): ``relaxation * rho / dt^2 * (n* - n0) / n0`` on the unknowns.

    Written for ``-laplacian(P)``, so the sign of eq. (6) flips.  The relaxation coefficient
    (default 0.2, Koshizuka-lab sample code) damps the response to number-density errors.
    """
    c = relaxation * density / (dt * dt * n0)
    for i in prange(number_density.shape[0]):
        out[i] = c * (number_density[i] - n0) if unknown[i] else 0.0


class JacobiCG:
    """Jacobi-preconditioned CG on the assembled system; set up once, solve any right-hand side.

    The object keeps references to the CSR arrays passed to :meth:`setup`; every set-up replaces
    the previous one, so the MPS solve (eq. 6) and then the sub-flow solve (eq. 10) of a step use
    one object and one set of work arrays in turn.
    """

    name = "jacobi_cg"

    def __init__(self, n):
        self.work = np.zeros((4, n))

    def setup(self, diag, start, row_len, col, val, unknown, keep_coarse_space=False):
        """Take the system; ``keep_coarse_space`` is for :class:`DeflatedCG` (ignored here)."""
        self.system = (diag, start, row_len, col, val)
        self.unknown = unknown

    def solve(self, rhs, x, tolerance, max_iterations):
        """Solve in place, warm-started from ``x``; returns (iterations, relative residual)."""
        diag, start, row_len, col, val = self.system
        return pcg_jacobi(
            diag,
            start,
            row_len,
            col,
            val,
            rhs,
            self.unknown,
            x,
            tolerance,
            max_iterations,
            self.work,
        )


class DeflatedCG(JacobiCG):
    """Jacobi-PCG deflated by an aggregation coarse space, rebuilt from the matrix at every set-up.

    :meth:`setup` groups the unknowns into aggregates of strongly coupled particles
    (:func:`aggregate`, threshold :attr:`theta`), forms ``A Z`` (a few entries per row), its
    transpose and the Cholesky factor of the small coarse matrix ``Z^T A Z``; every
    :meth:`solve` on the same matrix reuses them.  The coarse space removes the smooth error that
    Jacobi-PCG needs most of its iterations for.  Rows of non-unknown particles belong to no
    aggregate and stay identity rows.  If the coarse matrix is not numerically positive
    definite, :meth:`solve` falls back to Jacobi-PCG.

    Memory: the rows of ``A Z`` are written into the unused slots that follow each row's
    ``A`` entries in the caller's arrays (the neighbour list, and so each row's slot, holds the
    candidates within ``re_max + skin``, more than the matrix row keeps), so that ``[A | A Z]``
    is one contiguous pass per row and the matrix is never copied: 1.10 kB per particle for
    ``original`` at l0 = 2.5 mm instead of 2.89 kB with a gap-free copy.  A row without room
    (up to 120 of 8,374 at the 2.5 mm dam-break impact) moves, ``A`` and ``A Z``, to the spare
    tail of the caller's arrays after the neighbour list (``overflow_rows`` counts them); only
    if that tail is too small does :meth:`setup` copy all rows into arrays of its own, each
    with room for ``row_len + 1`` ``A Z`` entries, the most a row can need (``in_place``
    False).  The caller's entries up to ``row_len`` are never changed.
    """

    name = "deflated_cg"
    #: strong coupling: ``|a_ij| >= theta max_k |a_ik|``; with the Laplacian radius 4 l0 the
    #: nearest neighbour has w = 3, so 0.3 takes in the neighbours closer than about 2.1 l0
    theta = 0.3

    def __init__(self, n):
        super().__init__(n)
        self.agg = np.full(n, -1, np.int64)
        self.seed = np.zeros(n, np.bool_)
        self.az_len = np.zeros(n, np.int64)
        # extended rows [A | A Z]: in the caller's arrays, or in these if the caller's tail is
        # too small for the rows that lack room in place
        self.own_start = np.zeros(0, np.int64)  # allocated if ever needed
        self.row_start = np.zeros(0, np.int64)  # allocated if ever needed
        # diagnostics: rows moved to the tail at the last set-up, the most ever, and set-ups
        # that had to copy the whole matrix
        self.overflow_rows = 0
        self.most_overflow_rows = 0
        self.full_copies = 0
        self.own_col = np.zeros(0, np.int32)
        self.own_val = np.zeros(0)
        self.extended = None  # (row starts, columns, values), set by setup
        self.azt_ptr = np.zeros(1, np.int64)
        self.azt_row = np.zeros(0, np.int32)
        self.azt_val = np.zeros(0)
        self.first = np.zeros(0, np.int64)
        self.env_ptr = np.zeros(1, np.int64)
        self.env = np.zeros(0)
        self.marker = np.full((numba.config.NUMBA_NUM_THREADS, 0), -1)
        self.v = np.zeros(n)
        self.g = np.zeros(0)
        self.n_aggregates = 0
        self.deflate = False
        self.in_place = True

    def setup(self, diag, start, row_len, col, val, unknown, keep_coarse_space=False):
        """Set up for the system; ``keep_coarse_space`` keeps the aggregates of the previous
        set-up (any aggregation spans a valid deflation space: ``A Z`` and ``Z^T A Z`` are
        always formed from the new matrix) if each of their members is still an unknown.  The
        sub-flow solve of a step uses it with the aggregates of the MPS solve: its unknowns
        include those of eq. (6)."""
        super().setup(diag, start, row_len, col, val, unknown)
        n = diag.shape[0]
        if keep_coarse_space and self.extended is not None and _members_unknown(self.agg, unknown):
            na = self.n_aggregates
        else:
            na = aggregate(start, row_len, col, val, unknown, self.theta, self.agg, self.seed)
        if self.marker.shape[1] < na:
            size = int(na * 1.25) + 16
            self.marker = np.full((self.marker.shape[0], size), -1)
            self.azt_ptr = np.zeros(size + 1, np.int64)
            self.first = np.zeros(size, np.int64)
            self.env_ptr = np.zeros(size + 1, np.int64)
            self.v = np.zeros(n + size)
            self.g = np.zeros(size)
        az_len = self.az_len
        # A Z goes into the unused slots after each row's A entries (the neighbour list has
        # more candidates than the matrix row has entries), so the matrix is never copied; a
        # row without room moves to the spare tail of the caller's arrays, and only if that is
        # too small does the solver keep its own [A | A Z] rows
        self.extended = (start, col, val)
        short = _coarse_rows(
            diag,
            start,
            row_len,
            col,
            val,
            self.agg,
            self.marker,
            start,
            start[1:],
            col,
            val,
            az_len,
        )
        self.in_place = short == 0
        self.overflow_rows = short
        self.most_overflow_rows = max(self.most_overflow_rows, short)
        if short:  # the few rows without room move to the spare tail of the caller's arrays
            if self.row_start.shape[0] != n:
                self.row_start = np.zeros(n, np.int64)
            self.in_place = _overflow_rows(
                diag, start, row_len, col, val, self.agg, self.marker, az_len, self.row_start
            )
            self.extended = (self.row_start, col, val)
        if not self.in_place:
            self.full_copies += 1
            if self.own_start.shape[0] != n + 1:
                self.own_start = np.zeros(n + 1, np.int64)
            own_start = self.own_start
            # room for the most a row can need: one aggregate per entry and its own
            own_start[0] = 0
            np.cumsum(2 * row_len + 1, out=own_start[1:])
            entries = int(own_start[n])
            if self.own_col.shape[0] < entries:
                self.own_col = np.zeros(int(entries * 1.25) + 16, np.int32)
                self.own_val = np.zeros(self.own_col.shape[0])
            _copy_rows(start, row_len, col, val, own_start, self.own_col, self.own_val)
            self.extended = (own_start, self.own_col, self.own_val)
            _coarse_rows(
                diag,
                start,
                row_len,
                col,
                val,
                self.agg,
                self.marker,
                own_start,
                own_start[1:],
                self.own_col,
                self.own_val,
                az_len,
            )
        ext_start, ext_col, ext_val = self.extended
        entries = int(az_len.sum())
        if self.azt_row.shape[0] < entries:
            self.azt_row = np.zeros(int(entries * 1.25) + 16, np.int32)
            self.azt_val = np.zeros(self.azt_row.shape[0])
        first, env_ptr = self.first[:na], self.env_ptr[: na + 1]
        size = _coarse_envelope(self.agg, ext_start, row_len, az_len, ext_col, first, env_ptr)
        if self.env.shape[0] < size:
            self.env = np.zeros(int(size * 1.25) + 16)
        ok = _coarse_matrix(
            self.agg,
            ext_start,
            row_len,
            az_len,
            ext_col,
            ext_val,
            first,
            env_ptr,
            self.env[:size],
            self.azt_ptr[: na + 1],
            self.azt_row,
            self.azt_val,
        )
        self.deflate = ok and na > 0
        self.n_aggregates = na

    def solve(self, rhs, x, tolerance, max_iterations):
        """Solve in place, warm-started from ``x``; returns (iterations, relative residual)."""
        if not self.deflate:
            return super().solve(rhs, x, tolerance, max_iterations)
        diag, start, row_len, col, val = self.system
        n = diag.shape[0]
        na = self.n_aggregates
        return pcg_deflated(
            diag,
            start,
            row_len,
            col,
            val,
            rhs,
            self.unknown,
            x,
            tolerance,
            max_iterations,
            self.agg,
            self.extended[0],
            self.az_len,
            self.extended[1],
            self.extended[2],
            self.azt_ptr[: na + 1],
            self.azt_row,
            self.azt_val,
            self.first[:na],
            self.env_ptr[: na + 1],
            self.env,
            self.work[:3],
            self.v[: n + na],
            self.g[:na],
        )


# -- the comparison solvers (measured against the two above by ``python -m solver bench --solvers``)


@numba.njit(cache=True)
def pcg_sgs(diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work):
    """CG preconditioned by symmetric Gauss-Seidel (:func:`_pcg`); ``work`` is (5, N)."""
    return _pcg(
        diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work, True
    )


class SymmetricGaussSeidelCG(JacobiCG):
    """CG preconditioned by symmetric Gauss-Seidel sweeps in particle order (:func:`pcg_sgs`)."""

    name = "sgs_cg"

    def __init__(self, n):
        self.work = np.zeros((5, n))

    def solve(self, rhs, x, tolerance, max_iterations):
        """Solve in place, warm-started from ``x``; returns (iterations, relative residual)."""
        diag, start, row_len, col, val = self.system
        return pcg_sgs(
            diag, start, row_len, col, val, rhs, self.unknown, x, tolerance, max_iterations,
            self.work,
        )  # fmt: skip


@numba.njit(cache=True)
def compact_csr(diag, start, row_len, col, val, indptr, indices, data):
    """The system as a gap-free CSR matrix (diagonal first in each row); returns the entries."""
    m = 0
    for i in range(diag.shape[0]):
        indptr[i] = m
        indices[m] = i
        data[m] = diag[i]
        m += 1
        for k in range(start[i], start[i] + row_len[i]):
            indices[m] = col[k]
            data[m] = val[k]
            m += 1
    indptr[diag.shape[0]] = m
    return m


class _ScipyMatrix(JacobiCG):
    """Base of the solvers that work on a ``scipy.sparse`` copy of the system."""

    def setup(self, diag, start, row_len, col, val, unknown, keep_coarse_space=False):
        import scipy.sparse as sp

        super().setup(diag, start, row_len, col, val, unknown)
        n = diag.shape[0]
        size = int(start[n]) + n
        if getattr(self, "indices", np.zeros(0)).shape[0] < size:
            self.indptr = np.zeros(n + 1, np.int32)
            self.indices = np.zeros(size, np.int32)
            self.data = np.zeros(size)
        m = compact_csr(diag, start, row_len, col, val, self.indptr, self.indices, self.data)
        self.matrix = sp.csr_matrix(
            (self.data[:m].copy(), self.indices[:m].copy(), self.indptr.copy()), shape=(n, n)
        )
        self.matrix.sort_indices()

    def _finish(self, rhs, x, iterations):
        """``(iterations, true relative residual)`` recomputed from the caller's matrix."""
        diag, start, row_len, col, val = self.system
        bnorm2 = float(rhs @ rhs)
        rr = _residual(diag, start, row_len, col, val, rhs, x, self.work[0])
        return iterations, float(np.sqrt(rr / bnorm2))


class AmgCG(_ScipyMatrix):
    """CG preconditioned by a smoothed-aggregation AMG V-cycle (pyamg, Bell, Olson & Schroder).

    The hierarchy is reused for up to :attr:`rebuild_every` set-ups while the set of unknowns
    stays the same (the particles move little per step; CG on the current matrix stays exact,
    only the preconditioner is older) and rebuilt otherwise: a particle that changes between
    free surface (an identity row, diagonal 1) and unknown (diagonal about 1e4 at l0 = 10 mm)
    makes an older hierarchy useless (measured: 8 iterations with a fresh hierarchy, 530-660
    with one built two steps earlier, on the dam break at 10 mm).
    """

    name = "amg_cg"
    #: set-ups between hierarchy rebuilds (1 = rebuild every step)
    rebuild_every = 10

    def __init__(self, n):
        super().__init__(n)
        self.hierarchy = None
        self.setups = 0

    def setup(self, diag, start, row_len, col, val, unknown, keep_coarse_space=False):
        import pyamg

        super().setup(diag, start, row_len, col, val, unknown)
        if (
            self.hierarchy is None
            or self.setups >= self.rebuild_every
            or not np.array_equal(unknown, self.built_for)
        ):
            self.hierarchy = pyamg.smoothed_aggregation_solver(self.matrix, symmetry="symmetric")
            self.preconditioner = self.hierarchy.aspreconditioner(cycle="V")
            self.built_for = unknown.copy()
            self.setups = 0
        self.setups += 1

    def solve(self, rhs, x, tolerance, max_iterations):
        """Solve in place, warm-started from ``x``; returns (iterations, relative residual)."""
        import pyamg.krylov

        if _prepare(rhs, self.unknown, x) == 0.0:
            x[:] = 0.0
            return 0, 0.0
        residuals = []
        solution, _ = pyamg.krylov.cg(
            self.matrix,
            rhs,
            x0=x.copy(),
            tol=tolerance,
            maxiter=max_iterations,
            M=self.preconditioner,
            residuals=residuals,
        )
        x[:] = solution
        return self._finish(rhs, x, max(len(residuals) - 1, 0))


class DirectLU(_ScipyMatrix):
    """Sparse direct solve: SuperLU (scipy ``splu``, COLAMD ordering) factorised at every set-up."""

    name = "direct"

    def setup(self, diag, start, row_len, col, val, unknown, keep_coarse_space=False):
        import scipy.sparse.linalg as spla

        super().setup(diag, start, row_len, col, val, unknown)
        self.factor = spla.splu(self.matrix.tocsc())

    def solve(self, rhs, x, tolerance, max_iterations):
        """Solve in place (``x`` is overwritten; no iterations); returns (0, relative residual)."""
        if _prepare(rhs, self.unknown, x) == 0.0:
            x[:] = 0.0
            return 0, 0.0
        x[:] = self.factor.solve(rhs)
        return self._finish(rhs, x, 0)


SOLVERS = {
    solver.name: solver
    for solver in (JacobiCG, DeflatedCG, SymmetricGaussSeidelCG, AmgCG, DirectLU)
}


def make_solver(name, n):
    """The pressure solver called ``name`` for systems of ``n`` rows."""
    return SOLVERS[name](n)
