"""Jacobi-PCG deflated by an aggregation coarse space (``deflated_cg``, the default solver).

The coarse space (aggregates, ``A Z``, the factor of ``Z^T A Z``) is built by
:mod:`.coarse_space` at every set-up; :func:`pcg_deflated` is the deflated CG loop.
"""

import numba
import numpy as np
from numba import prange

from solver.operators import SUM_FASTMATH
from solver.pressure.linsolve.base import LinearSolver, _prepare, _residual, row_product
from solver.pressure.linsolve.cg import _cg_update, _jacobi
from solver.pressure.linsolve.coarse_space import (
    _coarse_envelope,
    _coarse_matrix,
    _coarse_rows,
    _coarse_solve,
    _copy_rows,
    _members_unknown,
    _overflow_rows,
    _restrict,
    aggregate,
    repair_aggregates,
)
from solver.pressure.linsolve.jacobi_cg import pcg_jacobi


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
        begin = ext_start[i]
        q = diag[i] * zi + row_product(begin, begin + row_len[i] + az_len[i], ext_col, ext_val, v)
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


class DeflatedCG(LinearSolver):
    """Jacobi-PCG deflated by an aggregation coarse space, rebuilt from the matrix at every set-up.

    :meth:`setup` groups the unknowns into aggregates of strongly coupled particles
    (:func:`aggregate`, threshold :attr:`theta`), forms ``A Z`` (a few entries per row), its
    transpose and the Cholesky factor of the small coarse matrix ``Z^T A Z``; every
    :meth:`solve` on the same matrix reuses them.  The coarse space removes the smooth error that
    Jacobi-PCG needs most of its iterations for.  Rows of non-unknown particles belong to no
    aggregate and stay identity rows.  If the coarse matrix is not numerically positive
    definite, :meth:`solve` falls back to Jacobi-PCG (:func:`pcg_jacobi`).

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
    #: three rows for the deflated loop, four for the Jacobi-PCG fallback
    work_rows = 4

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
        include those of eq. (6).  ``keep_coarse_space="repair"`` keeps them in any case,
        repaired for the new unknowns (:func:`repair_aggregates`; the particles must be in the
        same order): the MPS solve between two list builds.  Measured on the 5 mm violent
        state: 14.9 iterations per step either way, the aggregation 0.16 ms per step against
        0.08 (issue 38)."""
        super().setup(diag, start, row_len, col, val, unknown)
        n = diag.shape[0]
        kept = self.extended is not None
        if keep_coarse_space == "repair" and kept:
            na = repair_aggregates(start, row_len, col, val, unknown, self.agg)
        elif keep_coarse_space is True and kept and _members_unknown(self.agg, unknown):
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
        diag, start, row_len, col, val = self.system
        if not self.deflate:
            return pcg_jacobi(
                diag, start, row_len, col, val, rhs, self.unknown, x, tolerance,
                max_iterations, self.work,
            )  # fmt: skip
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
