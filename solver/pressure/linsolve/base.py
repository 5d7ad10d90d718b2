"""The interface of every linear solver of the pressure equation (eq. 6), and their shared kernels.

A solver is made for systems of ``n`` rows (``Solver(n)`` allocates its scratch arrays), takes a
system assembled by :func:`solver.pressure.poisson.assemble_poisson` in :meth:`LinearSolver.setup`
and then solves any number of right-hand sides with it in :meth:`LinearSolver.solve`, in place
and warm-started from ``x``.  Every solver keeps identity rows identity (``x = 0`` off the
unknowns) and reports the true relative residual ``||b - A x|| / ||b||``.
"""

from abc import ABC, abstractmethod

import numba
import numpy as np
from numba import prange

from solver.operators import SUM_FASTMATH


@numba.njit(inline="always")
def row_product(begin, end, col, val, x):
    """``sum_{k in [begin, end)} val[k] x[col[k]]``, one row of a matrix product.

    Two partial sums, the even and the odd entries: a single running sum makes every addition
    wait for the one before (the latency of a floating-point add, about 4 cycles), which bound
    the product at 1.3 ns per entry on the project's 2-core host; two independent chains let
    the gathers overlap, 0.9 ns per entry (docs/performance.md, issue 38).
    """
    even = 0.0
    odd = 0.0
    k = begin
    while k + 1 < end:
        even += val[k] * x[col[k]]
        odd += val[k + 1] * x[col[k + 1]]
        k += 2
    if k < end:
        even += val[k] * x[col[k]]
    return even + odd


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def _residual(diag, start, row_len, col, val, rhs, x, out):
    """``out = rhs - A x``; returns ``||out||^2``."""
    rr = 0.0
    for i in prange(diag.shape[0]):
        s = diag[i] * x[i] + row_product(start[i], start[i] + row_len[i], col, val, x)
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


class LinearSolver(ABC):
    """A solver of the pressure system; set up once, solve any right-hand side.

    The object keeps references to the CSR arrays passed to :meth:`setup`; every set-up replaces
    the previous one, so the MPS solve (eq. 6) and then the sub-flow solve (eq. 10) of a step use
    one object and one set of work arrays in turn.
    """

    #: the solver's key in :data:`solver.pressure.linsolve.SOLVERS` (``pressure_solver.method``)
    name = ""
    #: rows of the ``(work_rows, n)`` scratch array :attr:`work`
    work_rows = 1

    def __init__(self, n):
        self.work = np.zeros((self.work_rows, n))

    def setup(self, diag, start, row_len, col, val, unknown, keep_coarse_space=False):
        """Take the system (``diag, start, row_len, col, val``) and its ``unknown`` rows.

        ``keep_coarse_space`` lets a solver with a coarse space keep the previous set-up's (the
        sub-flow solve of a step after the MPS solve; ``"repair"``: the next step's MPS solve
        on the same particle order); solvers without one ignore it.  A solver
        that builds more extends this method and calls it first.
        """
        self.system = (diag, start, row_len, col, val)
        self.unknown = unknown

    @abstractmethod
    def solve(self, rhs, x, tolerance, max_iterations):
        """Solve in place, warm-started from ``x``; returns (iterations, relative residual).

        Stops when ``||rhs - A x|| <= tolerance ||rhs||`` or after ``max_iterations``.
        """
