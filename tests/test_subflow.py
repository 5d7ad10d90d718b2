"""The sub-flow kernels (eqs. 8-11) on regular and disordered lattices, and what the method writes.

These tests pin down the discrete operators, the surface band, the runaway reset, the sub-flow
tolerance and the outputs; the method's behaviour in whole runs is tested in
test_subflow_hydrostatic.py and test_subflow_dambreak.py.
"""

import numpy as np
import pytest
from conftest import L0, RE_LAP, RE_SMALL

import solver
from solver import pressure, subflow
from solver.kinds import FLUID
from solver.neighbours import neighbour_list
from solver.scene import load_scene
from solver.simulation import Simulation

RE = RE_SMALL


@pytest.mark.parametrize("local", [False, True])
def test_divergence_eq9_exact_for_linear_velocity(lattice, local):
    position, kind, start, index, interior, c = lattice
    x, y = position.T
    velocity = np.column_stack([1.5 * x - 0.2 * y + 0.1, 0.7 * x + 0.5 * y])
    unknown = np.ones(len(position), bool)
    density, dt = 1000.0, 1e-3
    rhs = _system(position, velocity, kind, unknown, start, index, c, local, False)[0]
    # rhs = -rho D / dt with D = 1.5 + 0.5
    assert np.allclose(rhs[interior], -density * 2.0 / dt, rtol=1e-10)


@pytest.mark.parametrize("upwind", [False, True])
def test_predict_eq8_convection_of_a_linear_field(lattice, upwind):
    position, kind, start, index, interior, c = lattice
    x, y = position.T
    velocity_ale = np.column_stack([0.3 * x + 0.1 * y, -0.2 * x + 0.4 * y])
    node_velocity = velocity_ale - np.array([0.05, -0.02])  # relative velocity (0.05, -0.02)
    out = np.zeros_like(velocity_ale)
    dt, gy = 1e-3, -9.81
    coef = 4.0 / (c.lambda_laplacian * c.n0_laplacian)
    subflow.predict(
        position,
        velocity_ale,
        node_velocity,
        kind,
        start,
        index,
        RE,
        RE_LAP,
        coef,
        1e-6,
        np.tile([0.0, gy], (len(position), 1)),
        dt,
        True,
        upwind,
        out,
    )
    # (rel . grad) u = (0.05 * 0.3 - 0.02 * 0.1, 0.05 * -0.2 - 0.02 * 0.4); lap u = 0
    conv = np.array([0.05 * 0.3 - 0.02 * 0.1, 0.05 * -0.2 - 0.02 * 0.4])
    expected = velocity_ale[interior] + dt * (-conv + np.array([0.0, gy]))
    assert np.allclose(out[interior], expected, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("use_minimum", [False, True])
def test_projection_eq11_with_linear_pressure(lattice, use_minimum):
    position, kind, start, index, interior, c = lattice
    pressure = 1000.0 * 9.81 * (1.0 - position[:, 1])
    velocity_star = np.zeros_like(position)
    out = np.zeros_like(position)
    dt = 1e-3
    subflow.project(
        position,
        velocity_star,
        kind,
        pressure,
        start,
        index,
        RE,
        c.n0_gradient,
        False,
        use_minimum,
        False,
        1000.0,
        dt,
        out,
    )
    # -dt/rho grad P = (0, +9.81 dt): the hydrostatic gradient balances gravity exactly
    assert np.allclose(out[interior], [0.0, 9.81 * dt], rtol=1e-10, atol=1e-14)


def test_surface_particles_follow_the_particle_velocity(lattice):
    position, kind, start, index, interior, c = lattice
    unknown = np.ones(len(position), bool)
    band = np.zeros(len(position), bool)
    tied = _band(position, kind, unknown, start, index, 0.2, band, c)
    edge = np.any((position < 1.5 * L0) | (position > 28.5 * L0), axis=1)
    assert np.all(band[edge])  # one-sided neighbourhoods
    assert not np.any(band[interior])  # full neighbourhoods keep u_ALE
    assert tied >= edge.sum()
    # in a run with surface_velocity: particle, the band carries the particle velocity
    sim = Simulation(
        load_scene(
            "dambreak",
            [
                "method=subflow",
                "subflow.surface_velocity=particle",
                "resolution.l0=0.012",
                "time.end=0.03",
                "time.output_interval=0.01",
                "snapshots=[]",
            ],
        )
    )
    sim.run()
    band = sim.method.surface_band
    assert sim.method.surface_tied == band.sum() > 0
    assert np.array_equal(sim.method.velocity_ale[band], sim.velocity[band])


def _tiny(method, *overrides):
    return load_scene(
        "dambreak",
        [
            f"method={method}",
            "resolution.l0=0.012",
            "time.end=0.03",
            "time.output_interval=0.01",
            "snapshots=[0.02]",
            *overrides,
        ],
    )


def test_subflow_tolerance_changes_the_sub_flow_solve_only():
    tight, loose = (
        solver.run(_tiny("subflow", f"subflow.tolerance={tol}")) for tol in ("1.0e-10", "1.0e-3")
    )
    # the sub-flow moves no particle: the MPS side of the run is bit for bit the same
    assert np.array_equal(tight.pressure_mps, loose.pressure_mps)
    assert np.array_equal(tight.particle_x, loose.particle_x)
    assert loose.subflow_iterations[1:].mean() < tight.subflow_iterations[1:].mean()
    # P1 is still dry at 0.03 s: compare P_ALE over the particles of the snapshot
    change = np.abs(loose.particle_pressure - tight.particle_pressure).max()
    assert 0.0 < change <= 0.01 * np.abs(tight.particle_pressure).max()
    # unset, it follows the MPS solve's tolerance
    assert Simulation(_tiny("subflow", "subflow.tolerance=null")).method.subflow_tolerance == 1.0e-8


def test_original_allocates_nothing_for_the_subflow():
    sim = Simulation(_tiny("original"))
    assert not hasattr(sim.method, "velocity_ale") and not hasattr(sim.method, "pressure_ale")
    ds = solver.run(_tiny("original"))
    assert "pressure_mps" not in ds and "subflow_iterations" not in ds


def test_subflow_writes_both_pressures():
    ds = solver.run(_tiny("subflow"))
    assert ds.attrs["method"] == "subflow"
    assert ds.pressure_mps.dims == ("time", "probe") and ds.pressure_mps.attrs["units"] == "Pa"
    assert ds.particle_pressure_mps.dims == ("snapshot", "particle")
    assert "subflow_velocity_deviation" in ds


@pytest.fixture
def disordered(lattice):
    """The lattice of ``lattice`` with every particle displaced by up to 0.15 l0 (seeded)."""
    position, kind, _, _, interior, c = lattice
    rng = np.random.default_rng(7)
    moved = position + rng.uniform(-0.15, 0.15, position.shape) * L0
    start, index = neighbour_list(moved, kind, RE_LAP + 0.5 * L0)
    return moved, kind, start, index, interior, c


def _system(position, velocity, kind, unknown, start, index, c, local, corrected, limit=0.1):
    """subflow.pressure_system at rho = 1000 kg/m3, dt = 1 ms: (rhs, band, count, matrix rows)."""
    n = len(position)
    rhs, band, diag, row_len = np.zeros(n), np.zeros(n, bool), np.zeros(n), np.zeros(n, np.int64)
    col, val = np.zeros(len(index), np.int32), np.zeros(len(index))
    coef = 4.0 / (c.lambda_laplacian * c.n0_laplacian)
    count = subflow.pressure_system(
        position, velocity, kind, unknown, start, index, start, index, RE, c.n0_gradient, local,
        corrected,
        1000.0, 1e-3, limit, RE_LAP, coef, 2.0, rhs, band, diag, row_len, col, val,
    )  # fmt: skip
    return rhs, band, count, (diag, row_len, col, val)


def _source(position, velocity, kind, start, index, c, corrected):
    unknown = np.ones(len(position), bool)
    rhs = _system(position, velocity, kind, unknown, start, index, c, False, corrected)[0]
    return -rhs * 1e-3 / 1000.0  # D_i


def _band(position, kind, unknown, start, index, limit, band, c):
    """The free-surface band that subflow.pressure_system marks; returns its size."""
    velocity = np.zeros((len(position), 2))
    _, marked, count, _ = _system(
        position, velocity, kind, unknown, start, index, c, False, True, limit
    )
    band[:] = marked
    return count


def test_pressure_system_writes_the_rows_of_assemble_poisson(disordered):
    position, kind, start, index, interior, c = disordered
    n = len(position)
    unknown = np.ones(n, bool)
    unknown[::5] = False
    velocity = np.zeros((n, 2))
    _, _, _, (diag, row_len, col, val) = _system(
        position, velocity, kind, unknown, start, index, c, False, True
    )
    expected = np.zeros(n), np.zeros(n, np.int64), np.zeros(len(index), np.int32)
    expected_val = np.zeros(len(index))
    coef = 4.0 / (c.lambda_laplacian * c.n0_laplacian)
    pressure.assemble_poisson(
        position, kind, unknown, start, index, RE_LAP, coef, 2.0, *expected, expected_val
    )
    assert np.allclose(diag, expected[0], rtol=1e-13) and np.array_equal(row_len, expected[1])
    for i in range(n):
        entries = slice(start[i], start[i] + row_len[i])
        assert np.array_equal(col[entries], expected[2][entries])
        assert np.array_equal(val[entries], expected_val[entries])
    assert row_len[interior & unknown].min() > 0


def _project(position, pressure, kind, start, index, c, corrected):
    out = np.zeros_like(position)
    subflow.project(
        position, np.zeros_like(position), kind, pressure, start, index, RE, c.n0_gradient,
        False, False, corrected, 1000.0, 1e-3, out,
    )  # fmt: skip
    return -out * 1000.0 / 1e-3  # grad P_i


def test_corrected_operators_exact_for_linear_fields_on_a_disordered_lattice(disordered):
    position, kind, start, index, interior, c = disordered
    x, y = position.T
    velocity = np.column_stack([1.5 * x + 0.2 * y, -0.7 * x + 0.5 * y])
    pressure = 3.0e4 * x - 9810.0 * y
    divergence = _source(position, velocity, kind, start, index, c, True)
    gradient = _project(position, pressure, kind, start, index, c, True)
    # exact everywhere the neighbourhood spans the plane, edges included
    assert np.allclose(divergence, 2.0, rtol=1e-9)
    assert np.allclose(gradient, [3.0e4, -9810.0], rtol=1e-9)
    # the printed eqs. (9) and (1) are not: this is what the correction is for
    printed_div = _source(position, velocity, kind, start, index, c, False)
    printed_grad = _project(position, pressure, kind, start, index, c, False)
    assert np.abs(printed_div[interior] - 2.0).max() > 0.05
    assert np.abs(printed_grad[interior, 1] + 9810.0).max() > 0.05 * 9810.0


def test_corrected_operators_equal_printed_ones_on_a_regular_lattice(lattice):
    position, kind, start, index, interior, c = lattice
    x, y = position.T
    velocity = np.column_stack([1.5 * x + 0.2 * y, -0.7 * x + 0.5 * y])
    pressure = 3.0e4 * x - 9810.0 * y
    for corrected in (False, True):
        assert np.allclose(
            _source(position, velocity, kind, start, index, c, corrected)[interior], 2.0
        )
        assert np.allclose(
            _project(position, pressure, kind, start, index, c, corrected)[interior],
            [3.0e4, -9810.0],
        )


def test_band_of_the_source_pass_is_the_asymmetry_criterion(disordered):
    position, kind, start, index, interior, c = disordered
    n = len(position)
    unknown = np.ones(n, bool)
    unknown[::7] = False  # Dirichlet particles are in the band whatever their neighbourhood
    band = np.zeros(n, bool)
    count = _band(position, kind, unknown, start, index, 0.1, band, c)
    fluid = kind == FLUID
    expected = fluid & (
        ~unknown
        | np.array([subflow.asymmetry(position, kind, start, index, RE, i) > 0.1 for i in range(n)])
    )
    assert np.array_equal(band, expected)
    assert count == expected.sum()
    assert 0 < np.count_nonzero(band & unknown) < np.count_nonzero(fluid & unknown)


def test_surface_band_takes_the_velocity_of_the_fluid_inside(lattice):
    position, kind, start, index, interior, c = lattice
    n = len(position)
    unknown = np.ones(n, bool)
    top = position[:, 1] > 29 * L0  # the last row: Dirichlet
    unknown[top] = False
    band = np.zeros(n, bool)
    count = _band(position, kind, unknown, start, index, 0.1, band, c)
    edge = np.any((position < 1.5 * L0) | (position > 28.5 * L0), axis=1)
    assert np.all(band[top]) and np.all(band[edge]) and not np.any(band[interior])
    assert count == band.sum()
    velocity_ale = np.zeros((n, 2))
    velocity_ale[~band] = [0.3, -0.1]  # inside: a uniform flow
    velocity = np.full((n, 2), 5.0)  # the particle velocity, used only without inner neighbours
    subflow.extrapolate_band(position, velocity_ale, velocity, kind, band, start, index, RE_LAP)
    assert np.allclose(velocity_ale[kind == FLUID], [0.3, -0.1])
    # an isolated drop: no fluid neighbour outside the band, so it takes the particle velocity
    velocity_ale[:] = 0.0
    everything = np.ones(n, bool)
    subflow.extrapolate_band(
        position, velocity_ale, velocity, kind, everything, start, index, RE_LAP
    )
    assert np.all(velocity_ale == 5.0)


def test_runaway_sub_flow_velocities_are_reset_to_the_particle_velocity():
    kind = np.array([FLUID, FLUID, FLUID, 1], np.int8)
    velocity = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    velocity_ale = np.array([[1.5, 0.0], [3.1, 0.0], [0.0, -2.0], [9.0, 9.0]])
    count = subflow.reset_runaways(velocity_ale, velocity, kind, 2.0, False)
    assert count == 1  # only |u_ALE - u| = 2.1 > 2; exactly 2.0 stays, walls are left alone
    assert np.array_equal(velocity_ale, [[1.5, 0.0], [1.0, 0.0], [0.0, -2.0], [9.0, 9.0]])


def test_relaxation_moves_the_sub_flow_towards_the_particles_by_the_factor():
    kind = np.array([FLUID, FLUID, 1], np.int8)
    velocity = np.array([[1.0, 2.0], [-1.0, 0.0], [5.0, 5.0]])
    velocity_ale = np.array([[0.0, 0.0], [1.0, 4.0], [9.0, 9.0]])
    subflow.relax_towards_particles(velocity_ale, velocity, kind, 0.25)
    # a quarter of the way to u; wall particles keep the wall velocity
    assert np.array_equal(velocity_ale, [[0.25, 0.5], [0.5, 3.0], [9.0, 9.0]])


def test_momentum_relaxation_moves_only_the_mean_of_the_sub_flow():
    kind = np.array([FLUID, FLUID, FLUID, 1], np.int8)
    velocity = np.array([[1.0, 2.0], [-1.0, 0.0], [3.0, 1.0], [5.0, 5.0]])
    velocity_ale = np.array([[0.0, 0.0], [1.0, 4.0], [-4.0, -1.0], [9.0, 9.0]])
    before = velocity_ale.copy()
    shift = subflow.relax_mean_towards_particles(velocity_ale, velocity, kind, 0.25)
    fluid = kind == FLUID
    # the fluid mean of u_ALE moves a quarter of the way to that of u: (1, 1) - (-1, 1) = (2, 0)
    np.testing.assert_allclose(shift, [0.5, 0.0])
    np.testing.assert_allclose(
        velocity_ale[fluid].mean(axis=0),
        before[fluid].mean(axis=0) + 0.25 * (velocity - before)[fluid].mean(axis=0),
    )
    # every particle gets the same correction, so the sub-flow's own shape is kept
    np.testing.assert_allclose(velocity_ale[fluid] - before[fluid], [[0.5, 0.0]] * 3)
    assert np.array_equal(velocity_ale[3], [9.0, 9.0])  # wall particles keep the wall velocity


def test_smoothed_relaxation_keeps_a_linear_flow_and_averages_the_jitter(lattice):
    position, kind, start, index, interior, c = lattice
    x, y = position.T
    linear = np.column_stack([0.4 * x - 0.3 * y + 0.1, 0.2 * x + 0.5 * y - 0.05])
    # a checkerboard of +-0.01 m/s on top: the particle-scale jitter of the MPS particles
    sign = (-1.0) ** (np.round(x / L0 - 0.5) + np.round(y / L0 - 0.5))
    jitter = 0.01 * np.column_stack([sign, -sign])
    velocity_ale = np.zeros_like(linear)
    scratch = np.empty_like(linear)
    none = np.zeros(len(position), np.bool_)
    subflow.relax_towards_smoothed_particles(
        position, velocity_ale, linear, kind, none, start, index, RE, 0.5, scratch
    )
    # a symmetric neighbourhood's weighted mean of a linear field is its centre value
    np.testing.assert_allclose(velocity_ale[interior], 0.5 * linear[interior], atol=1e-12)
    velocity_ale[:] = 0.0
    subflow.relax_towards_smoothed_particles(
        position, velocity_ale, linear + jitter, kind, none, start, index, RE, 1.0, scratch
    )
    # within re = 2.1 l0: 4 neighbours at l0 of the other sign, 4 at sqrt(2) l0 and 4 at 2 l0
    # of the same sign, so the checkerboard is left times -(w1 - w2 - w4) / (w1 + w2 + w4)
    w1, w2, w4 = (RE / (r * L0) - 1.0 for r in (1.0, np.sqrt(2.0), 2.0))
    left = -(w1 - w2 - w4) / (w1 + w2 + w4)  # -0.346
    np.testing.assert_allclose(
        velocity_ale[interior], (linear + left * jitter)[interior], rtol=0, atol=1e-12
    )


def test_momentum_relaxation_changes_the_sub_flow_only():
    relaxed = solver.run(
        _tiny("subflow", "subflow.relaxation_time=1.0e-9", "subflow.relaxation=momentum")
    )
    paper = solver.run(_tiny("subflow"))
    assert np.array_equal(relaxed.particle_x, paper.particle_x)
    assert np.array_equal(relaxed.pressure_mps, paper.pressure_mps)
    assert float(np.abs(relaxed.particle_pressure - paper.particle_pressure).max()) > 0.0


def test_relaxation_shorter_than_a_step_is_a_resync_every_step():
    """min(dt / tau, 1) = 1: u_ALE = u^n before eq. (8), what resync_interval = 1 does; and the
    relaxation changes the sub-flow only, never a particle.  (u_ALE + (u - u_ALE) is u to
    round-off, not bit for bit: P_ALE agrees to 3e-13 Pa of 1.4 kPa, against 1.2 kPa of
    difference from the paper's sub-flow.)"""
    relaxed = solver.run(_tiny("subflow", "subflow.relaxation_time=1.0e-9"))
    resynced = solver.run(_tiny("subflow", "subflow.resync_interval=1"))
    paper = solver.run(_tiny("subflow"))
    scale = float(np.abs(resynced.particle_pressure).max())
    np.testing.assert_allclose(
        relaxed.particle_pressure, resynced.particle_pressure, atol=1e-9 * scale
    )
    assert np.array_equal(relaxed.particle_x, paper.particle_x)
    assert np.array_equal(relaxed.pressure_mps, paper.pressure_mps)
    assert float(np.abs(relaxed.particle_pressure - paper.particle_pressure).max()) > 0.1 * scale


def test_a_sub_flow_stopped_at_a_wall_is_not_a_runaway():
    kind = np.full(4, FLUID, np.int8)
    velocity = np.array([[3.0, 0.0], [3.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    # stopped, reversed at the particle's speed, faster by 2.5, faster by exactly 2 (sideways)
    velocity_ale = np.array([[0.0, 0.0], [-3.0, 0.0], [3.5, 0.0], [0.0, 3.0]])
    before = velocity_ale.copy()
    assert subflow.reset_runaways(velocity_ale.copy(), velocity, kind, 2.0, False) == 3
    count = subflow.reset_runaways(velocity_ale, velocity, kind, 2.0, True)
    assert count == 1  # speed 3.5 > 1 + 2 only; the stopped and reversed ones keep u_ALE
    assert np.array_equal(velocity_ale[[0, 1, 3]], before[[0, 1, 3]])
    assert np.array_equal(velocity_ale[2], velocity[2])


def test_holes_in_the_bulk_rejoin_the_unknowns_but_the_surface_stays_dirichlet(lattice):
    position, kind, start, index, interior, c = lattice
    n = len(position)
    number_density = np.full(n, c.n0_number_density)
    unknown = np.ones(n, bool)
    top = position[:, 1] > 29 * L0  # the free surface: open space above
    hole = np.flatnonzero(interior)[len(np.flatnonzero(interior)) // 2]  # a bulk particle
    spray = np.flatnonzero(interior)[0]  # nearly empty neighbourhood: stays on the surface
    unknown[top] = unknown[hole] = unknown[spray] = False
    number_density[top] = 0.95 * c.n0_number_density  # dense enough: the cone decides
    number_density[hole] = 0.95 * c.n0_number_density
    number_density[spray] = 0.3 * c.n0_number_density
    out = np.zeros(n, bool)
    count = subflow.surface_set(
        position, kind, unknown, number_density, 0.9 * c.n0_number_density, start, index, RE,
        np.cos(np.radians(45.0)), out,
    )  # fmt: skip
    assert out[hole] and count == 1
    assert not np.any(out[top]) and not out[spray]
    assert np.all(out[unknown])


def test_pressure_history_enters_the_right_hand_side_of_the_unknowns_only():
    rhs = np.array([1.0, 2.0, 0.0])
    pressure = np.array([10.0, 20.0, 30.0])
    subflow.add_pressure_history(rhs, pressure, np.array([True, False, True]), 0.5)
    assert np.array_equal(rhs, [6.0, 2.0, 15.0])  # a Dirichlet row keeps P_ALE = 0


def test_sound_speed_changes_the_sub_flow_only_and_not_its_first_step():
    incompressible, compressible = (
        Simulation(_tiny("subflow", f"subflow.sound_speed={c}")) for c in (0, 4)
    )
    for sim in (incompressible, compressible):
        sim._start()
    t = 0.0
    for k in range(30):
        dt = incompressible.next_dt(0.0)
        for sim in (incompressible, compressible):
            sim.step(t, dt, dict(sim.loop.timers))
        same = np.array_equal(incompressible.method.pressure_ale, compressible.method.pressure_ale)
        # from t = 0 there is no P_ALE history: the first step is the incompressible one
        assert same == (k == 0)
        assert np.array_equal(incompressible.position, compressible.position)
        assert np.array_equal(incompressible.pressure, compressible.pressure)
        t += dt


def _water_hammer(l0):
    """Still water whose sub-flow starts from P_ALE = 0 at t > 0 (so eq. (10) carries its
    compressibility term from the first step): the fluid falls, the floor stops it, and the
    pressure there is Joukowsky's ``rho c Delta u`` with ``Delta u = g t`` until the reflection
    from the free surface returns at ``2 H / c``.  Returns (t c / H, floor P_ALE / (rho c g t))
    for the steps up to ``H / c``."""
    scene = load_scene("hydrostatic", ["method=subflow", "time.end=1", f"resolution.l0={l0}"])
    sim = Simulation(scene)
    sim._start()
    depth = max(block["y1"] for block in scene["fluid"]["blocks"])
    c = scene["subflow"]["sound_speed"]
    rho_g = scene["fluid"]["density"] * scene["gravity"]
    t, vmax, rows = 1e-9, 0.0, []
    while t < depth / c:
        dt = sim.next_dt(vmax)
        _, _, vmax = sim.step(t, dt, dict(sim.loop.timers))
        t += dt
        x = sim.method.position_start  # the arrangement P_ALE was solved on
        floor = (sim.kind == FLUID) & (x[:, 1] < 1.01 * l0) & (np.abs(x[:, 0] - 0.15) < 0.05)
        rows.append((t * c / depth, sim.method.pressure_ale[floor].mean() / (rho_g * c * t)))
    return np.array(rows)


def test_compressible_sub_flow_stops_falling_water_with_the_water_hammer_pressure():
    # measured deficit 1 - P / (rho c g t) at t = 0.8 H / c: 0.19 at 15 mm, 0.11 at 7.5 mm,
    # 0.06 at 3.75 mm (first order in l0; the same at c dt / l0 = 0.2 instead of 0.8)
    deficit = {}
    for l0 in (0.015, 0.0075):
        rows = _water_hammer(l0)
        deficit[l0] = 1.0 - rows[np.searchsorted(rows[:, 0], 0.8), 1]
    assert 0.0 < deficit[0.0075] <= 0.15 and 0.0 < deficit[0.015] <= 0.25
    assert deficit[0.0075] <= 0.7 * deficit[0.015]  # converges with the spacing


def test_p_ale_impulse_ratio_at_a_coarse_spacing_regression():
    """Regression tier (issue 18): the P_ALE / MPS impulse ratio at P1 over periods 4-8 of the
    T = 1.3 s tank at l0 = 15 mm, both walls.  Measured on 6 realizations (the exact lattice on
    1 and 2 threads, seeds 1-4 on 1 thread): 0.70-0.81 (left 0.70, 0.74, 0.74, 0.75, 0.78, 0.80;
    right 0.73, 0.74, 0.74, 0.78, 0.79, 0.81).  The band [0.6, 0.9] holds that spread with a
    margin of about its own width; it pins the known deficit of the paper's sub-flow
    (docs/measured.md), so a change of the sub-flow that moves it must move this band with the
    measurement that justifies it."""
    period = 1.3
    ds = solver.run(
        load_scene(
            "sloshing_T1.3",
            [
                "resolution.l0=0.015",
                "method=subflow",
                f"time.end={8 * period}",
                "time.output_interval=0.001",
                "snapshots=[]",
            ],
        )
    )
    assert ds.attrs["status"] == "completed"
    t = ds.time.values
    analysed = (t >= 3 * period) & (t < 8 * period)
    for probe in ("P1_left", "P1_right"):
        ale = np.trapezoid(ds.pressure.sel(probe=probe).values[analysed], t[analysed])
        mps = np.trapezoid(ds.pressure_mps.sel(probe=probe).values[analysed], t[analysed])
        assert 0.6 < ale / mps < 0.9, (probe, ale / mps)
