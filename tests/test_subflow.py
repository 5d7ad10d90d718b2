"""The sub-flow kernels (eqs. 8-11) on a regular lattice, and what the method writes.

The sub-flow method is not yet stable in long still-water runs (see solver/subflow.py and the
open issue); these tests pin down the discrete operators and the outputs.
"""

import numpy as np
import pytest
from conftest import L0, RE_LAP, RE_SMALL

import solver
from solver import subflow
from solver.scene import load_scene
from solver.simulation import Simulation

RE = RE_SMALL


@pytest.mark.parametrize("local", [False, True])
def test_divergence_eq9_exact_for_linear_velocity(lattice, local):
    position, kind, start, index, interior, c = lattice
    x, y = position.T
    velocity = np.column_stack([1.5 * x - 0.2 * y + 0.1, 0.7 * x + 0.5 * y])
    unknown = np.ones(len(position), bool)
    rhs = np.zeros(len(position))
    density, dt = 1000.0, 1e-3
    subflow.source(
        position, velocity, kind, unknown, start, index, RE, c.n0_gradient, local, density, dt, rhs
    )
    # rhs = -rho D / dt with D = 1.5 + 0.5
    assert np.allclose(rhs[interior], -density * 2.0 / dt, rtol=1e-10)


def test_predict_eq8_convection_of_a_linear_field(lattice):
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
        0.0,
        gy,
        dt,
        True,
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
        1000.0,
        dt,
        out,
    )
    # -dt/rho grad P = (0, +9.81 dt): the hydrostatic gradient balances gravity exactly
    assert np.allclose(out[interior], [0.0, 9.81 * dt], rtol=1e-10, atol=1e-14)


def test_surface_particles_follow_the_particle_velocity(lattice):
    position, kind, start, index, interior, c = lattice
    velocity_ale = np.zeros_like(position)
    velocity = np.ones_like(position)
    unknown = np.ones(len(position), bool)
    tied = subflow.surface_follows_particles(
        position, velocity_ale, velocity, kind, unknown, start, index, RE, 0.2
    )
    edge = np.any((position < 1.5 * L0) | (position > 28.5 * L0), axis=1)
    assert np.all(velocity_ale[edge] == 1.0)  # one-sided neighbourhoods
    assert np.all(velocity_ale[interior] == 0.0)  # full neighbourhoods keep u_ALE
    assert tied >= edge.sum()


def _tiny(method):
    return load_scene(
        "dambreak",
        [
            f"method={method}",
            "resolution.l0=0.012",
            "time.end=0.03",
            "time.output_interval=0.01",
            "snapshots=[0.02]",
        ],
    )


def test_original_allocates_nothing_for_the_subflow():
    sim = Simulation(_tiny("original"))
    assert not hasattr(sim, "velocity_ale") and not hasattr(sim, "pressure_ale")
    ds = solver.run(_tiny("original"))
    assert "pressure_mps" not in ds and "subflow_iterations" not in ds


def test_subflow_writes_both_pressures():
    ds = solver.run(_tiny("subflow"))
    assert ds.attrs["method"] == "subflow"
    assert ds.pressure_mps.dims == ("time", "probe") and ds.pressure_mps.attrs["units"] == "Pa"
    assert ds.particle_pressure_mps.dims == ("snapshot", "particle")
    assert "subflow_velocity_deviation" in ds
