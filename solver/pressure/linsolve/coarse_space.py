"""The aggregation coarse space of :mod:`.deflated_cg`: aggregates, ``A Z`` and ``Z^T A Z``.

``Z`` is the aggregate indicator matrix (column ``c`` is 1 on the members of aggregate ``c``).
The set-up groups the unknowns (:func:`aggregate`), writes the rows of ``A Z`` after the ``A``
entries of each row (:func:`_coarse_rows`, :func:`_overflow_rows`, :func:`_copy_rows`), forms
``(A Z)^T`` and the envelope Cholesky factor of ``E = Z^T A Z`` (:func:`_coarse_envelope`,
:func:`_coarse_matrix`); the solve applies ``(A Z)^T`` (:func:`_restrict`) and ``E^-1``
(:func:`_coarse_solve`).
"""

import numba
import numpy as np
from numba import prange


@numba.njit(parallel=True, cache=True)
def _attach(start, row_len, col, val, unknown, seed, agg):
    """Pass 2 of :func:`aggregate`; returns the number of unknowns with no seeded neighbour."""
    orphans = 0
    for i in prange(row_len.shape[0]):
        if not unknown[i] or seed[i] or row_len[i] == 0:
            continue
        best = -1
        strongest = 0.0
        for k in range(start[i], start[i] + row_len[i]):
            j = col[k]
            if seed[j] and -val[k] > strongest:
                strongest = -val[k]
                best = agg[j]
        agg[i] = best
        if best < 0:
            orphans += 1
    return orphans


@numba.njit(cache=True)
def aggregate(start, row_len, col, val, unknown, theta, agg, seed):
    """Greedy aggregation of the unknowns (Vanek, Mandel & Brezina 1996), returns their number.

    ``j`` is a strong neighbour of ``i`` when ``|a_ij| >= theta max_k |a_ik|``.  Pass 1: an unknown
    whose strong neighbours are all free becomes a seed and takes them into its aggregate.  Pass
    2: every other unknown joins the pass-1 aggregate it is most strongly connected to.  Unknowns
    without off-diagonal entries (and non-unknowns) stay out (``agg = -1``): for them the Jacobi
    step is exact.  ``seed`` (boolean, length N) marks the pass-1 members on return.
    """
    n = unknown.shape[0]
    agg[:] = -1
    seed[:] = False
    na = 0
    for i in range(n):
        if not unknown[i] or agg[i] >= 0 or row_len[i] == 0:
            continue
        s = start[i]
        e = s + row_len[i]
        amax = 0.0
        for k in range(s, e):
            amax = max(amax, -val[k])
        t = theta * amax
        free = True
        for k in range(s, e):
            if -val[k] >= t and agg[col[k]] >= 0:
                free = False
                break
        if not free:
            continue
        agg[i] = na
        seed[i] = True
        for k in range(s, e):
            if -val[k] >= t:
                agg[col[k]] = na
                seed[col[k]] = True
        na += 1
    if _attach(start, row_len, col, val, unknown, seed, agg) > 0:
        for i in range(n):  # no pass-1 neighbour (not expected): an aggregate of its own
            if unknown[i] and row_len[i] > 0 and agg[i] < 0:
                agg[i] = na
                na += 1
    return na


@numba.njit(cache=True)
def repair_aggregates(start, row_len, col, val, unknown, agg):
    """Carry the aggregates of an earlier set-up over to a system with other unknowns; returns
    their number.

    The particles that are no longer unknowns leave their aggregate; an unknown outside every
    aggregate joins the aggregate of the neighbour it is most strongly coupled to
    (``-a_ij`` largest), or starts one of its own if none of its neighbours has one; empty
    aggregates are dropped and the others renumbered in their order.  Any partition of the
    unknowns spans a valid deflation space (``A Z`` and ``Z^T A Z`` are formed from the new
    matrix); this one costs one pass over the rows instead of :func:`aggregate`'s greedy pass.
    """
    n = unknown.shape[0]
    for i in range(n):
        if agg[i] >= 0 and (not unknown[i] or row_len[i] == 0):
            agg[i] = -1
    for i in range(n):
        if not unknown[i] or agg[i] >= 0 or row_len[i] == 0:
            continue
        best = -1
        strongest = 0.0
        for k in range(start[i], start[i] + row_len[i]):
            c = agg[col[k]]
            if c >= 0 and -val[k] > strongest:
                strongest = -val[k]
                best = c
        agg[i] = best if best >= 0 else n + i  # a new aggregate, numbered below
    # renumber: the aggregates in the order of their lowest member
    na = 0
    number = np.full(2 * n, -1, np.int64)
    for i in range(n):
        c = agg[i]
        if c < 0:
            continue
        if number[c] < 0:
            number[c] = na
            na += 1
        agg[i] = number[c]
    return na


@numba.njit(cache=True)
def _members_unknown(agg, unknown):
    """Whether every particle in an aggregate (``agg >= 0``) is an unknown."""
    for i in range(agg.shape[0]):
        if agg[i] >= 0 and not unknown[i]:
            return False
    return True


@numba.njit(parallel=True, cache=True)
def _copy_rows(start, row_len, col, val, ext_start, ext_col, ext_val):
    """Copy the ``A`` entries of every row to ``ext_start[i]`` of the solver's own arrays."""
    for i in prange(row_len.shape[0]):
        s = start[i]
        out = ext_start[i]
        for q in range(row_len[i]):
            ext_col[out + q] = col[s + q]
            ext_val[out + q] = val[s + q]


@numba.njit(inline="always")
def _az_row(i, diag, start, row_len, col, val, agg, mk, base, end, ext_col, ext_val):
    """Row ``i`` of ``A Z`` at ``ext_col/ext_val[base:]`` (column ``n + c`` for aggregate
    ``c``): ``sum_{j in aggregate c} a_ij`` for each aggregate the row touches, the diagonal
    included.  Returns the number of entries, or -1 if they would pass ``end``.  ``mk[c]`` is
    the slot of aggregate ``c`` during the row (-1 before and after)."""
    n = diag.shape[0]
    m = 0
    fits = True
    if agg[i] >= 0:
        if base < end:
            ext_col[base] = n + agg[i]
            ext_val[base] = diag[i]
            mk[agg[i]] = base
            m = 1
        else:
            fits = False
    for k in range(start[i], start[i] + row_len[i]):
        if not fits:
            break
        c = agg[col[k]]
        if c < 0:
            continue
        q = mk[c]
        if q >= 0:
            ext_val[q] += val[k]
        elif base + m < end:
            q = base + m
            mk[c] = q
            ext_col[q] = n + c
            ext_val[q] = val[k]
            m += 1
        else:
            fits = False
    for q in range(base, base + m):
        mk[ext_col[q] - n] = -1
    return m if fits else -1


@numba.njit(parallel=True, cache=True)
def _coarse_rows(
    diag, start, row_len, col, val, agg, marker, ext_start, ext_end, ext_col, ext_val, az_len
):
    """Rows of ``A Z`` (:func:`_az_row`) right after the ``A`` entries of each extended row,
    so that one pass over ``ext_start[i] .. + row_len[i] + az_len[i]`` applies ``A z - A Z y``
    to ``[z; -y]``.  A row whose entries would pass ``ext_end[i]`` gets ``az_len[i] = -1``;
    returns the number of such rows.  ``marker`` is a (threads, n_aggregates) scratch of -1."""
    short = 0
    for i in prange(diag.shape[0]):
        mk = marker[numba.get_thread_id()]
        base = ext_start[i] + row_len[i]
        m = _az_row(i, diag, start, row_len, col, val, agg, mk, base, ext_end[i], ext_col, ext_val)
        az_len[i] = m
        if m < 0:
            short += 1
    return short


@numba.njit(cache=True)
def _overflow_rows(diag, start, row_len, col, val, agg, marker, az_len, row_start):
    """Move the rows that :func:`_coarse_rows` left short (``az_len < 0``) to the spare tail
    of the caller's arrays (after ``start[n]``), ``A`` entries then ``A Z``, and point
    ``row_start`` at them (it holds ``start`` for the other rows).  Returns False if the tail is
    too small."""
    n = diag.shape[0]
    cursor = start[n]
    end = col.shape[0]
    mk = marker[0]
    for i in range(n):
        row_start[i] = start[i]
    for i in range(n):
        if az_len[i] >= 0:
            continue
        if cursor + row_len[i] > end:
            return False
        for q in range(row_len[i]):
            col[cursor + q] = col[start[i] + q]
            val[cursor + q] = val[start[i] + q]
        m = _az_row(i, diag, start, row_len, col, val, agg, mk, cursor + row_len[i], end, col, val)
        if m < 0:
            return False
        row_start[i] = cursor
        az_len[i] = m
        cursor += row_len[i] + m
    return True


@numba.njit(cache=True)
def _coarse_envelope(agg, ext_start, row_len, az_len, ext_col, first, env_ptr):
    """Envelope of ``E = Z^T A Z``: ``first[I]``, the lowest aggregate coupled to aggregate
    ``I``, and ``env_ptr`` (row ``I`` of the factor at ``env[env_ptr[I] : env_ptr[I + 1]]``);
    returns the envelope size.  Aggregates are numbered in particle order, so ``E`` is banded."""
    n = agg.shape[0]
    na = first.shape[0]
    for c in range(na):
        first[c] = c
    for i in range(n):
        big = agg[i]
        if big < 0:
            continue
        for q in range(ext_start[i] + row_len[i], ext_start[i] + row_len[i] + az_len[i]):
            first[big] = min(first[big], ext_col[q] - n)
    env_ptr[0] = 0
    for c in range(na):
        env_ptr[c + 1] = env_ptr[c] + c - first[c] + 1
    return env_ptr[na]


@numba.njit(cache=True)
def _coarse_matrix(
    agg,
    ext_start,
    row_len,
    az_len,
    ext_col,
    ext_val,
    first,
    env_ptr,
    env,
    azt_ptr,
    azt_row,
    azt_val,
):
    """``(A Z)^T`` by coarse rows and the Cholesky factor of ``E = Z^T A Z`` in the envelope
    of :func:`_coarse_envelope`; returns False if ``E`` is not numerically positive definite."""
    n = agg.shape[0]
    na = first.shape[0]
    azt_ptr[:] = 0
    for i in range(n):
        for q in range(ext_start[i] + row_len[i], ext_start[i] + row_len[i] + az_len[i]):
            azt_ptr[ext_col[q] - n + 1] += 1
    for c in range(na):
        azt_ptr[c + 1] += azt_ptr[c]
    env[:] = 0.0
    for i in range(n):
        big = agg[i]
        base = env_ptr[big] - first[big] if big >= 0 else 0
        for q in range(ext_start[i] + row_len[i], ext_start[i] + row_len[i] + az_len[i]):
            c = ext_col[q] - n
            v = ext_val[q]
            slot = azt_ptr[c]  # the cursor of coarse row c; shifted back below
            azt_row[slot] = i
            azt_val[slot] = v
            azt_ptr[c] = slot + 1
            if 0 <= big and c <= big:
                env[base + c] += v
    for c in range(na, 0, -1):
        azt_ptr[c] = azt_ptr[c - 1]
    azt_ptr[0] = 0
    # envelope Cholesky, row by row: fill-in stays inside the envelope
    for big in range(na):
        fi = first[big]
        bi = env_ptr[big] - fi
        for c in range(fi, big):
            fc = first[c]
            bc = env_ptr[c] - fc
            s = env[bi + c]
            for k in range(max(fi, fc), c):
                s -= env[bi + k] * env[bc + k]
            env[bi + c] = s / env[bc + c]
        s = env[bi + big]
        for k in range(fi, big):
            s -= env[bi + k] * env[bi + k]
        if not s > 0.0:
            return False
        env[bi + big] = np.sqrt(s)
    return True


@numba.njit(cache=True)
def _coarse_solve(first, env_ptr, env, g):
    """Solve ``E y = g`` in place with the envelope Cholesky factor of ``E``."""
    na = g.shape[0]
    for big in range(na):
        fi = first[big]
        bi = env_ptr[big] - fi
        s = g[big]
        for k in range(fi, big):
            s -= env[bi + k] * g[k]
        g[big] = s / env[bi + big]
    for big in range(na - 1, -1, -1):
        fi = first[big]
        bi = env_ptr[big] - fi
        y = g[big] / env[bi + big]
        g[big] = y
        for k in range(fi, big):
            g[k] -= env[bi + k] * y


@numba.njit(parallel=True, cache=True)
def _restrict(azt_ptr, azt_row, azt_val, z, g):
    """``g = (A Z)^T z``, by coarse rows (each sum in the same order on any thread count)."""
    for c in prange(g.shape[0]):
        s = 0.0
        for q in range(azt_ptr[c], azt_ptr[c + 1]):
            s += azt_val[q] * z[azt_row[q]]
        g[c] = s
