"""MPS operators on a regular lattice against analytic answers (eqs. 1, 2, 3, 5, 9)."""

import numpy as np
import pytest
from conftest import L0, RE_LAP, RE_SMALL

from solver import operators
from solver.geometry import kernel_weight, lattice_constants
from solver.neighbours import cell_sort, neighbour_list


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
