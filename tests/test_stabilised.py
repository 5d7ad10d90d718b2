"""The stabilised method (issue 22): its pressure gradient and its step (fast tier).

The gradient is the pairwise-antisymmetric form ``(d / n0) sum_j w (P_i + P_j) r_ij / r^2``
(:func:`solver.operators.symmetric_gradient_at`).  Checked against analytic answers: exact for a
linear field in the interior of a regular lattice, equal and opposite pair forces (the sum over
a closed set of particles vanishes), the adjoint of minus the n0-normalised divergence of eq. (9),
and the kernel :func:`solver.mps.correct` runs it.  With the ingredients of issue 36 switched off
(``ISSUE22``: threshold free surface, the paper's source, no dynamic stabilisation) the step
differs from the original one only there: with ``stabilised.pressure_gradient: minimum`` it is
the original run exactly.  The ingredients themselves: ``test_stabilised_ingredients.py``; the
still-water and dam-break checks: ``test_stabilised_runs.py`` (slow tier).
"""

import numpy as np
import pytest
from conftest import L0, RE_SMALL

import solver
from solver import mps, operators
from solver.kinds import DUMMY, FLUID, WALL
from solver.methods import METHODS
from solver.neighbours import neighbour_list
from solver.scene import load_scene
from solver.schema import ConfigError


def _cloud(seed=3, n=12, jitter=0.25):
    """A jittered n x n lattice (every particle takes part) with a random pressure."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    position = np.column_stack([(i.ravel() + 0.5) * L0, (j.ravel() + 0.5) * L0])
    position += rng.uniform(-jitter, jitter, position.shape) * L0
    start, index = neighbour_list(position, np.zeros(len(position), np.int8), RE_SMALL + L0)
    return rng, position, start, index


def _symmetric(position, value, start, index, n0, participates=None, rows=None):
    everyone = np.ones(len(position), bool)
    out = np.zeros((len(position), 2))
    operators.gradient(
        position,
        value,
        everyone if participates is None else participates,
        everyone if rows is None else rows,
        start,
        index,
        RE_SMALL,
        n0,
        False,
        out,
        True,
    )
    return out


def test_symmetric_gradient_of_linear_field_is_exact_in_the_interior(lattice):
    position, kind, start, index, interior, c = lattice
    value = 3.0 * position[:, 0] - 2.0 * position[:, 1] + 1.0
    grad = _symmetric(position, value, start, index, c.n0_gradient)
    assert np.allclose(grad[interior], [3.0, -2.0], rtol=1e-10, atol=1e-10)
    # at the edge the extra term 2 phi_i sum_j w r_ij / r^2 is not zero: it points inwards
    # (away from the missing neighbours) for phi > 0
    edge = ~interior
    assert np.abs(grad[edge] - [3.0, -2.0]).max() > 1.0


def test_pair_forces_are_equal_and_opposite():
    _, position, start, index = _cloud()
    value = np.random.default_rng(5).uniform(0.0, 1e3, len(position))
    n0 = 6.5
    total = _symmetric(position, value, start, index, n0).sum(axis=0)
    scale = np.abs(_symmetric(position, value, start, index, n0)).sum()
    assert np.abs(total).max() < 1e-12 * scale
    # eq. (1) with phi_j - phi_i has no such balance on the jittered cloud
    eq1 = np.zeros_like(position)
    everyone = np.ones(len(position), bool)
    operators.gradient(position, value, everyone, everyone, start, index, RE_SMALL, n0, False, eq1)
    assert np.abs(eq1.sum(axis=0)).max() > 1e-3 * scale


def test_symmetric_gradient_is_minus_the_adjoint_of_the_divergence():
    """sum_i u_i . G_i p = -sum_i p_i D_i u with D_i u = (d / n0) sum_j w (u_j - u_i).r_ij / r^2,
    written out here pair by pair (an independent implementation of eq. 9 with n0)."""
    rng, position, start, index = _cloud(seed=7)
    n = len(position)
    p = rng.uniform(0.0, 1e3, n)
    u = rng.normal(size=(n, 2))
    n0 = 6.5
    grad = _symmetric(position, p, start, index, n0)
    div = np.zeros(n)
    for i in range(n):
        for j in range(n):
            r = position[j] - position[i]
            d = np.hypot(*r)
            if 0.0 < d < RE_SMALL:
                div[i] += 2.0 / n0 * (RE_SMALL / d - 1.0) * (u[j] - u[i]) @ r / d**2
    lhs = np.sum(u * grad)
    assert lhs == pytest.approx(-np.sum(p * div), rel=1e-10)


def test_correct_runs_the_symmetric_gradient_on_fluid_particles():
    rng, position, start, index = _cloud(seed=11)
    kind = np.full(len(position), FLUID, np.int8)
    kind[position[:, 1] < L0] = DUMMY
    kind[(position[:, 1] >= L0) & (position[:, 1] < 2 * L0)] = WALL
    pressure = rng.uniform(0.0, 1e3, len(position))
    scratch = np.zeros_like(position)
    mps.correct(
        position.copy(), np.zeros_like(position), kind, pressure, start, index, RE_SMALL, 6.5,
        False, True, 1000.0, 1e-3, scratch, True,
    )  # fmt: skip
    grad = _symmetric(position, pressure, start, index, 6.5, participates=kind != DUMMY)
    fluid = kind == FLUID
    assert np.allclose(scratch[fluid], -1e-3 / 1000.0 * grad[fluid], rtol=1e-12, atol=1e-15)


def test_the_method_is_registered_and_its_section_checked():
    assert "stabilised" in METHODS
    scene = load_scene("hydrostatic", ["method=stabilised"])
    assert scene["stabilised"] == {
        "pressure_gradient": "symmetric",
        "laplacian": "standard",
        "free_surface": "space_potential",
        "source": "mixed",
        "mixed_gamma": 0.05,
        "dynamic_stabilisation": 0.2,
        "stabilisation_distance": 0.9,
    }
    with pytest.raises(ConfigError, match="stabilised.pressure_gradient"):
        load_scene("hydrostatic", ["method=stabilised", "stabilised.pressure_gradient=corrected"])


SHORT = ["resolution.l0=0.03", "time.end=0.2", "time.output_interval=0.02"]
#: the issue-22 step: the other ingredients of issue 36 switched off
ISSUE22 = [
    "stabilised.free_surface=threshold",
    "stabilised.source=paper",
    "stabilised.dynamic_stabilisation=0",
]


def test_with_the_minimum_gradient_it_is_the_original_step():
    original = solver.run(load_scene("hydrostatic", SHORT))
    same = solver.run(
        load_scene(
            "hydrostatic",
            [*SHORT, "method=stabilised", *ISSUE22, "stabilised.pressure_gradient=minimum"],
        )
    )
    stabilised = solver.run(load_scene("hydrostatic", [*SHORT, "method=stabilised"]))
    assert np.array_equal(original.pressure.values, same.pressure.values)
    assert not np.array_equal(original.pressure.values, stabilised.pressure.values)


# -- the higher-order Laplacian of Khayyer & Gotoh (2010), stabilised.laplacian: higher_order --
def _hl_lattice_sum(re):
    """sum_j 1 / r_j over the ideal square lattice (0 < r < re), in 1/m, written out here."""
    reach = int(np.ceil(re / L0)) + 1
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    r = L0 * np.hypot(i, j).ravel()
    return float((1.0 / r[(r > 0.0) & (r < re)]).sum())


@pytest.mark.parametrize("normalised", [True, False])
def test_higher_order_laplacian_of_a_quadratic_on_the_lattice(lattice, normalised):
    """-lap(x^2 + y^2) = -4 to round-off with the normalised C; with C = 1 (the form as written)
    the estimate is 3 re sum_j (1/r_j) / n0 (8.50 for re = 2.1 l0; 6 in the continuum limit)."""
    from solver.geometry import higher_order_laplacian_coefficient

    position, kind, start, index, interior, c = lattice
    # re = 2.1 l0: no lattice point on the edge of the support (at re = 4 l0 the four points at
    # r = re fall inside or outside by rounding of the positions)
    n0 = c.n0_number_density
    coef = higher_order_laplacian_coefficient(L0, RE_SMALL, n0, normalised=normalised)
    expected = 4.0 if normalised else 3.0 * RE_SMALL * _hl_lattice_sum(RE_SMALL) / n0
    if not normalised:
        assert expected == pytest.approx(8.5048, abs=1e-4)
    unknown = np.ones(len(position), bool)
    col, val = np.zeros(len(index), np.int32), np.zeros(len(index))
    p = position[:, 0] ** 2 + position[:, 1] ** 2
    for i in np.flatnonzero(interior)[:20]:
        diag, length, _ = operators.poisson_row_at(
            i,
            position,
            kind,
            unknown,
            start,
            index,
            RE_SMALL,
            RE_SMALL**2,
            coef,
            0.0,
            col,
            val,
            True,
        )
        entries = slice(start[i], start[i] + length)
        lap = -(diag * p[i] + val[entries] @ p[col[entries]])
        assert lap == pytest.approx(expected, rel=1e-9)


def test_higher_order_laplacian_constant_tends_to_six_without_normalisation():
    """C = 1: 3 re sum(1/r) / n0 on the lattice for re = 2.1, 3.1, 4 l0 and a wide radius."""
    from solver.geometry import higher_order_laplacian_coefficient, lattice_constants

    estimates = []
    for re in (2.1, 3.1, 4.0, 20.0):
        n0 = lattice_constants(L0, re * L0, re * L0, re * L0).n0_laplacian
        raw = higher_order_laplacian_coefficient(L0, re * L0, n0, normalised=False)
        estimates.append(raw * _hl_lattice_sum(re * L0))
        norm = higher_order_laplacian_coefficient(L0, re * L0, n0)
        assert norm * _hl_lattice_sum(re * L0) == pytest.approx(4.0, rel=1e-12)
    assert estimates[:3] == pytest.approx([8.5048, 7.4265, 6.7069], abs=1e-4)
    assert estimates[3] == pytest.approx(6.0, abs=0.2)


def test_laplacian_key_is_checked():
    scene = load_scene("hydrostatic", ["method=stabilised"])
    assert scene["stabilised"]["laplacian"] == "standard"
    with pytest.raises(ConfigError, match="stabilised.laplacian") as error:
        load_scene("hydrostatic", ["method=stabilised", "stabilised.laplacian=lsmps"])
    assert "\n" not in str(error.value)


def test_with_the_standard_laplacian_it_is_the_original_step():
    """``laplacian: standard`` (with the eq. (1) gradient) is the original run bit for bit; the
    higher-order Laplacian changes it."""
    minimum = [*SHORT, "method=stabilised", *ISSUE22, "stabilised.pressure_gradient=minimum"]
    original = solver.run(load_scene("hydrostatic", SHORT))
    same = solver.run(load_scene("hydrostatic", [*minimum, "stabilised.laplacian=standard"]))
    higher = solver.run(load_scene("hydrostatic", [*minimum, "stabilised.laplacian=higher_order"]))
    assert np.array_equal(original.pressure.values, same.pressure.values)
    assert not np.array_equal(original.pressure.values, higher.pressure.values)
