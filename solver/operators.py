"""MPS particle-interaction models (Koshizuka & Oka 1996; Sueyoshi et al. eqs. 1-3, 5, 9).

Kernels take plain arrays and scalars only.  A neighbour list ``(start, index)`` comes from
:mod:`solver.neighbours`; every kernel recomputes the distance and applies its own radius ``re``,
so one list built with the largest radius serves every operator.  ``participates[j]`` says whether
particle ``j`` contributes to a sum; ``rows[i]`` whether the operator is evaluated at ``i``.
"""

import os

# Numba's OpenMP worker threads spin while they wait for the next parallel loop.  On this
# project's shared 2-core machine a spinning thread takes the core that the working thread (or
# another job) needs: with one other busy process, the 2-thread dam break ran 1.8x slower than
# with passive waiting, and two concurrent runs stalled each other for minutes.  Passive waiting
# costs about 15 % on an idle machine.  It must be set before the first parallel kernel runs
# (libgomp reads it when numba loads it); an explicit setting in the environment wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba import prange  # noqa: E402

DIM = 2


@numba.njit(inline="always")
def weight(r, re):
    """Kernel of eq. (2): ``w(r) = re / r - 1`` for ``r <= re``, 0 beyond."""
    if r >= re or r <= 0.0:
        return 0.0
    return re / r - 1.0


#: fast-math flags of the neighbour-loop kernels: LLVM may reorder their floating-point sums (and
#: nothing else: every pair term is computed exactly), which lets it vectorise the loops
SUM_FASTMATH = {"reassoc"}


@numba.njit(inline="always")
def weight_r2(r2, re, re2, include):
    """``weight(sqrt(r2), re)`` if ``include``, else 0, from the squared distance, branch-free.

    Outside the radius the square root and division still run (on ``re2``, harmlessly) so that
    a loop over neighbours vectorises.
    """
    inside = include and r2 < re2 and r2 > 0.0
    w = re / np.sqrt(r2 if inside else re2) - 1.0
    return w if inside else 0.0


@numba.njit(parallel=True, cache=True, fastmath=SUM_FASTMATH)
def number_density(position, rows, start, index, re, out):
    """Particle number density, eq. (5): ``n_i = sum_{j != i} w(r_ij)`` over all particles."""
    re2 = re * re
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i] = 0.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        s = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            s += weight_r2(dx * dx + dy * dy, re, re2, True)
        out[i] = s


@numba.njit(parallel=True, cache=True)
def gradient(position, value, participates, rows, start, index, re, n0, local, out):
    """Gradient model, eq. (1), ``out[i] = (d / N_i) sum_j w (phi_j - phi_i) r_ij / |r_ij|^2``.

    ``N_i`` is ``n0`` (Koshizuka & Oka 1996) or, with ``local``, ``sum_j w(r_ij)`` as printed in
    Sueyoshi et al.'s eq. (1).  Exact for a linear field in the interior of a regular lattice.
    """
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        gx = 0.0
        gy = 0.0
        wsum = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if not participates[j]:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            w = weight(np.sqrt(r2), re)
            if w == 0.0:
                continue
            f = w * (value[j] - value[i]) / r2
            gx += f * dx
            gy += f * dy
            wsum += w
        norm = wsum if local else n0
        if norm > 0.0:
            out[i, 0] = DIM * gx / norm
            out[i, 1] = DIM * gy / norm
        else:
            out[i, 0] = 0.0
            out[i, 1] = 0.0


@numba.njit(parallel=True, cache=True)
def laplacian(position, value, participates, rows, start, index, re, n0, lam, out):
    """Laplacian model, eq. (3): ``out[i] = 2d / (lambda n0) sum_j w(r_ij) (phi_j - phi_i)``.

    Eq. (3) prints ``2d / lambda``; the ``1 / n0`` of Koshizuka & Oka (1996) is needed for the
    model to be consistent (``lambda`` is a weighted mean of ``r^2``, ``n0`` the sum of weights).
    """
    coef = 2.0 * DIM / (lam * n0)
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i] = 0.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        s = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if not participates[j]:
                continue
            r = np.hypot(position[j, 0] - xi, position[j, 1] - yi)
            s += weight(r, re) * (value[j] - value[i])
        out[i] = coef * s


@numba.njit(parallel=True, cache=True)
def divergence(position, velocity, participates, rows, start, index, re, out):
    """Divergence model, eq. (9): ``(d / sum_j w) sum_j w (u_j - u_i) . r_ij / |r_ij|^2``.

    Normalised by the local sum of weights, as printed in eq. (9).  Exact for a linear velocity
    field in the interior of a regular lattice.
    """
    for i in prange(position.shape[0]):
        if not rows[i]:
            out[i] = 0.0
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        s = 0.0
        wsum = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if not participates[j]:
                continue
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            w = weight(np.sqrt(r2), re)
            if w == 0.0:
                continue
            du = (velocity[j, 0] - velocity[i, 0]) * dx + (velocity[j, 1] - velocity[i, 1]) * dy
            s += w * du / r2
            wsum += w
        out[i] = DIM * s / wsum if wsum > 0.0 else 0.0
