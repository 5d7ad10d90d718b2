"""Cell-linked lists and compact (CSR-like) neighbour lists, O(N) per build.

Particles are sorted by cell (a stable counting sort) whenever the lists are rebuilt, so that the
neighbours of a particle lie close to it in memory.  A neighbour list is the pair
``(start, index)``: the candidates of particle ``i`` are ``index[start[i]:start[i + 1]]``.  The list
is built with radius ``re_max + skin`` and reused over several steps (a Verlet list): kernels always
recompute the distance and test it against their own radius, and the caller rebuilds the list once
any particle has moved more than ``skin / 2`` since the build.  Rows of dummy and removed particles
are empty: no kernel needs their neighbours.

The same search also gives a *near* list (:func:`neighbour_lists`) with radius ``re_near + skin``
for the kernels of the shorter radii (number density, gradient, collisions): their loops then
scan the candidates they can use instead of the Laplacian's (:meth:`solver.simulation.
Simulation.neighbours` picks the list for a radius).
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY, OUT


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


#: the search grid has cells of ``radius / SEARCH_SUBCELLS``: a particle scans
#: ``(2 SEARCH_SUBCELLS + 1)^2`` cells, ``(2 + 1 / SEARCH_SUBCELLS)^2 radius^2`` of area
#: (``9 radius^2`` with cells of one radius).  3: 1.01 ms per build of both lists at 5 mm on the
#: violent state against 1.08-1.11 with 2 and 1.03 with 4 (issue 38)
SEARCH_SUBCELLS = 3


@numba.njit(parallel=True, cache=True)
def _count_neighbours(
    position,
    sorted_x,
    sorted_y,
    kind,
    order,
    cell_start,
    nx,
    ny,
    x0,
    y0,
    cell_size,
    radius,
    near_radius,
):
    """Neighbours of every particle within ``radius`` and within ``near_radius <= radius``
    (cells of any size ``<= radius``); returns the two counts.

    ``sorted_x``/``sorted_y`` hold the coordinates in cell order (``sorted_x[slot] =
    position[order[slot], 0]``): the scan reads them contiguously.
    """
    n = position.shape[0]
    reach = int(np.ceil(radius / cell_size))
    count = np.zeros(n, np.int64)
    near_count = np.zeros(n, np.int64)
    r2max = radius * radius
    r2near = near_radius * near_radius
    for i in prange(n):
        if kind[i] == DUMMY or kind[i] == OUT:
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        cx = int((xi - x0) / cell_size)
        cy = int((yi - y0) / cell_size)
        c = 0
        c_near = 0
        lo_y = max(cy - reach, 0)
        hi_y = min(cy + reach, ny - 1)
        for ax in range(max(cx - reach, 0), min(cx + reach + 1, nx)):
            # the cells (ax, lo_y .. hi_y) are consecutive: one run of slots
            for slot in range(cell_start[ax * ny + lo_y], cell_start[ax * ny + hi_y + 1]):
                dx = sorted_x[slot] - xi
                dy = sorted_y[slot] - yi
                r2 = dx * dx + dy * dy
                c += 1 if r2 < r2max else 0  # branch-free: vectorises
                c_near += 1 if r2 < r2near else 0
        count[i] = max(c - 1, 0)  # less the particle itself
        near_count[i] = max(c_near - 1, 0)
    return count, near_count


@numba.njit(parallel=True, cache=True)
def _fill_neighbours(
    position,
    sorted_x,
    sorted_y,
    kind,
    order,
    cell_start,
    nx,
    ny,
    x0,
    y0,
    cell_size,
    radius,
    start,
    index,
    near_radius,
    near_start,
    near_index,
):
    """The rows of both lists counted by :func:`_count_neighbours`: the near list is the
    subsequence of each row within ``near_radius``, in the same order."""
    n = position.shape[0]
    reach = int(np.ceil(radius / cell_size))
    r2max = radius * radius
    r2near = near_radius * near_radius
    for i in prange(n):
        if kind[i] == DUMMY or kind[i] == OUT:
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        cx = int((xi - x0) / cell_size)
        cy = int((yi - y0) / cell_size)
        k = start[i]
        lo_y = max(cy - reach, 0)
        hi_y = min(cy + reach, ny - 1)
        for ax in range(max(cx - reach, 0), min(cx + reach + 1, nx)):
            for slot in range(cell_start[ax * ny + lo_y], cell_start[ax * ny + hi_y + 1]):
                dx = sorted_x[slot] - xi
                dy = sorted_y[slot] - yi
                if dx * dx + dy * dy < r2max and order[slot] != i:
                    index[k] = order[slot]
                    k += 1
        # the near row from the full row just written (in cache), without a branch on the
        # distance: each candidate is written to the next free slot, which only an accepted one
        # keeps (0.84 ms per build at 5 mm against 0.91 with the test inside the scan above)
        k_near = near_start[i]
        end_near = near_start[i + 1]
        for q in range(start[i], k):
            j = index[q]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            if k_near < end_near:
                near_index[k_near] = j
            k_near += 1 if dx * dx + dy * dy < r2near else 0


@numba.njit(cache=True)
def neighbour_list(position, kind, radius):
    """CSR neighbour list of all particles within ``radius``.

    Works for any particle order; particles sorted by :func:`cell_sort` beforehand make the memory
    access local.  The search uses cells of ``radius / SEARCH_SUBCELLS``.  Returns
    ``(start, index)`` with ``start`` of length N + 1 (int64) and ``index`` int32.
    """
    start, index, _, _ = neighbour_lists(position, kind, radius, 0.0)
    return start, index


@numba.njit(cache=True)
def _offsets(count):
    """CSR row starts (length N + 1) of rows of ``count`` entries."""
    n = count.shape[0]
    start = np.zeros(n + 1, np.int64)
    for i in range(n):
        start[i + 1] = start[i] + count[i]
    return start


@numba.njit(cache=True)
def neighbour_lists(position, kind, radius, near_radius):
    """The neighbour list within ``radius`` and, in the same search, the *near* list within
    ``near_radius <= radius``: ``(start, index, near_start, near_index)``.

    Each near row is the part of the full row within ``near_radius``, in the same order, so a
    kernel whose radius is at most ``near_radius - skin`` finds the same neighbours, in the
    same order, in either list while it scans fewer candidates (the gradient's 2.1 l0 against
    the Laplacian's 4 l0: 14 of 37 candidates per particle at 5 mm, issue 38).
    """
    near_radius = min(near_radius, radius)  # a near row is part of the full row
    cell_size = radius / SEARCH_SUBCELLS
    order, cell_start, nx, ny, x0, y0 = cell_sort(position, cell_size)
    sorted_x = np.empty(position.shape[0])
    sorted_y = np.empty(position.shape[0])
    for slot in range(position.shape[0]):
        sorted_x[slot] = position[order[slot], 0]
        sorted_y[slot] = position[order[slot], 1]
    count, near_count = _count_neighbours(
        position,
        sorted_x,
        sorted_y,
        kind,
        order,
        cell_start,
        nx,
        ny,
        x0,
        y0,
        cell_size,
        radius,
        near_radius,
    )
    n = position.shape[0]
    start = _offsets(count)
    near_start = _offsets(near_count)
    index = np.empty(start[n], np.int32)
    near_index = np.empty(near_start[n], np.int32)
    _fill_neighbours(
        position,
        sorted_x,
        sorted_y,
        kind,
        order,
        cell_start,
        nx,
        ny,
        x0,
        y0,
        cell_size,
        radius,
        start,
        index,
        near_radius,
        near_start,
        near_index,
    )
    return start, index, near_start, near_index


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
