"""Jacobi-preconditioned conjugate gradients (``jacobi_cg``)."""

import numba

from solver.pressure.linsolve.base import LinearSolver
from solver.pressure.linsolve.cg import _pcg


@numba.njit(cache=True)
def pcg_jacobi(diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work):
    """Jacobi-preconditioned conjugate gradients (:func:`_pcg`); ``work`` is (3, N) or (4, N)."""
    return _pcg(
        diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work, False
    )


class JacobiCG(LinearSolver):
    """Jacobi-preconditioned CG on the assembled system (:func:`pcg_jacobi`)."""

    name = "jacobi_cg"
    work_rows = 4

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
