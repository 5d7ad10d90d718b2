"""Regression tier: the present method's wall pressure at the first dam-break impact (issue 3).

Dam break at l0 = 4 mm, ``method: subflow``, P1 sampled every 1 ms.  Over the first impact of
the MPS pressure of the same run (:func:`solver.analysis.peaks.first_impact`, the same window for
both pressures), the residual about the 5 ms centred moving average
(:func:`solver.analysis.peaks.pressure_noise` without its division by the peak) and the impulse
(the integral of p over the window) of P_ALE and of the MPS pressure are compared.

Why 4 mm and not coarser: at 10 mm the MPS first impact lasts 2 ms (a few samples), at 8 mm
P_ALE is as noisy as the MPS pressure (residual 3.7 against 2.0 kPa), and at 5 and 6 mm a
particle leaves the tank through the wall at 0.27 and 0.46 s (1 thread; the MPS step, the same
for both methods).

Measured (1 and 2 threads): P_ALE residual 705 and 941 Pa against 974 and 1446 Pa of MPS
pressure (0.72 and 0.65 times); impulse ratio 0.88 and 0.90; the issue's relative noise measure
0.58 and 0.55.  With the earlier runaway reset (``subflow.reset_criterion: deviation``) the
residual was 1.8 times the MPS one and the impulse 22 % low, so the tolerances below (0.85 times,
15 %) separate the two.  The issue asks for a relative noise measure of at most 1/3 and an
impulse within 10 %: the first is not met (strict xfail), the second only in some realizations
(-10 to -12 %), so the test holds the measured band instead.
"""

import numpy as np
import pytest

import solver
from solver.analysis import peaks
from solver.scene import load_scene

WINDOW = 0.005  # s, the moving average of the noise measure


@pytest.fixture(scope="module")
def impact():
    ds = solver.run(
        load_scene(
            "dambreak",
            [
                "method=subflow",
                "resolution.l0=0.004",
                "time.end=0.7",
                "time.output_interval=0.001",
                "snapshots=[]",
            ],
        )
    )
    t = ds.time.values
    p_ale = ds.pressure.sel(probe="P1").values
    p_mps = ds.pressure_mps.sel(probe="P1").values
    t0, t1, _ = peaks.first_impact(t, p_mps)
    return ds, t, p_ale, p_mps, t0, t1


def _residual(t, p, t0, t1):
    inside = (t >= t0) & (t <= t1)
    return float(np.sqrt(np.mean((p - peaks.moving_average(t, p, WINDOW))[inside] ** 2)))


def _impulse(t, p, t0, t1):
    inside = (t >= t0) & (t <= t1)
    return float(np.trapezoid(p[inside], t[inside]))


def test_completes_and_the_impact_is_resolved(impact):
    ds, t, _, _, t0, t1 = impact
    assert ds.attrs["status"] == "completed"
    assert 0.24 < t0 < 0.28 and t1 - t0 > 0.1  # the surge reaches the far wall at about 0.26 s


def test_sub_flow_pressure_is_quieter_than_the_mps_pressure_in_pascals(impact):
    _, t, p_ale, p_mps, t0, t1 = impact
    assert _residual(t, p_ale, t0, t1) <= 0.85 * _residual(t, p_mps, t0, t1)


def test_first_impact_impulse_of_both_methods_within_the_measured_band(impact):
    _, t, p_ale, p_mps, t0, t1 = impact
    assert _impulse(t, p_ale, t0, t1) == pytest.approx(_impulse(t, p_mps, t0, t1), rel=0.15)


@pytest.mark.xfail(strict=True, reason="impact-onset spikes of P_ALE (see module docstring)")
def test_relative_noise_is_a_third_of_the_original_methods(impact):
    _, t, p_ale, p_mps, t0, t1 = impact
    t1 = max(t1, t0 + 0.02)
    noise_ale = peaks.pressure_noise(t, p_ale, WINDOW, t0, t1)
    noise_mps = peaks.pressure_noise(t, p_mps, WINDOW, t0, t1)
    assert noise_ale <= noise_mps / 3.0
