"""The consistent projection of the sub-flow (solver.projection, ``subflow.projection:
consistent``, issue 39): its gradient against the sub-flow's own, the wall condition against
analytic pressures, its matrix against the dense ``G^T G``, and ``G^T u = 0`` after one
projection on a disordered arrangement."""

import numpy as np
import pytest

from solver import projection
from solver.kinds import FLUID, WALL
from solver.neighbours import neighbour_list
from solver.operators import NON_DUMMY, corrected_gradient_at
from solver.pressure import SOLVERS
from solver.scene import ConfigError, load_scene
from solver.simulation import Simulation

L0 = 0.01
RE = 2.1 * L0
RHO = 1000.0
G = 9.81


def _box(jitter=0.15, seed=3, nx=14, ny=10, layers=2):
    """A fluid block ``nx`` x ``ny`` on a floor and between two side walls of ``layers``
    layers, fluid positions jittered by up to ``jitter`` l0; the top fluid row is Dirichlet.
    Returns ``(position, kind, start, index, unknown)``."""
    rng = np.random.default_rng(seed)
    fluid = [((i + 0.5) * L0, (j + 0.5) * L0) for i in range(nx) for j in range(ny)]
    fluid = np.array(fluid) + rng.uniform(-jitter, jitter, (nx * ny, 2)) * L0
    walls = []
    for lay in range(layers):
        y = -(lay + 0.5) * L0
        walls += [((i + 0.5) * L0, y) for i in range(-layers, nx + layers)]
        for j in range(ny + 2):
            walls += [(-(lay + 0.5) * L0, (j + 0.5) * L0), ((nx + lay + 0.5) * L0, (j + 0.5) * L0)]
    position = np.vstack([fluid, np.array(walls)])
    kind = np.concatenate([np.full(len(fluid), FLUID), np.full(len(walls), WALL)]).astype(np.int8)
    start, index = neighbour_list(position, kind, RE + 0.2 * L0)
    unknown = np.ones(len(position), np.bool_)
    top = np.argsort(fluid[:, 1])[-nx:]
    unknown[top] = False
    return position, kind, start, index, unknown


def _rows(position, kind, start, index, unknown, body_force):
    """``G`` of the box, raw rows folded: (ptr, length, col, gx, gy, known, total, offset,
    weight)."""
    n = len(position)
    total, offset, weight = np.zeros(n), np.zeros(n), np.zeros(index.size)
    projection.wall_extrapolation(
        position, kind, start, index, RE, body_force, RHO, total, offset, weight
    )
    bound = np.zeros(n, np.int64)
    projection.gradient_row_bound(position, kind, start, index, RE, total, weight, bound)
    ptr = np.concatenate([[0], np.cumsum(bound)])
    raw_ptr = np.zeros(n + 1, np.int64)
    entries = projection.raw_row_room(start, raw_ptr)
    raw_len, raw_col = np.zeros(n, np.int64), np.zeros(entries, np.int64)
    raw_x, raw_y = np.zeros(entries), np.zeros(entries)
    projection.raw_gradient_rows(
        position, kind, start, index, RE, 1.0, True, True, raw_ptr, raw_len, raw_col, raw_x, raw_y
    )
    length = np.zeros(n, np.int64)
    col = np.zeros(ptr[-1], np.int64)
    gx, gy = np.zeros(ptr[-1]), np.zeros(ptr[-1])
    known = np.zeros((n, 2))
    fluid_unknown = unknown & (kind == FLUID)
    projection.fold_rows(
        kind, fluid_unknown, start, index, total, offset, weight, raw_ptr, raw_len, raw_col,
        raw_x, raw_y, ptr, length, col, gx, gy, known,
    )  # fmt: skip
    return ptr, length, col, gx, gy, known, total, offset, weight


def _dense(ptr, length, col, gx, gy, n):
    dense = np.zeros((2 * n, n))
    for i in range(n):
        for m in range(ptr[i], ptr[i] + length[i]):
            dense[2 * i, col[m]] += gx[m]
            dense[2 * i + 1, col[m]] += gy[m]
    return dense


def _gravity(n):
    return np.tile([0.0, -G], (n, 1))


def test_wall_condition_reproduces_a_hydrostatic_and_a_quadratic_pressure():
    """Adami, Hu & Adams (2012) eq. 27 with the midpoint body force: exact for ``grad p = rho
    f`` with ``f`` linear in position (the translating and the rolling tank frame)."""
    position, kind, start, index, _ = _box()
    n = len(position)
    x, y = position.T
    for a, b in ((0.0, 0.0), (3.0, -2.0)):
        force = np.column_stack([a * x, b * y - G])  # f = grad(a x^2 / 2 + b y^2 / 2 - g y)
        exact = RHO * (a * x**2 / 2 + b * y**2 / 2 - G * y) + 5000.0
        total, offset, weight = np.zeros(n), np.zeros(n), np.zeros(index.size)
        projection.wall_extrapolation(
            position, kind, start, index, RE, force, RHO, total, offset, weight
        )
        pressure = np.where(kind == FLUID, exact, 0.0)
        projection.wall_pressure(kind, pressure, start, index, total, offset, weight)
        walls = (kind == WALL) & (total > 0)
        assert walls.sum() > 40
        assert np.abs(pressure[walls] - exact[walls]).max() < 1e-9 * np.abs(exact).max()
        assert np.all(pressure[(kind == WALL) & (total == 0)] == 0.0)


def test_gradient_rows_are_the_subflow_gradient_with_the_wall_condition():
    """``G P + k`` equals corrected_gradient_at (eq. 11, ``P_j - P_i``, moment-matrix
    correction) of the full pressure: Dirichlet particles at 0, walls from the wall condition."""
    position, kind, start, index, unknown = _box()
    n = len(position)
    ptr, length, col, gx, gy, known, total, offset, weight = _rows(
        position, kind, start, index, unknown, _gravity(n)
    )
    rng = np.random.default_rng(7)
    pressure = np.where((kind == FLUID) & unknown, rng.uniform(0, 3000, n), 0.0)
    projection.wall_pressure(kind, pressure, start, index, total, offset, weight)
    fluid = np.flatnonzero(kind == FLUID)
    for i in fluid:
        expected = corrected_gradient_at(
            i, position, pressure, kind, NON_DUMMY, start, index, RE, RE * RE, 1.0, True, False,
            True,
        )  # fmt: skip
        got = known[i].copy()
        for m in range(ptr[i], ptr[i] + length[i]):
            got += pressure[col[m]] * np.array([gx[m], gy[m]])
            assert (kind[col[m]] == FLUID) and unknown[col[m]]
        assert np.allclose(got, expected, rtol=1e-10, atol=1e-8 * np.abs(expected).max())


def _projection(material=False, jitter=0.15, tolerance=1e-12, solver_name="deflated_cg"):
    position, kind, start, index, unknown = _box(jitter=jitter)
    n = len(position)
    rng = np.random.default_rng(11)
    velocity_star = np.where((kind == FLUID)[:, None], rng.normal(0, 0.1, (n, 2)), 0.0)
    node_velocity = np.where((kind == FLUID)[:, None], rng.normal(0, 0.1, (n, 2)), 0.0)
    solver = projection.ConsistentProjection(n, solver_name)
    pressure = np.zeros(n)
    out = np.zeros((n, 2))
    dt = 1e-3
    iterations, residual = solver.step(
        position, kind, unknown, start, index, RE, 1.0, True, True, RE, _gravity(n), RHO, dt,
        0.0, False, velocity_star, pressure, tolerance, 2000, out, material, node_velocity,
    )  # fmt: skip
    return solver, position, kind, unknown, velocity_star, node_velocity, pressure, out, residual


@pytest.mark.parametrize("material", [False, True])
def test_one_projection_leaves_no_divergence_on_a_disordered_arrangement(material):
    """``G^T u = 0`` (``D u = 0`` with ``D = -G^T``) on every unknown after one projection of
    a random ``u*``, to the solver tolerance: the projection is exact for its own operators."""
    solver, _, kind, _, velocity_star, node_velocity, _, out, residual = _projection(material)
    n = kind.size
    before, after = np.zeros(n), np.zeros(n)
    args = (solver.unknown, solver.t_ptr, solver.t_row, solver.t_entry, solver.gx, solver.gy)
    if material:  # the surface rows carry the node velocity in both
        surface = (kind == FLUID) & ~solver.unknown
        velocity_star = velocity_star.copy()
        velocity_star[surface] = node_velocity[surface]
        assert np.array_equal(out[surface], node_velocity[surface])
    projection.divergence(*args, velocity_star, before)
    projection.divergence(*args, out, after)
    assert residual < 1e-12
    assert np.abs(before).max() > 1.0
    assert np.abs(after).max() < 1e-9 * np.abs(before).max()


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_every_pressure_solver_solves_the_consistent_system(name):
    """The matrix of (C1) is not an M-matrix (positive off-diagonal entries); each solver of
    the registry still solves it: ``G^T u = 0`` to 1e-8 of the divergence before."""
    solver, _, kind, _, velocity_star, _, _, out, _ = _projection(tolerance=1e-11, solver_name=name)
    n = kind.size
    before, after = np.zeros(n), np.zeros(n)
    args = (solver.unknown, solver.t_ptr, solver.t_row, solver.t_entry, solver.gx, solver.gy)
    projection.divergence(*args, velocity_star, before)
    projection.divergence(*args, out, after)
    assert np.any(solver.a_val > 0.0)
    assert np.abs(after).max() < 1e-8 * np.abs(before).max()


def test_normal_matrix_is_the_dense_product():
    """The assembled (C1) matrix equals ``G^T G`` over the unknowns, formed densely."""
    solver, position, kind, unknown, *_ = _projection()
    n = kind.size
    dense = _dense(solver.ptr, solver.length, solver.col, solver.gx, solver.gy, n)
    product = dense.T @ dense
    assembled = np.diag(solver.diag)
    for k in range(n):
        for m in range(solver.start[k], solver.start[k] + solver.row_len[k]):
            assembled[k, solver.a_col[m]] += solver.a_val[m]
    keep = solver.unknown
    assert keep.sum() == np.sum(unknown & (kind == FLUID))
    assert np.allclose(assembled[np.ix_(keep, keep)], product[np.ix_(keep, keep)], rtol=1e-12,
                       atol=1e-12 * np.abs(product).max())  # fmt: skip
    assert np.all(assembled[~keep][:, ~keep] == np.eye(np.sum(~keep)))


def test_a_floating_group_is_pinned_and_an_anchored_one_is_not():
    """Two blocks: one with its Dirichlet top row, one detached without any Dirichlet
    particle, whose constant pressure no gradient sees: exactly one particle of it is pinned."""
    position, kind, start, index, unknown = _box(jitter=0.0)
    drop = np.array([[0.5 + 0.01 * i, 0.5 + 0.01 * j] for i in range(3) for j in range(3)])
    position = np.vstack([position, drop])
    kind = np.concatenate([kind, np.full(9, FLUID, np.int8)])
    unknown = np.concatenate([unknown, np.ones(9, np.bool_)])
    start, index = neighbour_list(position, kind, RE + 0.2 * L0)
    n = len(position)
    fluid_unknown = unknown & (kind == FLUID)
    ptr, length, col, gx, gy, *_ = _rows(position, kind, start, index, fluid_unknown, _gravity(n))
    pinned = projection.pin_floating_groups(fluid_unknown, kind == FLUID, ptr, length, col, gx, gy)
    assert pinned == 1
    assert np.sum(~fluid_unknown[-9:]) == 1
    assert np.array_equal(fluid_unknown[:-9], unknown[:-9] & (kind[:-9] == FLUID))


def _hydrostatic_step(l0):
    scene = load_scene(
        "hydrostatic",
        [f"resolution.l0={l0}", "method=subflow", "time.end=0.0001",
         "time.output_interval=0.0001", "snapshots=[]", "subflow.projection=consistent",
         "subflow.tolerance=1e-12", "subflow.sound_speed=0", "subflow.surface_velocity=free"],
    )  # fmt: skip
    sim = Simulation(scene)
    sim.run()
    return sim


def test_resting_lattice_one_projection_leaves_round_off():
    """Issue 39 requirement 1 (its projection part): on the resting lattice one projection
    leaves |u_ALE| below 1e-6 g dt, and P_ALE is hydrostatic within 0.5 % on fluid and wall."""
    sim = _hydrostatic_step(0.02)
    method = sim.method
    fluid = sim.kind == FLUID
    dt = sim.next_dt(0.0)  # the first step's, from rest
    assert np.hypot(*method.velocity_ale[fluid].T).max() < 1e-6 * G * dt
    unknown = method.consistent.unknown
    surface = sim.position[fluid & ~unknown, 1].mean()
    hydrostatic = RHO * G * (surface - sim.position[:, 1])
    bottom = hydrostatic[fluid].max()
    error = np.abs(method.pressure_ale - hydrostatic)
    assert error[unknown].max() < 0.005 * bottom
    walls = (sim.kind == WALL) & (method.consistent.total > 0)
    assert error[walls].max() < 0.005 * bottom


@pytest.mark.parametrize("key", ["gradient_minimum_pressure", "clip_negative_pressure"])
def test_consistent_projection_refuses_a_nonlinear_gradient(key):
    with pytest.raises(ConfigError, match=f"subflow.{key}.*projection: consistent"):
        load_scene("hydrostatic", ["method=subflow", "subflow.projection=consistent",
                                   f"subflow.{key}=true"])  # fmt: skip


@pytest.mark.slow
def test_still_water_four_seconds_without_our_additions():
    """Issue 39 requirement 1 over 4 s at H/40 (about 95 s on one core): with the consistent
    projection, upwind convection and none of our additions (no sound speed, no resets, no
    band extrapolation), P_ALE averaged over [1, 4] s is within 0.5 % of rho g (h - y) (h fitted
    to the probes: measured within 0.12 %), and its temporal std is at most 1/10 of the MPS
    pressure's (measured 0.037-0.070)."""
    import solver

    ds = solver.run(
        load_scene(
            "hydrostatic",
            [
                "method=subflow",
                "time.end=4.0",
                "subflow.projection=consistent",
                "subflow.convection_scheme=upwind",
                "subflow.sound_speed=0",
                "subflow.reset_deviation=1e6",
                "subflow.surface_velocity=free",
            ],
        )  # fmt: skip
    )
    assert float(ds.time[-1]) == pytest.approx(4.0)
    settled = slice(1.0, 4.0)
    p_ale = ds.pressure.sel(time=settled)
    p_mps = ds.pressure_mps.sel(time=settled)
    y = ds.probe_y.values
    mean = p_ale.mean("time").values
    h = np.mean(y + mean / (RHO * G))
    assert np.all(np.abs(mean - RHO * G * (h - y)) <= 0.005 * RHO * G * (h - y))
    assert abs(h - 0.3) < 0.03  # the surface that is there (the column expands 2-3 %)
    assert np.all(p_ale.std("time").values <= 0.1 * p_mps.std("time").values)


def test_memory_estimate_counts_the_consistent_rows():
    """solver.cost adds the consistent projection's rows to the sub-flow's memory per particle."""
    from solver.cost import estimate_bytes, particle_count

    approximate = load_scene("dambreak", ["method=subflow"])
    consistent = load_scene("dambreak", ["method=subflow", "subflow.projection=consistent"])
    conservative = load_scene(
        "dambreak",
        ["method=subflow", "subflow.projection=consistent",
         "subflow.projection_gradient=conservative"],
    )  # fmt: skip
    particles, _ = particle_count(consistent)
    extra = estimate_bytes(consistent) - estimate_bytes(approximate)
    assert extra == pytest.approx(particles * projection.BYTES_PER_PARTICLE)
    extra = estimate_bytes(conservative) - estimate_bytes(approximate)
    assert extra == pytest.approx(particles * projection.CONSERVATIVE_BYTES_PER_PARTICLE)


def test_conservative_gradient_keeps_its_rows_and_conserves_its_columns():
    """``projection_gradient: conservative``: the raw rows stay exact for a linear pressure,
    and ``-G^T`` of a uniform flow vanishes (to the multipliers' tolerance) on the unknowns
    farther than 2.2 re from the walls, where the corrected gradient leaves ~30 1/s; the
    projection stays exact (``G^T u = 0``)."""
    from scipy.spatial import cKDTree

    position, kind, start, index, unknown = _box()
    n = len(position)
    rng = np.random.default_rng(11)
    velocity_star = np.where((kind == FLUID)[:, None], rng.normal(0, 0.1, (n, 2)), 0.0)
    uniform = np.where((kind == FLUID)[:, None], np.array([1.0, 0.0]), 0.0)
    far = cKDTree(position[kind == WALL]).query(position)[0] > 2.2 * RE
    linear = 2.0 * position[:, 0] - 3.0 * position[:, 1] + 1.0
    spread = {}
    for conservative in (False, True):
        solve = projection.ConsistentProjection(n, "deflated_cg", conservative=conservative)
        out = np.zeros((n, 2))
        solve.step(
            position, kind, unknown, start, index, RE, 1.0, True, True, RE, _gravity(n), RHO,
            1e-3, 0.0, False, velocity_star, np.zeros(n), 1e-12, 2000, out,
        )  # fmt: skip
        for i in np.flatnonzero(kind == FLUID):
            row = slice(solve.raw_ptr[i], solve.raw_ptr[i] + solve.raw_len[i])
            values = linear[solve.raw_col[row]]
            assert solve.raw_x[row] @ values == pytest.approx(2.0, abs=1e-9)
            assert solve.raw_y[row] @ values == pytest.approx(-3.0, abs=1e-9)
        args = (solve.unknown, solve.t_ptr, solve.t_row, solve.t_entry, solve.gx, solve.gy)
        divergence, after, before = np.zeros(n), np.zeros(n), np.zeros(n)
        projection.divergence(*args, uniform, divergence)
        spread[conservative] = np.sqrt(np.mean(divergence[solve.unknown & far] ** 2))
        projection.divergence(*args, velocity_star, before)
        projection.divergence(*args, out, after)
        assert np.abs(after).max() < 1e-9 * np.abs(before).max()
    assert spread[False] > 10.0
    assert spread[True] < 1e-5 * spread[False]
