"""The conjugate-gradient passes and the Jacobi / symmetric Gauss-Seidel PCG loop (:func:`_pcg`).

:mod:`.jacobi_cg` and :mod:`.sgs_cg` run the loop with their preconditioner; :mod:`.deflated_cg`
reuses its passes.  A CG iteration is two parallel passes (the update of ``x, r, z``, then the new
direction ``p`` with ``A p = A z + beta A p_old`` in the same pass as the matrix product), which
keeps the number of thread synchronisations low on a shared 2-core machine.
"""

import numba
import numpy as np
from numba import prange

from solver.operators import SUM_FASTMATH
from solver.pressure.linsolve.base import _prepare, _residual, row_product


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
        q = diag[i] * z[i] + row_product(start[i], start[i] + row_len[i], col, val, z)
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
