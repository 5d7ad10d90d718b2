"""Cell-linked lists and compact (CSR-like) neighbour lists, O(N) per build.

Particles are sorted by cell (a stable counting sort) whenever the lists are rebuilt, so that the
neighbours of a particle lie close to it in memory.  A neighbour list is the pair
``(start, index)``: the candidates of particle ``i`` are ``index[start[i]:start[i + 1]]``.  The list
is built with radius ``re_max + skin`` and reused over several steps (a Verlet list): kernels always
recompute the distance and test it against their own radius, and the caller rebuilds the list once
any particle has moved more than ``skin / 2`` since the build.  Rows of dummy particles are empty:
no kernel needs their neighbours.
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY


@numba.njit(cache=True)
def cell_sort(position, cell_size):
    """Stable counting sort of particles by cell; returns ``(order, cell_start, nx, ny, x0, y0)``.

    ``order[k]`` is the old index of the particle that goes to place ``k``.  Cells are squares of
    side ``cell_size`` over the bounding box of the particles, numbered ``cx * ny + cy``.
    """
    n = position.shape[0]
    x0 = position[:, 0].min() - 1e-12
    y0 = position[:, 1].min() - 1e-12
    nx = int((position[:, 0].max() - x0) / cell_size) + 1
    ny = int((position[:, 1].max() - y0) / cell_size) + 1
    cell = np.empty(n, np.int64)
    for i in range(n):
        cx = int((position[i, 0] - x0) / cell_size)
        cy = int((position[i, 1] - y0) / cell_size)
        cell[i] = cx * ny + cy
    cell_start = np.zeros(nx * ny + 1, np.int64)
    for i in range(n):
        cell_start[cell[i] + 1] += 1
    for c in range(nx * ny):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, cell_start, nx, ny, x0, y0


@numba.njit(parallel=True, cache=True)
def _count_neighbours(position, kind, order, cell_start, nx, ny, x0, y0, cell_size, radius):
    n = position.shape[0]
    count = np.zeros(n, np.int64)
    r2max = radius * radius
    for i in prange(n):
        if kind[i] == DUMMY:
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        cx = int((xi - x0) / cell_size)
        cy = int((yi - y0) / cell_size)
        c = 0
        for ax in range(max(cx - 1, 0), min(cx + 2, nx)):
            for ay in range(max(cy - 1, 0), min(cy + 2, ny)):
                cid = ax * ny + ay
                for slot in range(cell_start[cid], cell_start[cid + 1]):
                    j = order[slot]
                    if j == i:
                        continue
                    dx = position[j, 0] - xi
                    dy = position[j, 1] - yi
                    if dx * dx + dy * dy < r2max:
                        c += 1
        count[i] = c
    return count


@numba.njit(parallel=True, cache=True)
def _fill_neighbours(
    position, kind, order, cell_start, nx, ny, x0, y0, cell_size, radius, start, index
):
    n = position.shape[0]
    r2max = radius * radius
    for i in prange(n):
        if kind[i] == DUMMY:
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        cx = int((xi - x0) / cell_size)
        cy = int((yi - y0) / cell_size)
        k = start[i]
        for ax in range(max(cx - 1, 0), min(cx + 2, nx)):
            for ay in range(max(cy - 1, 0), min(cy + 2, ny)):
                cid = ax * ny + ay
                for slot in range(cell_start[cid], cell_start[cid + 1]):
                    j = order[slot]
                    if j == i:
                        continue
                    dx = position[j, 0] - xi
                    dy = position[j, 1] - yi
                    if dx * dx + dy * dy < r2max:
                        index[k] = j
                        k += 1


@numba.njit(cache=True)
def neighbour_list(position, kind, radius):
    """CSR neighbour list of all particles within ``radius``.

    Works for any particle order; particles sorted by :func:`cell_sort` beforehand make the memory
    access local (then ``order`` is the identity).  Returns ``(start, index)`` with ``start`` of
    length N + 1 (int64) and ``index`` int32.
    """
    order, cell_start, nx, ny, x0, y0 = cell_sort(position, radius)
    count = _count_neighbours(position, kind, order, cell_start, nx, ny, x0, y0, radius, radius)
    n = position.shape[0]
    start = np.zeros(n + 1, np.int64)
    for i in range(n):
        start[i + 1] = start[i] + count[i]
    index = np.empty(start[n], np.int32)
    _fill_neighbours(
        position, kind, order, cell_start, nx, ny, x0, y0, radius, radius, start, index
    )
    return start, index


@numba.njit(cache=True)
def max_displacement(position, reference):
    """Largest distance any particle has moved since ``reference`` was taken (m)."""
    m = 0.0
    for i in range(position.shape[0]):
        dx = position[i, 0] - reference[i, 0]
        dy = position[i, 1] - reference[i, 1]
        d = dx * dx + dy * dy
        if d > m:
            m = d
    return np.sqrt(m)
