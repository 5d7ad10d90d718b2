"""CG preconditioned by a pyamg smoothed-aggregation V-cycle (``amg_cg``), a comparison solver.

Measured against the others by ``python -m solver bench --solvers``.
"""

import numpy as np

from solver.pressure.linsolve.base import _prepare
from solver.pressure.linsolve.scipy_matrix import ScipyMatrixSolver


class AmgCG(ScipyMatrixSolver):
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
