"""The consistent projection of the sub-flow field (``subflow.projection: consistent``, issue 39).

The paper's eq. (10) solves the Laplacian of eq. (3) for ``P_ALE`` and then applies the
gradient of eq. (11): the two do not compose, so one projection leaves a divergence behind
(docs/subflow.md).  Here the pressure equation is built from the gradient itself, as in the
exact projection of the finite-volume/-difference literature (Chorin 1968; the discrete
Helmholtz-Hodge decomposition, e.g. Almgren, Bell & Szymczak 1996, SIAM J. Sci. Comput. 17,
358-369): with equal particle masses the divergence adjoint to the gradient ``G`` is
``D = -G^T``, and ``P`` minimises ``|u* - dt / rho (G P + k)|`` over the fluid particles, that is

    ``(G^T G + s I) P = rho / dt G^T u* - G^T k + s P^n``                                 (C1)

(``s`` the compressibility shift of eq. 10, 0 for an incompressible sub-flow), after which
``u = u* - dt / rho (G P + k)`` has ``G^T u = s dt / rho (P^n - P)``, that is ``D u = 0`` for
``s = 0``, to the solver tolerance on any arrangement.

The pieces, each one kernel below:

- ``G``: the sub-flow's gradient of eq. (11) as configured (:func:`solver.operators.
  corrected_gradient_at` with ``P_j - P_i``: the moment-matrix correction or the MPS
  normalisation), read as a linear map of the fluid pressure unknowns (:func:`raw_gradient_rows`
  folded by :func:`fold_rows`);
- the wall condition: the wall-particle pressure from the fluid's, the Neumann condition of
  Adami, Hu & Adams (2012, J. Comput. Phys. 231, 7057-7075, eq. 27) with the kernel of eq. (2),
  ``P_w = sum_f w_wf (P_f + rho f_wf . (r_w - r_f)) / sum_f w_wf`` over the fluid within
  ``radius``, ``f_wf`` the body force per unit mass of the tank frame at the midpoint (the wall
  is at rest in that frame, so the wall's acceleration is in the body force):
  :func:`wall_extrapolation`, :func:`wall_pressure`; its known part enters as ``k``;
- the free surface: ``P = 0`` on the sub-flow's Dirichlet particles (their column is dropped);
- the system (C1) in the project's row format, :func:`normal_matrix`, and its right-hand side,
  :func:`normal_rhs`; the projection, :func:`project`.

The matrix ``G^T G`` couples particles up to twice the gradient radius apart (and further
through the wall condition): it is assembled, not applied matrix-free, so that the project's
deflated CG can build its coarse space from it.
"""

import numba
import numpy as np
from numba import prange

from solver.kinds import DUMMY, FLUID, WALL
from solver.operators import gradient_factor, weight_within
from solver.pressure.poisson import find_root


@numba.njit(parallel=True, cache=True)
def wall_extrapolation(
    position, kind, start, index, radius, body_force, density, total, offset, weight
):
    """The wall condition's weights (Adami, Hu & Adams 2012, eq. 27), per wall particle ``w``:
    ``weight[k] = w_wf / total[w]`` in the slot ``k`` of ``w``'s near-list row for each fluid
    particle ``f = index[k]`` within ``radius`` (kernel eq. 2; 0 in the other slots of every
    row), ``total[w] = sum_f w_wf`` and ``offset[w] = sum_f w_wf rho f_wf . (r_w - r_f) /
    total[w]``, with ``f_wf`` the mean of the body force at ``w`` and at ``f`` (exact for a
    body force linear in position: the translating and the rolling tank frame).  ``total`` and
    ``offset`` are zero for other particles and walls without fluid.  The pressure of a wall
    is then ``sum_k weight[k] P_index[k] + offset[w]`` (:func:`wall_pressure`)."""
    radius2 = radius * radius
    for w in prange(position.shape[0]):
        total[w] = 0.0
        offset[w] = 0.0
        for k in range(start[w], start[w + 1]):
            weight[k] = 0.0
        if kind[w] != WALL:
            continue
        s = 0.0
        b = 0.0
        for k in range(start[w], start[w + 1]):
            f = index[k]
            if kind[f] != FLUID:
                continue
            dx = position[w, 0] - position[f, 0]
            dy = position[w, 1] - position[f, 1]
            r2 = dx * dx + dy * dy
            if r2 >= radius2 or r2 <= 0.0:
                continue
            wf = weight_within(np.sqrt(r2), radius)
            fx = 0.5 * (body_force[w, 0] + body_force[f, 0])
            fy = 0.5 * (body_force[w, 1] + body_force[f, 1])
            weight[k] = wf
            s += wf
            b += wf * density * (fx * dx + fy * dy)
        if s > 0.0:
            total[w] = s
            offset[w] = b / s
            for k in range(start[w], start[w + 1]):
                weight[k] /= s


@numba.njit(parallel=True, cache=True)
def wall_pressure(kind, pressure, start, index, total, offset, weight):
    """``P_w = sum_f w_wf P_f / total[w] + offset[w]`` on every wall particle with fluid in
    reach (the wall condition, with the weights of :func:`wall_extrapolation`); 0 on the
    other walls."""
    for w in prange(kind.shape[0]):
        if kind[w] != WALL:
            continue
        if total[w] <= 0.0:
            pressure[w] = 0.0
            continue
        s = 0.0
        for k in range(start[w], start[w + 1]):
            if weight[k] > 0.0:
                s += weight[k] * pressure[index[k]]
        pressure[w] = s + offset[w]


@numba.njit(parallel=True, cache=True)
def gradient_row_bound(position, kind, start, index, re, total, weight, out):
    """An upper bound of the entries of each fluid row of ``G`` (:func:`fold_rows`): one for
    the particle itself, one per fluid neighbour within ``re`` and, per wall neighbour, one per
    fluid particle of its wall condition (``weight``, :func:`wall_extrapolation`).  0 for
    other particles."""
    re2 = re * re
    for i in prange(position.shape[0]):
        out[i] = 0
        if kind[i] != FLUID:
            continue
        count = 1
        for k in range(start[i], start[i + 1]):
            j = index[k]
            if kind[j] == DUMMY:
                continue
            dx = position[j, 0] - position[i, 0]
            dy = position[j, 1] - position[i, 1]
            r2 = dx * dx + dy * dy
            if r2 >= re2 or r2 <= 0.0:
                continue
            if kind[j] == FLUID:
                count += 1
            elif total[j] > 0.0:
                for m in range(start[j], start[j + 1]):
                    if weight[m] > 0.0:
                        count += 1
        out[i] = count


@numba.njit(inline="always")
def _add(ptr0, length, col, gx, gy, c, x, y):
    """Add ``(x, y)`` to the entry of column ``c`` in the row from ``ptr0`` (``length`` entries
    so far); returns the new length."""
    for m in range(ptr0, ptr0 + length):
        if col[m] == c:
            gx[m] += x
            gy[m] += y
            return length
    col[ptr0 + length] = c
    gx[ptr0 + length] = x
    gy[ptr0 + length] = y
    return length + 1


@numba.njit(parallel=True, cache=True)
def raw_gradient_rows(
    position, kind, start, index, re, n0, local, corrected, raw_ptr, raw_len, raw_col, raw_x,
    raw_y,
):  # fmt: skip
    """The gradient of eq. (11) at every fluid particle over its non-dummy neighbours, before
    the wall condition and the surface: ``grad P_i = sum_m c_m P_raw_col[m]`` over the row
    ``raw_ptr[i] .. raw_ptr[i] + raw_len[i]``, the neighbours in list order and the particle
    itself last (``c = (raw_x, raw_y)``).

    It is :func:`solver.operators.corrected_gradient_at` with ``P_j - P_i`` (``use_minimum``
    false): ``c_ij = T_i w_ij r_ij / r_ij^2`` and ``c_ii = -sum_j c_ij``, ``T_i = M_i^-1`` with
    ``corrected`` (and a well-conditioned moment matrix) else ``d / N_i`` (``N_i`` is ``n0`` or,
    with ``local``, the weight sum).  ``raw_ptr`` holds room for the near list's row plus one.
    """
    re2 = re * re
    for i in prange(position.shape[0]):
        raw_len[i] = 0
        if kind[i] != FLUID:
            continue
        xi = position[i, 0]
        yi = position[i, 1]
        wsum = 0.0
        mxx = 0.0
        mxy = 0.0
        myy = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            if r2 >= re2 or r2 <= 0.0 or kind[j] == DUMMY:
                continue
            w = weight_within(np.sqrt(r2), re)
            f = w / r2
            wsum += w
            mxx += f * dx * dx
            mxy += f * dx * dy
            myy += f * dy * dy
        txx, txy, tyy = gradient_factor(mxx, mxy, myy, wsum if local else n0, corrected)
        p0 = raw_ptr[i]
        n = 0
        self_x = 0.0
        self_y = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx = position[j, 0] - xi
            dy = position[j, 1] - yi
            r2 = dx * dx + dy * dy
            if r2 >= re2 or r2 <= 0.0 or kind[j] == DUMMY:
                continue
            f = weight_within(np.sqrt(r2), re) / r2
            cx = f * (txx * dx + txy * dy)
            cy = f * (txy * dx + tyy * dy)
            self_x -= cx
            self_y -= cy
            raw_col[p0 + n] = j
            raw_x[p0 + n] = cx
            raw_y[p0 + n] = cy
            n += 1
        raw_col[p0 + n] = i
        raw_x[p0 + n] = self_x
        raw_y[p0 + n] = self_y
        raw_len[i] = n + 1


@numba.njit(parallel=True, cache=True)
def fold_rows(
    kind, unknown, start, index, total, offset, weight, raw_ptr, raw_len, raw_col, raw_x, raw_y,
    ptr, length, col, gx, gy, known,
):  # fmt: skip
    """The gradient as a linear map of the pressure unknowns, ``grad P_i = sum_m G_m
    P_col[m] + known_i`` over the row ``ptr[i] .. ptr[i] + length[i]``, from the raw rows of
    :func:`raw_gradient_rows`: a Dirichlet particle (not ``unknown``) has ``P = 0`` and no
    column; a wall neighbour's pressure is the wall condition's ``sum_f weight_wf P_f +
    offset`` (:func:`wall_extrapolation`), whose ``offset`` goes into ``known``.  Rows of
    non-fluid particles are empty; ``ptr`` holds room for :func:`gradient_row_bound`
    entries."""
    for i in prange(kind.shape[0]):
        length[i] = 0
        known[i, 0] = 0.0
        known[i, 1] = 0.0
        if kind[i] != FLUID:
            continue
        p0 = ptr[i]
        n = 0
        kx = 0.0
        ky = 0.0
        for q in range(raw_ptr[i], raw_ptr[i] + raw_len[i]):
            j = raw_col[q]
            cx = raw_x[q]
            cy = raw_y[q]
            if kind[j] == FLUID:
                if unknown[j]:
                    n = _add(p0, n, col, gx, gy, j, cx, cy)
                continue
            if total[j] <= 0.0:
                continue
            kx += cx * offset[j]
            ky += cy * offset[j]
            for m in range(start[j], start[j + 1]):
                e = weight[m]
                fl = index[m]
                if e > 0.0 and unknown[fl]:
                    n = _add(p0, n, col, gx, gy, fl, cx * e, cy * e)
        length[i] = n
        known[i, 0] = kx
        known[i, 1] = ky


def raw_row_room(start, raw_ptr):
    """``raw_ptr`` for :func:`raw_gradient_rows`: each row the near list's candidates plus one
    (the particle itself); returns the number of entries."""
    raw_ptr[0] = 0
    np.cumsum(np.diff(start) + 1, out=raw_ptr[1:])
    return int(raw_ptr[-1])


@numba.njit(cache=True)
def pin_floating_groups(unknown, rows, ptr, length, col, gx, gy):
    """Make one particle Dirichlet in every group of unknowns whose constant pressure no
    gradient sees (a null mode of ``G^T G``: a group out of reach of every Dirichlet particle).

    The columns of one row of ``G`` are coupled; the gradient of a constant vanishes, so a row
    sees a Dirichlet particle (a dropped column) exactly when its entries do not sum to zero.
    Only the rows in ``rows`` count.  Returns the number of groups pinned (the lowest index of
    each)."""
    n = unknown.shape[0]
    parent = np.arange(n)
    anchored = np.zeros(n, np.bool_)
    for i in range(n):
        b = ptr[i]
        e = b + length[i]
        if e == b or not rows[i]:
            continue
        sx = 0.0
        sy = 0.0
        size = 0.0
        first = find_root(parent, col[b])
        for m in range(b, e):
            sx += gx[m]
            sy += gy[m]
            size += abs(gx[m]) + abs(gy[m])
            r = find_root(parent, col[m])
            if r != first:
                low = min(r, first)
                parent[max(r, first)] = low
                first = low
        if abs(sx) + abs(sy) > 1e-9 * size:
            anchored[first] = True
    for i in range(n):  # carry the marks to the final roots
        if anchored[i]:
            anchored[find_root(parent, i)] = True
    pinned = 0
    for i in range(n):
        if unknown[i] and find_root(parent, i) == i and not anchored[i]:
            unknown[i] = False
            pinned += 1
    return pinned


@numba.njit(cache=True)
def transpose_index(ptr, length, col, t_ptr, t_row, t_entry):
    """The columns of a row matrix (``ptr, length, col``) as rows: column ``c`` holds the rows
    ``t_row`` and their entries' indices ``t_entry`` over ``t_ptr[c] .. t_ptr[c + 1]``, the
    rows in increasing order (``t_ptr`` of length N + 1, the others at least the number of
    entries)."""
    n = length.shape[0]
    t_ptr[:] = 0
    for i in range(n):
        for m in range(ptr[i], ptr[i] + length[i]):
            t_ptr[col[m] + 1] += 1
    for c in range(n):
        t_ptr[c + 1] += t_ptr[c]
    fill = t_ptr[:-1].copy()
    for i in range(n):
        for m in range(ptr[i], ptr[i] + length[i]):
            c = col[m]
            q = fill[c]
            t_row[q] = i
            t_entry[q] = m
            fill[c] = q + 1


@numba.njit(parallel=True, cache=True)
def normal_row_lengths(unknown, rows, ptr, length, col, t_ptr, t_row, chunks, out):
    """Off-diagonal entries of each row of ``G^T G`` (:func:`normal_matrix`) on the unknowns:
    the distinct unknown columns ``l != k`` of the rows of ``G`` in ``rows`` that column ``k``
    appears in.  The rows are split into ``chunks`` blocks, one marker array each."""
    n = unknown.shape[0]
    size = (n + chunks - 1) // chunks
    for c in prange(chunks):
        marker = np.full(n, -1, np.int64)
        for k in range(c * size, min(n, (c + 1) * size)):
            out[k] = 0
            if not unknown[k]:
                continue
            count = 0
            for q in range(t_ptr[k], t_ptr[k + 1]):
                i = t_row[q]
                if not rows[i]:
                    continue
                for m in range(ptr[i], ptr[i] + length[i]):
                    lc = col[m]
                    if lc != k and unknown[lc] and marker[lc] != k:
                        marker[lc] = k
                        count += 1
            out[k] = count


@numba.njit(parallel=True, cache=True)
def normal_matrix(
    unknown, rows, ptr, length, col, v0, v1, v2, t_ptr, t_row, t_entry, sign, count, shift,
    floor, chunks, diag, start, row_len, a_col, a_val,
):  # fmt: skip
    """``sum_i (count S_i^T S_i + sign V_i^T V_i) + shift I`` over the rows ``i`` in ``rows`` of
    a row matrix whose entries carry the vectors ``(v0, v1, v2)``, on the ``unknown`` columns,
    in the project's row format: ``A_kl = sum_i (count delta_kl + sign v_ik . v_il)``.
    ``diag``, and the off-diagonal entries of row ``k`` in ``a_col, a_val`` from ``start[k]``
    (``row_len[k]`` of them, room from :func:`normal_row_lengths`); identity rows off the
    unknowns.  The matrix of (C1) is ``G^T G + shift I``: ``v = (gx, gy, 0)``, ``sign`` 1,
    ``count`` 0.  A column whose diagonal is at most ``floor`` (0 for ``G^T G``: an unknown no
    row reads, a particle without neighbours) is not determined: it becomes an identity row and
    leaves the unknowns (``unknown[k] = False``); returns how many."""
    n = unknown.shape[0]
    size = (n + chunks - 1) // chunks
    zero = 0
    for c in prange(chunks):
        marker = np.full(n, -1, np.int64)
        slot = np.zeros(n, np.int64)
        for k in range(c * size, min(n, (c + 1) * size)):
            row_len[k] = 0
            if not unknown[k]:
                diag[k] = 1.0
                continue
            s0 = start[k]
            used = 0
            d = 0.0
            for q in range(t_ptr[k], t_ptr[k + 1]):
                i = t_row[q]
                if not rows[i]:
                    continue
                e = t_entry[q]
                a0 = v0[e]
                a1 = v1[e]
                a2 = v2[e]
                d += count + sign * (a0 * a0 + a1 * a1 + a2 * a2)
                for m in range(ptr[i], ptr[i] + length[i]):
                    lc = col[m]
                    if lc == k or not unknown[lc]:
                        continue
                    v = sign * (a0 * v0[m] + a1 * v1[m] + a2 * v2[m])
                    if marker[lc] != k:
                        marker[lc] = k
                        slot[lc] = s0 + used
                        a_col[s0 + used] = lc
                        a_val[s0 + used] = v
                        used += 1
                    else:
                        a_val[slot[lc]] += v
            if d <= floor:
                diag[k] = 1.0
                unknown[k] = False
                zero += 1
                continue
            diag[k] = d + shift
            row_len[k] = used
    return zero


@numba.njit(parallel=True, cache=True)
def normal_rhs(
    unknown, rows, t_ptr, t_row, t_entry, gx, gy, velocity_star, known, fixed_velocity, density,
    dt, out,
):  # fmt: skip
    """The right-hand side of (C1) without the history term: ``out_k = sum_i G_ik .
    (rho / dt u*_i - k_i)`` over the rows in ``rows`` plus ``rho / dt sum_i G_ik . u_i`` over
    the other fluid rows, whose velocity is fixed at ``fixed_velocity`` (material surface
    nodes, :class:`ConsistentProjection`), on the unknowns; 0 elsewhere."""
    a = density / dt
    for k in prange(unknown.shape[0]):
        s = 0.0
        if unknown[k]:
            for q in range(t_ptr[k], t_ptr[k + 1]):
                i = t_row[q]
                cx = gx[t_entry[q]]
                cy = gy[t_entry[q]]
                if rows[i]:
                    s += cx * (a * velocity_star[i, 0] - known[i, 0])
                    s += cy * (a * velocity_star[i, 1] - known[i, 1])
                else:
                    s += a * (cx * fixed_velocity[i, 0] + cy * fixed_velocity[i, 1])
        out[k] = s


@numba.njit(parallel=True, cache=True)
def project(
    kind, rows, ptr, length, col, gx, gy, known, pressure, velocity_star, fixed_velocity,
    density, dt, out,
):  # fmt: skip
    """The projection after (C1): ``u_i = u*_i - dt / rho (sum_m G_m P_col[m] + k_i)`` on the
    fluid particles in ``rows``, ``fixed_velocity`` on the other fluid particles; wall and dummy
    particles keep the wall velocity (zero in the tank frame)."""
    a = dt / density
    for i in prange(kind.shape[0]):
        if kind[i] != FLUID:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        if not rows[i]:
            out[i, 0] = fixed_velocity[i, 0]
            out[i, 1] = fixed_velocity[i, 1]
            continue
        sx = known[i, 0]
        sy = known[i, 1]
        for m in range(ptr[i], ptr[i] + length[i]):
            p = pressure[col[m]]
            sx += gx[m] * p
            sy += gy[m] * p
        out[i, 0] = velocity_star[i, 0] - a * sx
        out[i, 1] = velocity_star[i, 1] - a * sy


@numba.njit(parallel=True, cache=True)
def divergence(unknown, t_ptr, t_row, t_entry, gx, gy, velocity, out):
    """``(G^T u)_k`` on the unknowns (``-D u``, the divergence adjoint to ``G``), 0 elsewhere:
    what the consistent projection drives to zero."""
    for k in prange(unknown.shape[0]):
        s = 0.0
        if unknown[k]:
            for q in range(t_ptr[k], t_ptr[k + 1]):
                i = t_row[q]
                e = t_entry[q]
                s += gx[e] * velocity[i, 0] + gy[e] * velocity[i, 1]
        out[k] = s


#: memory of :class:`ConsistentProjection` per particle (bytes), on top of the method's own:
#: measured as the bytes of its arrays and its solvers' after 0.01 s of the 4 mm dam break
#: (4,660 particles), 3,196 bytes per particle, and 6,083 with the conservative gradient
#: (``CONSERVATIVE_BYTES_PER_PARTICLE``), rounded up (solver.cost)
BYTES_PER_PARTICLE = 3300
CONSERVATIVE_BYTES_PER_PARTICLE = 6200


@numba.njit(parallel=True, cache=True)
def row_bases(position, raw_ptr, raw_len, raw_col, psi0, psi1, psi2, row_ok):
    """For each raw row ``i`` (:func:`raw_gradient_rows`) an orthonormal basis of the linear
    functions on its entries, ``psi_m = L_i^-1 (1, x_m - x_i, y_m - y_i)`` (three arrays),
    with ``L_i L_i^T = sum_m phi_m phi_m^T`` (Cholesky), so that the projector onto what is
    orthogonal to linear functions on the row is ``delta_ml - psi_m . psi_l``
    (:func:`conserve`).  ``row_ok`` is False for rows with at most 3 entries (no freedom left)
    or collinear ones."""
    for i in prange(raw_len.shape[0]):
        row_ok[i] = False
        b = raw_ptr[i]
        e = b + raw_len[i]
        if e - b <= 3:
            continue
        xi = position[raw_col[e - 1], 0]  # the particle itself is the last entry
        yi = position[raw_col[e - 1], 1]
        q00 = 0.0
        q01 = 0.0
        q02 = 0.0
        q11 = 0.0
        q12 = 0.0
        q22 = 0.0
        for m in range(b, e):
            dx = position[raw_col[m], 0] - xi
            dy = position[raw_col[m], 1] - yi
            q00 += 1.0
            q01 += dx
            q02 += dy
            q11 += dx * dx
            q12 += dx * dy
            q22 += dy * dy
        l00 = np.sqrt(q00)
        l10 = q01 / l00
        l20 = q02 / l00
        s11 = q11 - l10 * l10
        if s11 <= 1e-9 * q11:
            continue
        l11 = np.sqrt(s11)
        l21 = (q12 - l20 * l10) / l11
        s22 = q22 - l20 * l20 - l21 * l21
        if s22 <= 1e-9 * q22:
            continue
        l22 = np.sqrt(s22)
        for m in range(b, e):
            dx = position[raw_col[m], 0] - xi
            dy = position[raw_col[m], 1] - yi
            a0 = 1.0 / l00
            a1 = (dx - l10 * a0) / l11
            a2 = (dy - l20 * a0 - l21 * a1) / l22
            psi0[m] = a0
            psi1[m] = a1
            psi2[m] = a2
        row_ok[i] = True


@numba.njit(parallel=True, cache=True)
def column_sums(columns, t_ptr, t_entry, values, out):
    """``out_k = -sum_i values_ik`` over the entries of column ``k`` (a transposed row matrix,
    :func:`transpose_index`) on ``columns``, 0 elsewhere: what :func:`conserve` must cancel."""
    for k in prange(columns.shape[0]):
        s = 0.0
        if columns[k]:
            for q in range(t_ptr[k], t_ptr[k + 1]):
                s += values[t_entry[q]]
        out[k] = -s


@numba.njit(parallel=True, cache=True)
def conserve(row_ok, raw_ptr, raw_len, raw_col, psi0, psi1, psi2, mu, values):
    """The least change of the raw rows (:func:`raw_gradient_rows`, one component in
    ``values``) that keeps each row exact for linear pressures and moves the column sums by
    ``-mu``-weighted amounts: ``values_im += mu_k(m) - psi_im . sum_l psi_il mu_k(l)`` on the
    rows in ``row_ok`` (the projection of ``mu`` off the row's linear functions)."""
    for i in prange(raw_len.shape[0]):
        if not row_ok[i]:
            continue
        b = raw_ptr[i]
        e = b + raw_len[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for m in range(b, e):
            v = mu[raw_col[m]]
            s0 += psi0[m] * v
            s1 += psi1[m] * v
            s2 += psi2[m] * v
        for m in range(b, e):
            values[m] += mu[raw_col[m]] - (psi0[m] * s0 + psi1[m] * s1 + psi2[m] * s2)


def _grown(array, size):
    """``array`` if it holds ``size`` entries, else a zeroed one of the same dtype with room to
    spare (a quarter more)."""
    if array.shape[0] >= size:
        return array
    return np.zeros(int(size * 1.25) + 16, array.dtype)


class ConsistentProjection:
    """The buffers and the solver of the consistent projection (C1) for ``n`` particles.

    :meth:`step` does one projection: the wall condition, ``G``, ``G^T G``, the solve with a
    solver of :data:`solver.pressure.SOLVERS` of its own (the matrix is not the MPS one, so
    its coarse space is built anew at each step), the wall pressure and ``u``.  With
    ``conservative`` the raw gradient is first made conservative (:meth:`make_conservative`).
    """

    #: relative residual of the multipliers' solve of :meth:`make_conservative`: the column
    #: sums are cancelled to this fraction
    CONSERVE_TOLERANCE = 1e-6

    def __init__(self, n, solver_name, conservative=False):
        from solver.pressure import make_solver

        self.total = np.zeros(n)
        self.offset = np.zeros(n)
        self.weight = np.zeros(0)  # the wall condition's, in near-list slots
        self.bound = np.zeros(n, np.int64)
        self.ptr = np.zeros(n + 1, np.int64)
        self.length = np.zeros(n, np.int64)
        self.col = np.zeros(0, np.int64)
        self.gx = np.zeros(0)
        self.gy = np.zeros(0)
        self.gz = np.zeros(0)  # the third component of normal_matrix's vectors: none
        self.known = np.zeros((n, 2))
        self.raw_ptr = np.zeros(n + 1, np.int64)
        self.raw_len = np.zeros(n, np.int64)
        self.raw_col = np.zeros(0, np.int64)
        self.raw_x = np.zeros(0)
        self.raw_y = np.zeros(0)
        self.t_ptr = np.zeros(n + 1, np.int64)
        self.t_row = np.zeros(0, np.int64)
        self.t_entry = np.zeros(0, np.int64)
        self.row_len = np.zeros(n, np.int64)
        self.start = np.zeros(n + 1, np.int64)
        self.a_col = np.zeros(0, np.int32)
        self.a_val = np.zeros(0)
        self.diag = np.zeros(n)
        self.rhs = np.zeros(n)
        self.unknown = np.zeros(n, np.bool_)
        self.solver = make_solver(solver_name, n)
        self.chunks = max(1, numba.get_num_threads())
        self.unread = 0  # unknowns no gradient reads at the last step (made Dirichlet)
        self.pinned = 0  # groups pinned at the last step (pin_floating_groups)
        self.conservative = conservative
        if conservative:
            self.columns = np.zeros(n, np.bool_)
            self.row_ok = np.zeros(n, np.bool_)
            self.psi = np.zeros((3, 0))  # the rows' bases (row_bases), one row each
            self.mu = np.zeros((2, n))  # the multipliers of the x and y components
            self.c_rhs = np.zeros(n)
            self.c_ptr = np.zeros(n + 1, np.int64)
            self.c_row = np.zeros(0, np.int64)
            self.c_entry = np.zeros(0, np.int64)
            self.c_len = np.zeros(n, np.int64)
            self.c_start = np.zeros(n + 1, np.int64)
            self.c_col = np.zeros(0, np.int32)
            self.c_val = np.zeros(0)
            self.c_diag = np.zeros(n)
            self.c_solver = make_solver(solver_name, n)
            self.c_iterations = 0  # of the two solves of the last step

    def make_conservative(self, position):
        """Change the raw gradient rows as little as possible (least squares over their
        entries) so that each row stays exact for linear pressures and each column of a fluid
        unknown sums to zero: ``-G^T`` of a uniform flow vanishes there, a discrete divergence
        theorem whose boundary terms the wall and Dirichlet columns carry (after the
        conservative meshfree operators of Chiu, Wang, Hu & Jameson 2012, SIAM J. Sci. Comput.
        34, A2896).  The change is ``(I - P_i) S_i mu`` per row (:func:`conserve`), with one
        multiplier per column and component from ``K mu = -sum_i c_i``, ``K = sum_i S_i^T
        (I - P_i) S_i`` (:func:`normal_matrix` with the rows' bases :func:`row_bases`), solved
        by the same kind of solver to :attr:`CONSERVE_TOLERANCE`."""
        entries = int(self.raw_ptr[-1])
        if self.psi.shape[1] < entries:
            self.psi = np.zeros((3, int(entries * 1.25) + 16))
        self.c_row = _grown(self.c_row, entries)
        self.c_entry = _grown(self.c_entry, entries)
        psi = self.psi
        row_bases(position, self.raw_ptr, self.raw_len, self.raw_col, *psi, self.row_ok)
        transpose_index(self.raw_ptr, self.raw_len, self.raw_col, self.c_ptr, self.c_row,
                        self.c_entry)  # fmt: skip
        self.columns[:] = self.unknown
        normal_row_lengths(
            self.columns, self.row_ok, self.raw_ptr, self.raw_len, self.raw_col, self.c_ptr,
            self.c_row, self.chunks, self.c_len,
        )  # fmt: skip
        self.c_start[0] = 0
        np.cumsum(2 * self.c_len + 1, out=self.c_start[1:])
        self.c_col = _grown(self.c_col, int(self.c_start[-1]))
        self.c_val = _grown(self.c_val, int(self.c_start[-1]))
        normal_matrix(
            self.columns, self.row_ok, self.raw_ptr, self.raw_len, self.raw_col, *psi,
            self.c_ptr, self.c_row, self.c_entry, -1.0, 1.0, 0.0, 1e-9,
            self.chunks, self.c_diag, self.c_start, self.c_len, self.c_col, self.c_val,
        )  # fmt: skip
        self.c_solver.setup(
            self.c_diag, self.c_start, self.c_len, self.c_col, self.c_val, self.columns
        )
        self.c_iterations = 0
        for values, mu in ((self.raw_x, self.mu[0]), (self.raw_y, self.mu[1])):
            column_sums(self.columns, self.c_ptr, self.c_entry, values, self.c_rhs)
            # warm-started from the previous step's multipliers (the solver zeroes them off
            # the columns)
            iterations, _ = self.c_solver.solve(
                self.c_rhs, mu, self.CONSERVE_TOLERANCE, 10 * mu.size
            )
            self.c_iterations += iterations
            conserve(self.row_ok, self.raw_ptr, self.raw_len, self.raw_col, *psi, mu, values)

    def _fold(self, kind, start, index):
        fold_rows(
            kind, self.unknown, start, index, self.total, self.offset, self.weight,
            self.raw_ptr, self.raw_len, self.raw_col, self.raw_x, self.raw_y, self.ptr,
            self.length, self.col, self.gx, self.gy, self.known,
        )  # fmt: skip

    def step(
        self, position, kind, unknown, start, index, re, n0, local, corrected, radius,
        body_force, density, dt, shift, history, velocity_star, pressure, tolerance,
        max_iterations, out, material_surface=False, node_velocity=None,
    ):  # fmt: skip
        """One consistent projection of ``velocity_star`` into ``out`` on the arrangement
        ``position`` with the near list ``start, index`` (radius at least ``re`` and
        ``radius``): ``P`` solves (C1) with the Dirichlet particles of ``unknown`` at 0 and the
        compressibility ``shift`` (with ``history``, ``+ shift P^n`` from ``pressure``, which is
        also the warm start); ``pressure`` gets ``P`` on the fluid and the wall condition's
        pressure on the walls.  ``material_surface``: the fluid Dirichlet particles are
        material, their velocity is ``node_velocity`` and enters the divergence constraint
        (``G^T u = 0`` over all fluid rows, the projection over the unknowns' rows only);
        otherwise ``P`` minimises ``|u|`` over every fluid row.  Returns ``(iterations,
        relative residual)``."""
        self.weight = _grown(self.weight, index.shape[0])
        wall_extrapolation(
            position, kind, start, index, radius, body_force, density, self.total, self.offset,
            self.weight,
        )  # fmt: skip
        gradient_row_bound(position, kind, start, index, re, self.total, self.weight, self.bound)
        self.ptr[0] = 0
        np.cumsum(self.bound, out=self.ptr[1:])
        entries = int(self.ptr[-1])
        self.col = _grown(self.col, entries)
        self.gx = _grown(self.gx, entries)
        self.gy = _grown(self.gy, entries)
        if self.gz.shape[0] < entries:
            self.gz = np.zeros(self.gx.shape[0])
        raw = raw_row_room(start, self.raw_ptr)
        self.raw_col = _grown(self.raw_col, raw)
        self.raw_x = _grown(self.raw_x, raw)
        self.raw_y = _grown(self.raw_y, raw)
        raw_gradient_rows(
            position, kind, start, index, re, n0, local, corrected, self.raw_ptr, self.raw_len,
            self.raw_col, self.raw_x, self.raw_y,
        )  # fmt: skip
        known = self.known
        # the fluid's unknowns only: the wall pressure is the wall condition's
        np.logical_and(unknown, kind == FLUID, out=self.unknown)
        rows = self.unknown if material_surface else kind == FLUID
        fixed = node_velocity if material_surface else velocity_star
        self._fold(kind, start, index)
        self.pinned = pin_floating_groups(
            self.unknown, rows, self.ptr, self.length, self.col, self.gx, self.gy
        )
        if self.conservative:
            self.make_conservative(position)
        if self.pinned or self.conservative:  # the pinned columns go; the changed rows come
            self._fold(kind, start, index)
        self.t_row = _grown(self.t_row, entries)
        self.t_entry = _grown(self.t_entry, entries)
        transpose_index(self.ptr, self.length, self.col, self.t_ptr, self.t_row, self.t_entry)
        normal_row_lengths(
            self.unknown, rows, self.ptr, self.length, self.col, self.t_ptr, self.t_row,
            self.chunks, self.row_len,
        )  # fmt: skip
        # room for the deflated CG's A Z entries after each row's own (at most one per entry
        # and one more: solver.pressure.linsolve.deflated_cg)
        self.start[0] = 0
        np.cumsum(2 * self.row_len + 1, out=self.start[1:])
        self.a_col = _grown(self.a_col, int(self.start[-1]))
        self.a_val = _grown(self.a_val, int(self.start[-1]))
        self.unread = normal_matrix(
            self.unknown, rows, self.ptr, self.length, self.col, self.gx, self.gy, self.gz,
            self.t_ptr, self.t_row, self.t_entry, 1.0, 0.0, shift, 0.0, self.chunks, self.diag,
            self.start, self.row_len, self.a_col, self.a_val,
        )  # fmt: skip
        normal_rhs(
            self.unknown, rows, self.t_ptr, self.t_row, self.t_entry, self.gx, self.gy,
            velocity_star, known, fixed, density, dt, self.rhs,
        )  # fmt: skip
        if history:
            self.rhs[self.unknown] += shift * pressure[self.unknown]
        pressure[~self.unknown] = 0.0
        self.solver.setup(self.diag, self.start, self.row_len, self.a_col, self.a_val, self.unknown)
        result = self.solver.solve(self.rhs, pressure, tolerance, max_iterations)
        project(
            kind, rows, self.ptr, self.length, self.col, self.gx, self.gy, known, pressure,
            velocity_star, fixed, density, dt, out,
        )  # fmt: skip
        wall_pressure(kind, pressure, start, index, self.total, self.offset, self.weight)
        return result
