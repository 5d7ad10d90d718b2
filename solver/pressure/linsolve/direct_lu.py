"""Sparse direct solve by SuperLU (``direct``), a comparison solver.

Measured against the others by ``python -m solver bench --solvers``.
"""

from solver.pressure.linsolve.base import _prepare
from solver.pressure.linsolve.scipy_matrix import ScipyMatrixSolver


class DirectLU(ScipyMatrixSolver):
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
