"""Pressure Poisson equation: assembly in CSR form and a Jacobi-preconditioned CG solve.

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
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY
from solver.operators import weight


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
            w = weight(np.hypot(position[j, 0] - xi, position[j, 1] - yi), re)
            if w == 0.0:
                continue
            a = coef * w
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


@numba.njit(parallel=True, cache=True)
def _matvec(diag, start, row_len, col, val, x, out):
    for i in prange(diag.shape[0]):
        s = diag[i] * x[i]
        for k in range(start[i], start[i] + row_len[i]):
            s += val[k] * x[col[k]]
        out[i] = s


@numba.njit(parallel=True, cache=True)
def pcg_jacobi(diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work):
    """Jacobi-preconditioned conjugate gradients, warm-started from ``x`` (solved in place).

    Stops when ``||rhs - A x|| <= tolerance * ||rhs||``.  ``work`` is a (3, N) scratch array.
    Returns ``(iterations, relative residual)``.
    """
    n = diag.shape[0]
    r = work[0]
    z = work[1]
    p = work[2]
    for i in prange(n):
        if not unknown[i]:
            x[i] = 0.0
    bnorm2 = 0.0
    for i in prange(n):
        bnorm2 += rhs[i] * rhs[i]
    if bnorm2 == 0.0:
        for i in prange(n):
            x[i] = 0.0
        return 0, 0.0
    bnorm = np.sqrt(bnorm2)
    _matvec(diag, start, row_len, col, val, x, r)
    rz = 0.0
    rnorm2 = 0.0
    for i in prange(n):
        ri = rhs[i] - r[i]
        r[i] = ri
        zi = ri / diag[i]
        z[i] = zi
        p[i] = zi
        rz += ri * zi
        rnorm2 += ri * ri
    if np.sqrt(rnorm2) <= tolerance * bnorm:
        return 0, np.sqrt(rnorm2) / bnorm
    q = z  # z is recomputed from r after q is used, so it can hold A p meanwhile
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        _matvec(diag, start, row_len, col, val, p, q)
        pq = 0.0
        for i in prange(n):
            pq += p[i] * q[i]
        if pq <= 0.0:
            break
        alpha = rz / pq
        rnorm2 = 0.0
        for i in prange(n):
            x[i] += alpha * p[i]
            ri = r[i] - alpha * q[i]
            r[i] = ri
            rnorm2 += ri * ri
        if np.sqrt(rnorm2) <= tolerance * bnorm:
            break
        rz_new = 0.0
        for i in prange(n):
            zi = r[i] / diag[i]
            z[i] = zi
            rz_new += r[i] * zi
        beta = rz_new / rz
        rz = rz_new
        for i in prange(n):
            p[i] = z[i] + beta * p[i]
    return iterations, np.sqrt(rnorm2) / bnorm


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

    The object keeps references to the CSR arrays passed to :meth:`setup`, so the MPS solve
    (eq. 6) and the sub-flow solve (eq. 10) of the same step share one matrix and one set-up.
    """

    name = "jacobi_cg"

    def __init__(self, n):
        self.work = np.zeros((3, n))

    def setup(self, diag, start, row_len, col, val, unknown):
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


SOLVERS = {JacobiCG.name: JacobiCG}


def make_solver(name, n):
    """The pressure solver called ``name`` for systems of ``n`` rows."""
    return SOLVERS[name](n)
