"""MPS operators on a regular lattice against analytic answers (eqs. 1, 2, 3, 5, 9)."""

import numpy as np
import pytest
from conftest import L0, RE_LAP, RE_SMALL

from solver import mps, operators, subflow
from solver.geometry import kernel_weight, lattice_constants
from solver.kinds import DUMMY, FLUID, WALL
from solver.neighbours import cell_sort, neighbour_list, neighbour_lists


def test_kernel_eq2():
    r = np.array([0.5, 1.0, 2.0, 2.1, 3.0]) * L0
    expected = [2.1 / 0.5 - 1, 2.1 - 1, 2.1 / 2 - 1, 0.0, 0.0]
    assert np.allclose(kernel_weight(r, RE_SMALL), expected)


def test_n0_hand_computed():
    # re = 2.1 l0: 4 neighbours at l0 (w = 1.1), 4 at sqrt(2) l0, 4 at 2 l0 (w = 0.05)
    expected = 4 * 1.1 + 4 * (2.1 / np.sqrt(2) - 1) + 4 * 0.05
    assert lattice_constants(L0, RE_SMALL, RE_SMALL, RE_LAP).n0_number_density == pytest.approx(
        expected, rel=1e-12
    )


def test_neighbour_list_matches_brute_force():
    rng = np.random.default_rng(1)
    position = rng.uniform(0, 0.2, size=(400, 2))
    kind = np.zeros(400, np.int8)
    kind[::7] = 2  # dummy rows are empty
    radius = 0.03
    start, index = neighbour_list(position, kind, radius)
    d = np.linalg.norm(position[:, None] - position[None], axis=2)
    for i in range(400):
        got = set(index[start[i] : start[i + 1]].tolist())
        want = set() if kind[i] == 2 else set(np.flatnonzero((d[i] < radius) & (d[i] > 0)))
        assert got == want


def test_near_list_is_the_full_row_within_the_near_radius_in_order():
    """Each row of the near list is the subsequence of the full row within ``near_radius``
    (brute force), in the full row's order; the full list is that of ``neighbour_list``."""
    rng = np.random.default_rng(4)
    position = rng.uniform(0, 0.2, size=(500, 2))
    kind = np.zeros(500, np.int8)
    kind[::9] = 2
    radius, near = 0.03, 0.014
    start, index, near_start, near_index = neighbour_lists(position, kind, radius, near)
    full_start, full_index = neighbour_list(position, kind, radius)
    assert np.array_equal(start, full_start) and np.array_equal(index, full_index)
    d = np.linalg.norm(position[:, None] - position[None], axis=2)
    for i in range(500):
        row = index[start[i] : start[i + 1]]
        want = [j for j in row if d[i, j] < near]
        assert near_index[near_start[i] : near_start[i + 1]].tolist() == want
        assert len(want) == ((d[i] < near) & (d[i] > 0)).sum() * (kind[i] != 2)
    # a near radius beyond the list's gives the full list (a near row is part of a full row)
    _, _, wide_start, wide_index = neighbour_lists(position, kind, radius, 2.0 * radius)
    assert np.array_equal(wide_start, start) and np.array_equal(wide_index, index)


def test_simulation_gives_the_near_list_only_to_kernels_within_its_radius():
    """``Simulation.neighbours(re)``: the near list for the number density, gradient and
    collision radii, the full list for the Laplacian's; every pair closer than ``re`` is in
    the list it gives."""
    from solver.scene import load_scene
    from solver.simulation import Simulation

    sim = Simulation(load_scene("dambreak", ["resolution.l0=0.02"]))
    lat = sim.lattice
    assert sim.neighbours(lat.re_gradient)[1] is sim.near_index
    assert sim.neighbours(lat.re_number_density)[1] is sim.near_index
    assert sim.neighbours(0.5 * sim.l0)[1] is sim.near_index
    assert sim.neighbours(lat.re_laplacian)[1] is sim.index
    assert sim.near_index.shape[0] < 0.5 * sim.index.shape[0]
    position = sim.position
    d = np.linalg.norm(position[:, None] - position[None], axis=2)
    start, index = sim.neighbours(lat.re_gradient)
    for i in np.flatnonzero(sim.kind != DUMMY):
        got = set(index[start[i] : start[i + 1]].tolist())
        assert set(np.flatnonzero((d[i] < lat.re_gradient) & (d[i] > 0))) <= got


def test_cell_sort_is_a_stable_permutation():
    rng = np.random.default_rng(2)
    position = rng.uniform(0, 1, size=(1000, 2))
    order = cell_sort(position, 0.1)[0]
    assert sorted(order.tolist()) == list(range(1000))
    resorted = cell_sort(position[order], 0.1)[0]
    assert np.array_equal(resorted, np.arange(1000))


def test_number_density_interior_equals_n0(lattice):
    position, kind, start, index, interior, c = lattice
    n = np.zeros(len(position))
    operators.number_density(position, np.ones(len(position), bool), start, index, RE_SMALL, n)
    assert np.allclose(n[interior], c.n0_number_density, rtol=1e-12)


def test_gradient_of_linear_field_is_exact(lattice):
    position, kind, start, index, interior, c = lattice
    value = 3.0 * position[:, 0] - 2.0 * position[:, 1] + 1.0
    everyone = np.ones(len(position), bool)
    for local in (False, True):
        grad = np.zeros((len(position), 2))
        operators.gradient(
            position, value, everyone, everyone, start, index, RE_SMALL, c.n0_gradient, local, grad
        )
        assert np.allclose(grad[interior], [3.0, -2.0], rtol=1e-10, atol=1e-10)


def test_laplacian_of_quadratic_gives_2d(lattice):
    position, kind, start, index, interior, c = lattice
    value = position[:, 0] ** 2 + position[:, 1] ** 2
    everyone = np.ones(len(position), bool)
    lap = np.zeros(len(position))
    operators.laplacian(
        position,
        value,
        everyone,
        everyone,
        start,
        index,
        RE_LAP,
        c.n0_laplacian,
        c.lambda_laplacian,
        lap,
    )
    # the issue asks for 1 %; on the ideal lattice the model is exact to round-off
    assert np.allclose(lap[interior], 4.0, rtol=1e-9)


def test_laplacian_of_linear_field_vanishes(lattice):
    position, kind, start, index, interior, c = lattice
    value = 5.0 * position[:, 0] + position[:, 1]
    everyone = np.ones(len(position), bool)
    lap = np.zeros(len(position))
    operators.laplacian(
        position,
        value,
        everyone,
        everyone,
        start,
        index,
        RE_LAP,
        c.n0_laplacian,
        c.lambda_laplacian,
        lap,
    )
    assert np.abs(lap[interior]).max() < 1e-9


def test_divergence_of_linear_velocity_is_exact(lattice):
    position, kind, start, index, interior, c = lattice
    x, y = position[:, 0], position[:, 1]
    velocity = np.column_stack([2.0 * x + 0.5 * y, -0.3 * x + 1.5 * y])
    everyone = np.ones(len(position), bool)
    div = np.zeros(len(position))
    operators.divergence(position, velocity, everyone, everyone, start, index, RE_SMALL, div)
    assert np.allclose(div[interior], 3.5, rtol=1e-10)


def test_lambda_is_weighted_mean_square_distance():
    c = lattice_constants(L0, RE_SMALL, RE_SMALL, RE_LAP)
    # lambda lies between the nearest (l0^2) and farthest (re^2) squared distance
    assert L0**2 < c.lambda_laplacian < RE_LAP**2


# -- the per-particle kernels that the methods run (solver.operators.*_at) ----------------------
def _at(function, n, *args):
    """``function(i, *args)`` for every particle ``i`` (called from Python, as a plain function)."""
    return np.array([function(i, *args) for i in range(n)])


def test_weight_forms_are_the_one_kernel_of_eq2():
    for r in np.array([0.3, 1.0, 1.7, 2.0999, 2.1, 3.0]) * L0:
        w = operators.weight(r, RE_SMALL)
        assert w == operators.weight_r2(r * r, RE_SMALL, RE_SMALL**2, True)
        assert w == (operators.weight_within(r, RE_SMALL) if r < RE_SMALL else 0.0)
        assert operators.weight_r2(r * r, RE_SMALL, RE_SMALL**2, False) == 0.0
    assert operators.weight(0.0, RE_SMALL) == operators.weight_r2(0.0, RE_SMALL, 1.0, True) == 0.0


def test_shared_gradient_of_linear_field_eq1(lattice):
    position, kind, start, index, interior, c = lattice
    value = 3.0 * position[:, 0] - 2.0 * position[:, 1] + 1.0
    n, re2 = len(position), RE_SMALL**2
    for local in (False, True):
        grad = _at(
            operators.gradient_at, n, position, value, kind, operators.NON_DUMMY, start, index,
            RE_SMALL, re2, c.n0_gradient, local, False,
        )  # fmt: skip
        assert np.allclose(grad[interior], [3.0, -2.0], rtol=1e-10, atol=1e-10)
        for corrected in (False, True):
            grad = _at(
                operators.corrected_gradient_at, n, position, value, kind, operators.NON_DUMMY,
                start, index, RE_SMALL, re2, c.n0_gradient, local, False, corrected,
            )  # fmt: skip
            assert np.allclose(grad[interior], [3.0, -2.0], rtol=1e-10, atol=1e-10)


def test_shared_laplacian_of_quadratic_eq3(lattice):
    position, kind, start, index, interior, c = lattice
    coef = 2.0 * operators.DIM / (c.lambda_laplacian * c.n0_laplacian)
    x, y = position[:, 0], position[:, 1]
    n, re2 = len(position), RE_LAP**2
    scalar = coef * _at(
        operators.laplacian_sum_at, n, position, x**2 + y**2, kind, operators.ALL_NEIGHBOURS,
        start, index, RE_LAP, re2,
    )  # fmt: skip
    assert np.allclose(scalar[interior], 4.0, rtol=1e-9)
    field = np.column_stack([x**2 + y**2, 3.0 * x**2 - y])  # Laplacians 4 and 6
    vector = coef * _at(
        operators.laplacian_sum_vector_at, n, position, field, kind, operators.ALL_NEIGHBOURS,
        start, index, RE_LAP, re2,
    )  # fmt: skip
    assert np.allclose(vector[interior], [4.0, 6.0], rtol=1e-9)
    sums = _at(
        operators.velocity_laplacian_gradient_sums_at, n, position, field, kind, start, index,
        RE_LAP, re2, RE_SMALL, RE_SMALL**2,
    )  # fmt: skip
    assert np.allclose(coef * sums[interior, :2], [4.0, 6.0], rtol=1e-9)


def test_shared_divergence_of_linear_velocity_eq9(lattice):
    position, kind, start, index, interior, c = lattice
    x, y = position[:, 0], position[:, 1]
    velocity = np.column_stack([2.0 * x + 0.5 * y, -0.3 * x + 1.5 * y])
    n, re2 = len(position), RE_SMALL**2
    for local in (False, True):
        for corrected in (False, True):
            div = _at(
                operators.divergence_at, n, position, velocity, kind, operators.NON_DUMMY, start,
                index, RE_SMALL, re2, c.n0_gradient, local, corrected,
            )  # fmt: skip
            assert np.allclose(div[interior], 3.5, rtol=1e-10)


def test_shared_number_density_of_full_lattice_is_n0_eq5(lattice):
    position, kind, start, index, interior, c = lattice
    n = _at(
        operators.number_density_at, len(position), position, start, index, RE_SMALL, RE_SMALL**2
    )
    assert np.allclose(n[interior], c.n0_number_density, rtol=1e-12)


def test_shared_poisson_row_is_the_laplacian_of_eq3(lattice):
    position, kind, start, index, interior, c = lattice
    coef = 2.0 * operators.DIM / (c.lambda_laplacian * c.n0_laplacian)
    unknown = np.ones(len(position), bool)
    col, val = np.zeros(len(index), np.int32), np.zeros(len(index))
    for i in np.flatnonzero(interior)[:20]:
        diag, length, _ = operators.poisson_row_at(
            i, position, kind, unknown, start, index, RE_LAP, RE_LAP**2, coef, 2.0, col, val
        )
        entries = slice(start[i], start[i] + length)
        # -lap P + 2 P on P = x^2 + y^2: -4 + 2 P_i
        p = position[:, 0] ** 2 + position[:, 1] ** 2
        assert diag * p[i] + val[entries] @ p[col[entries]] == pytest.approx(-4.0 + 2.0 * p[i])
        assert diag == pytest.approx(2.0 + coef * c.n0_laplacian, rel=1e-12)


# -- the methods' kernels compute what the shared kernels compute ------------------------------
@pytest.fixture(scope="module")
def particles():
    """A small random set: a jittered 24 x 24 lattice with a layer of walls and of dummies,
    random velocities and pressures."""
    rng = np.random.default_rng(11)
    n = 24
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    position = np.column_stack([(i.ravel() + 0.5) * L0, (j.ravel() + 0.5) * L0])
    position += rng.uniform(-0.2, 0.2, position.shape) * L0
    kind = np.zeros(len(position), np.int8)
    kind[j.ravel() == 1] = WALL
    kind[j.ravel() == 0] = DUMMY
    start, index = neighbour_list(position, kind, RE_LAP + 0.5 * L0)
    velocity = rng.normal(size=position.shape)
    velocity[kind != FLUID] = 0.0
    pressure = rng.uniform(0.0, 1000.0, len(position))
    c = lattice_constants(L0, RE_SMALL, RE_SMALL, RE_LAP)
    return position, kind, start, index, velocity, pressure, c


def test_explicit_step_viscosity_is_the_shared_laplacian(particles):
    position, kind, start, index, velocity, _, c = particles
    coef = 2.0 * operators.DIM / (c.lambda_laplacian * c.n0_laplacian)
    accel = np.zeros_like(position)
    mps.explicit_step(
        position.copy(), velocity.copy(), kind, start, index, RE_LAP, coef, 1e-3,
        np.zeros_like(position), 0.0, accel,
    )  # fmt: skip
    lap = coef * _at(
        operators.laplacian_sum_vector_at, len(position), position, velocity, kind,
        operators.ALL_NEIGHBOURS, start, index, RE_LAP, RE_LAP**2,
    )  # fmt: skip
    fluid = kind == FLUID
    assert np.allclose(accel[fluid], 1e-3 * lap[fluid], rtol=1e-12, atol=1e-12 * np.abs(lap).max())


@pytest.mark.parametrize("use_minimum", [False, True])
def test_correct_pressure_gradient_is_the_shared_gradient(particles, use_minimum):
    position, kind, start, index, velocity, pressure, c = particles
    scratch = np.zeros_like(position)
    mps.correct(
        position.copy(), velocity.copy(), kind, pressure, start, index, RE_SMALL, c.n0_gradient,
        False, use_minimum, 1000.0, 1e-3, scratch,
    )  # fmt: skip
    grad = _at(
        operators.gradient_at, len(position), position, pressure, kind, operators.NON_DUMMY, start,
        index, RE_SMALL, RE_SMALL**2, c.n0_gradient, False, use_minimum,
    )  # fmt: skip
    fluid = kind == FLUID
    assert np.allclose(scratch[fluid], -1e-3 / 1000.0 * grad[fluid], rtol=1e-12, atol=1e-15)
    if not use_minimum:  # eq. (1) as printed: the whole-array kernel of the tests
        whole = np.zeros_like(position)
        operators.gradient(
            position, pressure, kind != DUMMY, fluid, start, index, RE_SMALL, c.n0_gradient,
            False, whole,
        )  # fmt: skip
        assert np.allclose(whole[fluid], grad[fluid], rtol=1e-12, atol=1e-9)


def test_predict_is_the_shared_laplacian_and_gradient(particles):
    position, kind, start, index, velocity, _, c = particles
    coef = 2.0 * operators.DIM / (c.lambda_laplacian * c.n0_laplacian)
    fluid = kind == FLUID
    n = len(position)
    viscous = np.zeros_like(position)
    subflow.predict(
        position, velocity, velocity, kind, start, index, RE_SMALL, RE_LAP, coef, 1.0,
        np.zeros_like(position), 1.0, False, False, viscous,
    )  # fmt: skip
    lap = coef * _at(
        operators.laplacian_sum_vector_at, n, position, velocity, kind, operators.ALL_NEIGHBOURS,
        start, index, RE_LAP, RE_LAP**2,
    )  # fmt: skip
    scale = np.abs(lap).max()
    assert np.allclose(viscous[fluid] - velocity[fluid], lap[fluid], rtol=0, atol=1e-12 * scale)
    # convection with node velocity 0: -(u . grad) u, grad by eq. (1) over the fluid, local sums
    convected = np.zeros_like(position)
    subflow.predict(
        position, velocity, np.zeros_like(velocity), kind, start, index, RE_SMALL, RE_LAP, coef,
        0.0, np.zeros_like(position), 1.0, True, False, convected,
    )  # fmt: skip
    grad_u, grad_v = np.zeros_like(position), np.zeros_like(position)
    for component, grad in ((0, grad_u), (1, grad_v)):
        operators.gradient(
            position, velocity[:, component].copy(), fluid, fluid, start, index, RE_SMALL, 0.0,
            True, grad,
        )  # fmt: skip
    expected = -np.column_stack([(velocity * grad_u).sum(axis=1), (velocity * grad_v).sum(axis=1)])
    change = convected - velocity
    assert np.allclose(
        change[fluid], expected[fluid], rtol=1e-9, atol=1e-9 * np.abs(expected).max()
    )


@pytest.mark.parametrize("corrected", [False, True])
def test_pressure_system_divergence_and_rows_are_the_shared_ones(particles, corrected):
    """The rows of eq. (10) are poisson_row_at's and the right-hand side is eq. (9)'s
    divergence; the divergence loop gives the same bits from the near list (radius RE_SMALL
    + 0.5 l0) as from the full list."""
    position, kind, start, index, velocity, _, c = particles
    coef = 2.0 * operators.DIM / (c.lambda_laplacian * c.n0_laplacian)
    n = len(position)
    unknown = kind != DUMMY
    unknown[::7] = False

    def system(near_start, near_index):
        rhs, band = np.zeros(n), np.zeros(n, bool)
        diag, row_len = np.zeros(n), np.zeros(n, np.int64)
        col, val = np.zeros(len(index), np.int32), np.zeros(len(index))
        subflow.pressure_system(
            position, velocity, kind, unknown, start, index, near_start, near_index, RE_SMALL,
            c.n0_gradient, False, corrected, 1000.0, 1e-3, 0.1, RE_LAP, coef, 2.0, rhs, band,
            diag, row_len, col, val,
        )  # fmt: skip
        return rhs, band, diag, row_len, col, val

    rhs, band, diag, row_len, col, val = system(start, index)
    lists = neighbour_lists(position, kind, RE_LAP + 0.5 * L0, RE_SMALL + 0.5 * L0)
    assert np.array_equal(lists[0], start) and np.array_equal(lists[1], index)
    near = system(lists[2], lists[3])
    for got, want in zip(near, (rhs, band, diag, row_len, col, val), strict=True):
        assert np.array_equal(got, want)
    div = _at(
        operators.divergence_at, n, position, velocity, kind, operators.NON_DUMMY, start, index,
        RE_SMALL, RE_SMALL**2, c.n0_gradient, False, corrected,
    )  # fmt: skip
    scale = np.abs(div).max()
    assert np.allclose(rhs[unknown], -1000.0 * div[unknown] / 1e-3, rtol=1e-12, atol=1e-9 * scale)
    expected_col, expected_val = np.zeros(len(index), np.int32), np.zeros(len(index))
    for i in np.flatnonzero(unknown):
        d, length, _ = operators.poisson_row_at(
            i, position, kind, unknown, start, index, RE_LAP, RE_LAP**2, coef, 2.0,
            expected_col, expected_val,
        )  # fmt: skip
        entries = slice(start[i], start[i] + length)
        assert diag[i] == pytest.approx(d, rel=1e-13) and row_len[i] == length
        assert np.array_equal(col[entries], expected_col[entries])
        assert np.array_equal(val[entries], expected_val[entries])


@pytest.mark.parametrize("use_minimum", [False, True])
def test_project_is_the_shared_corrected_gradient(particles, use_minimum):
    position, kind, start, index, velocity, pressure, c = particles
    out = np.zeros_like(position)
    subflow.project(
        position, velocity, kind, pressure, start, index, RE_SMALL, c.n0_gradient, False,
        use_minimum, True, 1000.0, 1e-3, out,
    )  # fmt: skip
    grad = _at(
        operators.corrected_gradient_at, len(position), position, pressure, kind,
        operators.NON_DUMMY, start, index, RE_SMALL, RE_SMALL**2, c.n0_gradient, False,
        use_minimum, True,
    )  # fmt: skip
    fluid = kind == FLUID
    expected = velocity - 1e-3 / 1000.0 * grad
    assert np.allclose(out[fluid], expected[fluid], rtol=1e-12, atol=1e-15)


def _interior(position, margin):
    low, high = position.min(axis=0) + margin, position.max(axis=0) - margin
    return np.all((position > low) & (position < high), axis=1)


def test_upwind_convection_is_exact_for_a_linear_field_on_a_disordered_set(particles):
    """The upstream least-squares gradient of upwind_convection_at is exact for a linear
    velocity field wherever the upstream moment matrix is well conditioned (the interior of the
    jittered set), and the limiter does not act at a small dt."""
    position, kind, start, index, _, _, _ = particles
    x, y = position.T
    field = np.column_stack([0.3 * x - 0.7 * y + 0.1, 1.1 * x + 0.2 * y])
    rel = np.array([0.4, -0.25])
    expected = np.array([0.3 * rel[0] - 0.7 * rel[1], 1.1 * rel[0] + 0.2 * rel[1]])
    inside = np.flatnonzero(_interior(position, RE_SMALL + L0) & (kind == FLUID))
    assert inside.size > 200
    for i in inside:
        got = operators.upwind_convection_at(
            i, position, field, kind, start, index, RE_SMALL, RE_SMALL**2, *rel, 1e-4
        )
        assert np.allclose(got, expected, rtol=1e-10, atol=1e-12)


def test_upwind_convection_reads_only_upstream_and_makes_no_new_extremum(particles):
    """Changing a downstream neighbour changes nothing; at a large dt the step's change of
    each component stays within the upstream neighbours' values (the limiter)."""
    position, kind, start, index, velocity, _, _ = particles
    rel = np.array([1.0, 0.5])
    inside = np.flatnonzero(_interior(position, RE_SMALL + L0) & (kind == FLUID))
    clipped = 0
    for i in inside[::7]:
        before = operators.upwind_convection_at(
            i, position, velocity, kind, start, index, RE_SMALL, RE_SMALL**2, *rel, 1e-3
        )
        changed = velocity.copy()
        near = index[start[i] : start[i + 1]]
        downstream = near[((position[near] - position[i]) @ rel) > 0]
        changed[downstream] += 5.0
        after = operators.upwind_convection_at(
            i, position, changed, kind, start, index, RE_SMALL, RE_SMALL**2, *rel, 1e-3
        )
        assert after == before
        dt = 10.0
        cx, cy = operators.upwind_convection_at(
            i, position, velocity, kind, start, index, RE_SMALL, RE_SMALL**2, *rel, dt
        )
        upstream = near[((position[near] - position[i]) @ rel < 0) & (kind[near] == FLUID)]
        upstream = upstream[np.hypot(*(position[upstream] - position[i]).T) < RE_SMALL]
        for component, c in ((0, cx), (1, cy)):
            new = velocity[i, component] - dt * c
            values = np.append(velocity[upstream, component], velocity[i, component])
            assert values.min() - 1e-12 <= new <= values.max() + 1e-12
            clipped += new in (values.min(), values.max())
    assert clipped > 10  # the limiter acted
