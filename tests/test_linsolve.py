"""The linear-solver interface of the pressure equation (solver.pressure.linsolve) and the
source-term registry of eq. (6) (solver.pressure.sources)."""

import numpy as np
import pytest

from solver.pressure import linsolve, sources
from solver.pressure.linsolve import SOLVER_SCHEMA, SOLVERS, LinearSolver, make_solver
from solver.scene import SCENE_SCHEMA


def _poisson_2d(nx=9, ny=7, slack=3, dirichlet_row=True):
    """The 5-point ``-laplacian`` on an ``nx`` x ``ny`` grid in the project's row format.

    The values beyond the grid edge are zero (the edge rows keep the diagonal 4 with fewer
    neighbours), so the matrix is SPD.  Each row has ``slack`` unused slots after its entries, as
    a neighbour list leaves them.  With ``dirichlet_row`` the top grid row is Dirichlet: identity
    rows, not unknowns, which the solution must leave at 0.
    """
    n = nx * ny
    unknown = np.ones(n, np.bool_)
    if dirichlet_row:
        unknown[(ny - 1) * nx :] = False
    diag = np.ones(n)
    start = np.arange(0, (4 + slack) * n + 1, 4 + slack, dtype=np.int64)
    row_len = np.zeros(n, np.int64)
    col = np.zeros(start[n], np.int32)
    val = np.zeros(start[n])
    for j in range(ny):
        for i in range(nx):
            row = j * nx + i
            if not unknown[row]:
                continue
            diag[row] = 4.0
            m = start[row]
            for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                ii, jj = i + di, j + dj
                if 0 <= ii < nx and 0 <= jj < ny and unknown[jj * nx + ii]:
                    col[m] = jj * nx + ii
                    val[m] = -1.0
                    m += 1
            row_len[row] = m - start[row]
    return diag, start, row_len, col, val, unknown


def _product(diag, start, row_len, col, val, x):
    """``A x`` in the row format."""
    out = diag * x
    for i in range(len(diag)):
        for k in range(start[i], start[i] + row_len[i]):
            out[i] += val[k] * x[col[k]]
    return out


def test_every_registered_solver_implements_the_interface():
    for name, solver in SOLVERS.items():
        assert issubclass(solver, LinearSolver)
        assert solver.name == name
        assert isinstance(make_solver(name, 4), solver)


def test_no_registered_solver_subclasses_another():
    for name, solver in SOLVERS.items():
        for other_name, other in SOLVERS.items():
            if other_name != name:
                assert not issubclass(solver, other), f"{name} subclasses {other_name}"


def test_the_interface_is_abstract():
    with pytest.raises(TypeError):
        LinearSolver(4)


@pytest.mark.parametrize("method", list(SOLVERS))
@pytest.mark.parametrize("dirichlet_row", [True, False])
def test_solver_solves_a_2d_poisson_system_to_its_tolerance(method, dirichlet_row):
    system = _poisson_2d(dirichlet_row=dirichlet_row)
    diag, start, row_len, col, val, unknown = system
    rng = np.random.default_rng(3)
    expected = np.where(unknown, rng.normal(size=len(diag)), 0.0)
    rhs = _product(diag, start, row_len, col, val, expected)
    solver = make_solver(method, len(diag))
    solver.setup(diag, start, row_len, col, val, unknown)
    x = np.zeros(len(diag))
    tolerance = 1e-10
    iterations, residual = solver.solve(rhs, x, tolerance, 500)
    true_residual = np.linalg.norm(rhs - _product(diag, start, row_len, col, val, x))
    assert residual <= tolerance
    assert true_residual <= tolerance * np.linalg.norm(rhs) * (1 + 1e-6)
    assert 0 <= iterations <= 500
    assert np.allclose(x, expected, rtol=0.0, atol=1e-8)
    assert np.all(x[~unknown] == 0.0)


def test_an_unknown_solver_name_gives_one_line_naming_the_allowed_ones():
    with pytest.raises(ValueError) as error:
        make_solver("magic", 4)
    message = str(error.value)
    assert "\n" not in message and "magic" in message
    for name in SOLVERS:
        assert name in message


def test_solver_schema_is_the_scene_schema_piece():
    scene_piece = SCENE_SCHEMA["properties"]["pressure_solver"]["properties"]
    assert SOLVER_SCHEMA == scene_piece
    assert set(SOLVER_SCHEMA["method"]["enum"]) == set(SOLVERS)
    assert linsolve.SOLVER_SCHEMA is SOLVER_SCHEMA


def test_source_registry_and_its_schema_piece():
    assert list(sources.SOURCES) == ["paper"]
    assert sources.source_term("paper") is sources.mps_source
    schema = sources.SOURCE_SCHEMA
    assert schema["type"] == "string" and schema["default"] == "paper"
    assert schema["enum"] == list(sources.SOURCES)
    assert "\n" not in schema["description"]


def test_an_unknown_source_name_gives_one_line_naming_the_allowed_ones():
    with pytest.raises(ValueError) as error:
        sources.source_term("divergence")
    message = str(error.value)
    assert "\n" not in message and "divergence" in message and "paper" in message


def test_row_product_is_the_row_dot_product_for_even_odd_and_empty_rows():
    """``row_product`` (two partial sums) equals ``val . x[col]`` over ``[begin, end)`` to
    round-off, for rows of 0 to 7 entries, and reads nothing outside the row."""
    import numba

    from solver.pressure.linsolve.base import row_product

    @numba.njit
    def product(begin, end, col, val, x):
        return row_product(begin, end, col, val, x)

    rng = np.random.default_rng(3)
    x = rng.normal(size=20)
    col = rng.integers(0, 20, size=12).astype(np.int32)
    val = rng.normal(size=12)
    for length in range(8):
        begin = 2
        end = begin + length
        poisoned = val.copy()
        poisoned[:begin] = np.nan
        poisoned[end:] = np.nan
        expected = float(np.dot(val[begin:end], x[col[begin:end]]))
        assert product(begin, end, col, poisoned, x) == pytest.approx(expected, abs=1e-14)


def test_repaired_aggregates_partition_the_new_unknowns_and_solve_to_tolerance():
    """``keep_coarse_space="repair"``: after the unknowns change (the top row joins them, then
    leaves again), the kept aggregates cover exactly the new unknowns with rows, are numbered
    0 .. na - 1 with none empty, keep together the members that stay, and the deflated solve
    reaches its tolerance on the new system."""
    from solver.pressure.linsolve.deflated_cg import DeflatedCG

    nx, ny = 12, 10
    solver = DeflatedCG(nx * ny)
    solver.setup(*_poisson_2d(nx, ny, dirichlet_row=True))
    for dirichlet_row in (False, True):
        before = solver.agg.copy()
        system = _poisson_2d(nx, ny, dirichlet_row=dirichlet_row)
        solver.setup(*system, keep_coarse_space="repair")
        row_len, unknown, agg = system[2], system[5], solver.agg
        members = unknown & (row_len > 0)
        assert np.all(agg[members] >= 0) and np.all(agg[~members] == -1)
        assert sorted(set(agg[members].tolist())) == list(range(solver.n_aggregates))
        stayed = np.flatnonzero(members & (before >= 0))
        same_before = before[stayed][:, None] == before[stayed][None, :]
        same_after = agg[stayed][:, None] == agg[stayed][None, :]
        assert np.array_equal(same_before, same_after)
        assert solver.deflate
        rhs = np.where(unknown, 1.0, 0.0)
        x = np.zeros(nx * ny)
        _, residual = solver.solve(rhs, x, 1e-10, 500)
        assert residual <= 1e-10
        assert np.linalg.norm(rhs - _product(*system[:5], x)) <= 1e-9 * np.linalg.norm(rhs)
