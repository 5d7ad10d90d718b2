"""CG preconditioned by symmetric Gauss-Seidel sweeps (``sgs_cg``), a comparison solver.

Measured against the others by ``python -m solver bench --solvers``.
"""

import numba

from solver.pressure.linsolve.base import LinearSolver
from solver.pressure.linsolve.cg import _pcg


@numba.njit(cache=True)
def pcg_sgs(diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work):
    """CG preconditioned by symmetric Gauss-Seidel (:func:`_pcg`); ``work`` is (5, N)."""
    return _pcg(
        diag, start, row_len, col, val, rhs, unknown, x, tolerance, max_iterations, work, True
    )


class SymmetricGaussSeidelCG(LinearSolver):
    """CG preconditioned by symmetric Gauss-Seidel sweeps in particle order (:func:`pcg_sgs`)."""

    name = "sgs_cg"
    work_rows = 5

    def solve(self, rhs, x, tolerance, max_iterations):
        """Solve in place, warm-started from ``x``; returns (iterations, relative residual)."""
        diag, start, row_len, col, val = self.system
        return pcg_sgs(
            diag, start, row_len, col, val, rhs, self.unknown, x, tolerance, max_iterations,
            self.work,
        )  # fmt: skip
