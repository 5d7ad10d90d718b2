"""The stabilised method (issue 22): its pressure gradient and its step (fast tier).

The gradient is the pairwise-antisymmetric form ``(d / n0) sum_j w (P_i + P_j) r_ij / r^2``
(:func:`solver.operators.symmetric_gradient_at`).  Checked against analytic answers: exact for a
linear field in the interior of a regular lattice, equal and opposite pair forces (the sum over
a closed set of particles vanishes), the adjoint of minus the n0-normalised divergence of eq. (9),
and the kernel :func:`solver.mps.correct` runs it.  The method's step differs from the original
one only there: with ``stabilised.pressure_gradient: minimum`` it is the original run exactly.
The still-water, dam-break and sloshing checks are in ``test_stabilised_runs.py`` (slow tier).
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
    assert scene["stabilised"] == {"pressure_gradient": "symmetric"}
    with pytest.raises(ConfigError, match="stabilised.pressure_gradient"):
        load_scene("hydrostatic", ["method=stabilised", "stabilised.pressure_gradient=corrected"])


SHORT = ["resolution.l0=0.03", "time.end=0.2", "time.output_interval=0.02"]


def test_with_the_minimum_gradient_it_is_the_original_step():
    original = solver.run(load_scene("hydrostatic", SHORT))
    same = solver.run(
        load_scene(
            "hydrostatic", [*SHORT, "method=stabilised", "stabilised.pressure_gradient=minimum"]
        )
    )
    stabilised = solver.run(load_scene("hydrostatic", [*SHORT, "method=stabilised"]))
    assert np.array_equal(original.pressure.values, same.pressure.values)
    assert not np.array_equal(original.pressure.values, stabilised.pressure.values)
