"""Pressure Poisson equation (eq. 6): assembly in CSR form and pinning of isolated groups.

The Poisson equations of the MPS step (eq. 6) and of the sub-flow field (eq. 10) share this
assembly.  With the Laplacian model eq. (3), ``coef = 2d / (lambda n0)``, a row of the system reads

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

The row format (``diag, start, row_len, col, val``) is the one every solver of
:mod:`solver.pressure.linsolve` takes: row ``i`` has the diagonal ``diag[i]`` and the
off-diagonal entries ``col/val[start[i] : start[i] + row_len[i]]``.
"""

import numba
import numpy as np
from numba import prange

from solver.operators import poisson_row_at


@numba.njit(parallel=True, cache=True)
def assemble_poisson(
    position,
    kind,
    unknown,
    start,
    index,
    re,
    coef,
    diagonal_shift,
    diag,
    row_len,
    col,
    val,
    higher_order=False,
    missing_n0=0.0,
    velocity=None,
    rate=None,
):
    """CSR rows of ``-laplacian(P) + shift * P`` (eq. 3) for the unknowns; identity elsewhere.

    Each row is the shared per-particle kernel :func:`solver.operators.poisson_row_at`;
    ``higher_order`` takes the higher-order Laplacian of Khayyer & Gotoh (2010) there (``coef =
    C (5 - d) re / n0``, :func:`solver.geometry.higher_order_laplacian_coefficient`);
    ``missing_n0 > 0`` adds the space potential particle's entry there (the free surface of the
    stabilised method, ``n0`` of the Laplacian's radius).

    ``col``/``val`` have the capacity of the neighbour list: row ``i`` uses the slots
    ``start[i] .. start[i] + row_len[i]``.

    With ``velocity`` and ``rate`` (length N) given, ``rate[i]`` is also the number-density
    rate ``Dn_i/Dt`` of :func:`solver.operators.number_density_rate_at` over the non-dummy
    neighbours within ``re`` on the unknowns (0 elsewhere), from the same pass.
    """
    re2 = re * re
    for i in prange(position.shape[0]):
        row_len[i] = 0
        if not unknown[i]:
            diag[i] = 1.0
            if rate is not None:
                rate[i] = 0.0
            continue
        diag[i], row_len[i], dndt = poisson_row_at(
            i,
            position,
            kind,
            unknown,
            start,
            index,
            re,
            re2,
            coef,
            diagonal_shift,
            col,
            val,
            higher_order,
            missing_n0,
            velocity,
        )
        if rate is not None:
            rate[i] = dndt


@numba.njit(cache=True)
def find_root(parent, i):
    """The root of ``i`` in the union-find forest ``parent``, halving the path on the way
    (also used by :func:`solver.projection.pin_floating_groups`)."""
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
            a = find_root(parent, i)
            b = find_root(parent, col[k])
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
            anchored[find_root(parent, i)] = True
    pinned = 0
    for i in range(n):
        if unknown[i] and find_root(parent, i) == i and not anchored[i]:
            # i is the lowest index of its group: it becomes the group's pressure reference
            unknown[i] = False
            pinned += 1
    return pinned
