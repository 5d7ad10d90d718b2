"""Pressure Poisson assembly and the linear solvers of the pressure equation (eqs. 3 and 6)."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solver import pressure
from solver.kinds import DUMMY, FLUID, WALL
from solver.neighbours import neighbour_list


def _column(nx=12, ny=16, l0=0.01):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    position = np.column_stack([(i.ravel() + 0.5) * l0, (j.ravel() + 0.5) * l0])
    kind = np.full(len(position), FLUID, np.int8)
    return position, kind


def _assemble(position, kind, unknown, re, shift=0.0, list_radius=None, spare=0):
    start, index = neighbour_list(position, kind, list_radius or re)
    n = len(position)
    diag = np.zeros(n)
    row_len = np.zeros(n, np.int64)
    col = np.zeros(len(index) + spare, np.int32)
    val = np.zeros(len(index) + spare)
    pressure.assemble_poisson(
        position, kind, unknown, start, index, re, 1.0, shift, diag, row_len, col, val
    )
    return start, row_len, col, val, diag


def _to_scipy(start, row_len, col, val, diag):
    rows, cols, vals = [], [], []
    for i in range(len(diag)):
        rows.append(i)
        cols.append(i)
        vals.append(diag[i])
        for k in range(start[i], start[i] + row_len[i]):
            rows.append(i)
            cols.append(col[k])
            vals.append(val[k])
    return sp.csr_matrix((vals, (rows, cols)), shape=(len(diag), len(diag)))


def test_matrix_is_symmetric_and_pcg_matches_direct_solve():
    position, kind = _column()
    unknown = position[:, 1] < 0.14  # the top rows are Dirichlet
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    a = _to_scipy(start, row_len, col, val, diag)
    assert abs(a - a.T).max() < 1e-12
    rng = np.random.default_rng(0)
    rhs = np.where(unknown, rng.normal(size=len(diag)), 0.0)
    x = np.zeros(len(diag))
    work = np.zeros((3, len(diag)))
    iterations, residual = pressure.pcg_jacobi(
        diag, start, row_len, col, val, rhs, unknown, x, 1e-12, 1000, work
    )
    assert residual <= 1e-12 and iterations > 0
    assert np.allclose(x, spla.spsolve(a.tocsc(), rhs), rtol=1e-8, atol=1e-10)


def test_warm_start_from_the_solution_takes_no_iteration():
    position, kind = _column()
    unknown = position[:, 1] < 0.14
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    rhs = np.where(unknown, 1.0, 0.0)
    x = np.zeros(len(diag))
    work = np.zeros((3, len(diag)))
    pressure.pcg_jacobi(diag, start, row_len, col, val, rhs, unknown, x, 1e-12, 1000, work)
    iterations, _ = pressure.pcg_jacobi(
        diag, start, row_len, col, val, rhs, unknown, x, 1e-10, 1000, work
    )
    assert iterations == 0


def test_dummy_particles_take_no_part():
    position, kind = _column()
    kind[position[:, 0] < 0.02] = DUMMY
    unknown = (kind != DUMMY) & (position[:, 1] < 0.14)
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    for i in np.flatnonzero(unknown):
        assert not np.any(kind[col[start[i] : start[i] + row_len[i]]] == DUMMY)
    assert np.all(diag[kind == DUMMY] == 1.0)


def test_free_surface_detection_threshold():
    kind = np.array([FLUID, FLUID, WALL, DUMMY], np.int8)
    density = np.array([1.0, 0.96, 0.98, 1.0])
    unknown = np.zeros(4, bool)
    count = pressure.free_surface(kind, density, 1.0, 0.97, unknown)
    assert unknown.tolist() == [True, False, True, False]
    assert count == 1


def test_isolated_group_without_dirichlet_is_pinned():
    position, kind = _column(6, 6)
    # a closed pocket: every particle unknown, no Dirichlet neighbour, no compressibility
    unknown = np.ones(len(position), bool)
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    pinned = pressure.pin_isolated_groups(unknown, diag, start, row_len, col, val)
    assert pinned == 1 and unknown.sum() == len(position) - 1
    # rebuilt with the pinned particle as Dirichlet, the system is regular and solvable
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    a = _to_scipy(start, row_len, col, val, diag).toarray()
    assert np.linalg.matrix_rank(a) == len(position)


def test_group_touching_a_dirichlet_particle_is_left_alone():
    position, kind = _column(6, 6)
    unknown = np.ones(len(position), bool)
    unknown[-1] = False
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    assert pressure.pin_isolated_groups(unknown, diag, start, row_len, col, val) == 0


def test_source_term_eq6():
    density = np.array([1.0, 1.01, 0.99])
    unknown = np.array([True, True, False])
    out = np.zeros(3)
    pressure.mps_source(density, unknown, 1.0, 1000.0, 1e-3, 0.2, out)
    assert np.allclose(out, [0.0, 0.2 * 1000.0 / 1e-6 * 0.01, 0.0])


def _dirichlet_top_system():
    position, kind = _column()
    unknown = position[:, 1] < 0.14  # the top rows are Dirichlet
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    return unknown, start, row_len, col, val, diag


def _relative_residual(a, rhs, x):
    return np.linalg.norm(rhs - a @ x) / np.linalg.norm(rhs)


@pytest.mark.parametrize("method", sorted(pressure.SOLVERS))
def test_solver_matches_direct_solve(method):
    unknown, start, row_len, col, val, diag = _dirichlet_top_system()
    a = _to_scipy(start, row_len, col, val, diag)
    rng = np.random.default_rng(0)
    rhs = np.where(unknown, rng.normal(size=len(diag)), 0.0)
    solver = pressure.make_solver(method, len(diag))
    solver.setup(diag, start, row_len, col, val, unknown)
    x = rng.normal(size=len(diag))  # a poor start, non-zero on the identity rows too
    iterations, residual = solver.solve(rhs, x, 1e-12, 1000)
    assert residual <= 1e-12
    assert iterations > 0 or method == "direct"  # a direct solve has no iterations
    # the reported residual is the true one
    assert residual == pytest.approx(_relative_residual(a, rhs, x), rel=0.01, abs=1e-15)
    assert np.allclose(x, spla.spsolve(a.tocsc(), rhs), rtol=1e-8, atol=1e-10)
    assert np.all(x[~unknown] == 0.0)


@pytest.mark.parametrize("method", sorted(pressure.SOLVERS))
def test_solver_warm_start_from_the_solution_takes_no_iteration(method):
    unknown, start, row_len, col, val, diag = _dirichlet_top_system()
    rhs = np.where(unknown, 1.0, 0.0)
    solver = pressure.make_solver(method, len(diag))
    solver.setup(diag, start, row_len, col, val, unknown)
    x = np.zeros(len(diag))
    solver.solve(rhs, x, 1e-12, 1000)
    iterations, residual = solver.solve(rhs, x, 1e-10, 1000)
    assert iterations == 0 and residual <= 1e-10


@pytest.mark.parametrize("method", sorted(pressure.SOLVERS))
def test_one_setup_serves_several_right_hand_sides(method):
    unknown, start, row_len, col, val, diag = _dirichlet_top_system()
    a = _to_scipy(start, row_len, col, val, diag)
    solver = pressure.make_solver(method, len(diag))
    solver.setup(diag, start, row_len, col, val, unknown)
    rng = np.random.default_rng(1)
    for _ in range(2):
        rhs = np.where(unknown, rng.normal(size=len(diag)), 0.0)
        x = np.zeros(len(diag))
        _, residual = solver.solve(rhs, x, 1e-10, 1000)
        assert residual <= 1e-10
        assert np.allclose(x, spla.spsolve(a.tocsc(), rhs), rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("method", sorted(pressure.SOLVERS))
def test_solver_zero_right_hand_side_gives_zero(method):
    unknown, start, row_len, col, val, diag = _dirichlet_top_system()
    solver = pressure.make_solver(method, len(diag))
    solver.setup(diag, start, row_len, col, val, unknown)
    x = np.ones(len(diag))
    assert solver.solve(np.zeros(len(diag)), x, 1e-8, 100) == (0, 0.0)
    assert np.all(x == 0.0)


def test_aggregates_cover_the_coupled_unknowns_only():
    unknown, start, row_len, col, val, diag = _dirichlet_top_system()
    n = len(diag)
    agg = np.zeros(n, np.int64)
    na = pressure.aggregate(start, row_len, col, val, unknown, 0.2, agg, np.zeros(n, np.bool_))
    coupled = unknown & (row_len > 0)
    assert np.all(agg[~coupled] == -1) and np.all(agg[coupled] >= 0)
    sizes = np.bincount(agg[coupled], minlength=na)
    assert na > 1 and sizes.min() >= 1
    # an aggregate is a connected neighbourhood: every member couples to another member
    for i in np.flatnonzero(coupled):
        members = agg[col[start[i] : start[i] + row_len[i]]] == agg[i]
        assert sizes[agg[i]] == 1 or members.any()


def test_deflation_needs_fewer_iterations_than_jacobi():
    unknown, start, row_len, col, val, diag = _dirichlet_top_system()
    rhs = np.where(unknown, 1.0, 0.0)
    counts = {}
    for method in ("jacobi_cg", "deflated_cg"):
        solver = pressure.make_solver(method, len(diag))
        solver.setup(diag, start, row_len, col, val, unknown)
        counts[method] = solver.solve(rhs, np.zeros(len(diag)), 1e-10, 1000)[0]
    assert counts["deflated_cg"] < counts["jacobi_cg"]


@pytest.mark.parametrize("method", sorted(pressure.SOLVERS))
def test_unknowns_without_unknown_neighbours(method):
    # unknowns 5 l0 apart: every row is diagonal (no aggregates; the Jacobi step is exact)
    position, kind = _column()
    i = np.rint(position / 0.01 - 0.5).astype(int)
    unknown = (i[:, 0] % 5 == 0) & (i[:, 1] % 5 == 0)
    start, row_len, col, val, diag = _assemble(position, kind, unknown, 0.04)
    assert row_len.max() == 0
    rhs = np.where(unknown, 1.0, 0.0)
    solver = pressure.make_solver(method, len(diag))
    solver.setup(diag, start, row_len, col, val, unknown)
    x = np.ones(len(diag))
    iterations, residual = solver.solve(rhs, x, 1e-12, 100)
    assert residual <= 1e-12
    assert np.allclose(x, rhs / diag)


def test_deflation_stores_a_z_in_the_row_slack_or_in_its_own_rows():
    # with a neighbour-list skin every row has unused slots after its A entries and A Z goes
    # there; without one the bulk rows are full and move, A and A Z, to the spare tail of the
    # caller's arrays; without a tail the solver keeps its own [A | A Z] copy.  All give the
    # solution (the two neighbour lists order a row's entries differently, so only to
    # round-off), and the caller's matrix entries are left as they were.
    position, kind = _column()
    unknown = position[:, 1] < 0.14
    rhs = np.where(unknown, 1.0, 0.0)
    solutions = []
    for list_radius, spare, in_place, overflow in [
        (0.045, 0, True, False),
        (0.04, 20000, True, True),
        (0.04, 0, False, True),
    ]:
        start, row_len, col, val, diag = _assemble(
            position, kind, unknown, 0.04, 0.0, list_radius, spare
        )
        entries = [
            (col[s : s + m].copy(), val[s : s + m].copy())
            for s, m in zip(start[:-1], row_len, strict=True)
        ]
        solver = pressure.make_solver("deflated_cg", len(diag))
        solver.setup(diag, start, row_len, col, val, unknown)
        assert solver.in_place is in_place and solver.deflate
        assert (solver.overflow_rows > 0) is overflow
        x = np.zeros(len(diag))
        assert solver.solve(rhs, x, 1e-12, 1000)[1] <= 1e-12
        for (c, v), s, m in zip(entries, start[:-1], row_len, strict=True):
            assert np.array_equal(col[s : s + m], c) and np.array_equal(val[s : s + m], v)
        solutions.append(x)
    assert np.allclose(solutions[0], solutions[1], rtol=1e-10, atol=0.0)
    assert np.array_equal(solutions[1], solutions[2])  # the same rows, the same arithmetic
