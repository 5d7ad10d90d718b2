"""Linear sloshing theory, hydrostatics and dam-break scalings against hand-computed values."""

import math

import numpy as np
import pytest

from solver.analysis.theory import (
    column_height_nondim,
    dambreak_scales,
    hydrostatic_pressure,
    sloshing_natural_frequency,
    sloshing_natural_period,
    sloshing_wavenumber,
    surge_front_nondim,
)


def test_wavenumber_is_n_pi_over_length():
    assert sloshing_wavenumber(0.6, 1) == pytest.approx(5.235988, rel=1e-6)
    np.testing.assert_allclose(sloshing_wavenumber(2.0, [1, 2, 3]), np.pi * np.array([0.5, 1, 1.5]))


def test_first_period_of_the_hu_kishev_tank():
    # Hand computation, L = 0.6 m, h = 0.06 m, g = 9.81 m/s^2:
    # k = pi/0.6 = 5.23599 1/m, k h = 0.314159, tanh(k h) = 0.304216,
    # omega^2 = 9.81 * 5.23599 * 0.304216 = 15.6261 1/s^2, omega = 3.95298 rad/s,
    # T = 2 pi / omega = 1.58948 s.
    assert sloshing_natural_frequency(0.6, 0.06) == pytest.approx(3.95298, abs=1e-5)
    assert sloshing_natural_period(0.6, 0.06) == pytest.approx(1.58948, abs=1e-5)


def test_second_mode_period_and_vectorised_modes():
    # Mode 2: k = 10.4720 1/m, k h = 0.628319, tanh = 0.556893,
    # omega = 7.56371 rad/s, T = 0.830702 s
    periods = sloshing_natural_period(0.6, 0.06, mode=np.array([1, 2]))
    np.testing.assert_allclose(periods, [1.58948, 0.830702], atol=1e-5)


def test_shallow_water_limit_is_k_sqrt_gh():
    length, depth, g = 0.6, 1e-5, 9.81
    k = math.pi / length
    omega = sloshing_natural_frequency(length, depth, gravity=g)
    assert omega == pytest.approx(k * math.sqrt(g * depth), rel=1e-8)


def test_deep_water_limit_is_sqrt_gk():
    length, depth, g = 0.6, 50.0, 9.81
    k = 3 * math.pi / length
    assert sloshing_natural_frequency(length, depth, mode=3, gravity=g) == pytest.approx(
        math.sqrt(g * k), rel=1e-12
    )


def test_frequency_increases_with_depth_towards_the_deep_limit():
    depths = np.array([0.01, 0.06, 0.3, 3.0])
    omegas = np.array([sloshing_natural_frequency(0.6, d) for d in depths])
    assert np.all(np.diff(omegas) > 0)
    assert omegas[-1] < math.sqrt(9.81 * math.pi / 0.6)


@pytest.mark.parametrize("bad", [{"length": 0.0}, {"depth": -0.1}, {"mode": 0}, {"mode": 1.5}])
def test_invalid_inputs_are_rejected(bad):
    arguments = {"length": 0.6, "depth": 0.06, "mode": 1} | bad
    with pytest.raises(ValueError):
        sloshing_natural_frequency(**arguments)


def test_hydrostatic_pressure():
    # P1 at 0.05 m above the floor under 0.06 m of water: d = 0.01 m -> 1000 * 9.81 * 0.01 = 98.1 Pa
    assert hydrostatic_pressure(0.01) == pytest.approx(98.1, rel=1e-12)
    np.testing.assert_allclose(
        hydrostatic_pressure(np.array([0.0, 0.06]), density=1025.0, gravity=9.80665),
        [0.0, 1025.0 * 9.80665 * 0.06],
        rtol=1e-12,
    )
    with pytest.raises(ValueError):
        hydrostatic_pressure(-0.01)


def test_martin_moyce_scales():
    # a = 0.05715 m: sqrt(2 * 9.81 / a) = 18.5285 1/s, sqrt(9.81 / a) = 13.1017 1/s
    scales = dambreak_scales(0.05715)
    assert scales.surge_time_factor == pytest.approx(18.5285, abs=1e-4)
    assert scales.column_time_factor == pytest.approx(13.1017, abs=1e-4)
    assert scales.length_scale == 0.05715


def test_nondimensional_histories():
    a = 0.05715
    T, Z = surge_front_nondim(np.array([0.0, 0.1]), np.array([a, 3 * a]), a)
    np.testing.assert_allclose(T, [0.0, 1.85285], atol=1e-5)
    np.testing.assert_allclose(Z, [1.0, 3.0], rtol=1e-12)
    tau, H = column_height_nondim(0.1, 2 * a, a, n_squared=2.0)
    assert tau == pytest.approx(1.31017, abs=1e-5)
    assert H == pytest.approx(1.0, rel=1e-12)
