"""The system as a gap-free ``scipy.sparse`` matrix, for the solvers built on scipy and pyamg.

:func:`compact_csr` packs the project's row format (:mod:`solver.pressure.poisson`) into CSR
arrays; :class:`ScipyMatrixSolver` is the abstract base of :mod:`.amg_cg` and :mod:`.direct_lu`:
it copies the system at every set-up and recomputes the true residual from the caller's matrix.
"""

import numba
import numpy as np

from solver.pressure.linsolve.base import LinearSolver, _residual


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


class ScipyMatrixSolver(LinearSolver):
    """Base of the solvers that work on a ``scipy.sparse`` copy of the system (no solve here)."""

    #: one row: the residual of :meth:`_finish`
    work_rows = 1

    def __init__(self, n):
        super().__init__(n)
        self.indices = np.zeros(0, np.int32)  # the compact copy, allocated at the first set-up

    def setup(self, diag, start, row_len, col, val, unknown, keep_coarse_space=False):
        """Take the system and copy it into :attr:`matrix` (sorted CSR, diagonal included)."""
        import scipy.sparse as sp

        super().setup(diag, start, row_len, col, val, unknown)
        n = diag.shape[0]
        size = int(start[n]) + n
        if self.indices.shape[0] < size:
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
