"""Slow tier: the stabilised method (issues 22 and 36) on still water and on the dam break.

Still water, the ensemble of ``test_hydrostatic.py`` (l0 = H/40 to 4 s: the exact lattice and
three 1e-6 l0 start perturbations, seeds 1-3), ``method: stabilised`` with its defaults (the
symmetric gradient, the space potential free surface, the mixed source, the dynamic
stabilisation).  Dam break at l0 = 4 mm to 0.7 s, both the original and the stabilised method,
P1 every 1 ms; the first-impact window is that of the original run
(:func:`solver.analysis.peaks.first_impact`), as in ``test_subflow_dambreak.py``.

What was measured, and what the issues asked, is in docs/stabilised.md; the tolerances here are
set from those measurements so that the method cannot fall back to an earlier level unnoticed.
Measured on this ensemble (1 thread, another job on the second core; exact lattice, seeds 1, 2,
3): largest fluid speed after 1 s 0.114, 0.111, 0.101, 0.140 m/s; rms speed over [1, 4] s
0.0102, 0.0103, 0.0105, 0.0102 m/s; probe slope error -1.7, +5.0, +5.6, +8.0 % (mean +4.2 %,
standard error 2.0 %); fitted surface h 0.2988, 0.2920, 0.2913, 0.2896 m (mean 0.2929 m).  The
issue-22 step (threshold surface, paper source): rms 0.0131 m/s, slope error mean -0.3 %, h
0.2995 m.  The original method: rms 0.135 m/s (test_hydrostatic.py).

- STILL_SPEED_BOUND: the largest fluid speed after 1 s in every realization below 0.3 m/s,
  between the levels of the original and this method; the issue's 0.034 m/s is NOT met.
- STILL_RMS: the ensemble-mean rms speed over [1, 4] s within a factor 1.3 of 0.0103 m/s (the
  realizations lie within 2 % of it).
- SLOPE_MEAN: the ensemble-mean slope error within 5 % (2.5 standard errors) of the measured
  +4.2 %: a bias of the space potential surface that this test holds, not a target (the issue's
  1 % on every probe is NOT met); the mean surface h within 2 % of the measured 0.2929 m.
- the dam break: the first-impact impulse within 10 % of the original's, the surge front no
  further from Martin & Moyce than 0.05 RMS in Z beyond the original's, the noise measure below
  NOISE_RATIO_BOUND of the original's.  Measured (1 thread): impulse 583.2 against 581.4 Pa s
  (ratio 1.003), noise 0.0522 against 0.1149 (ratio 0.45; the issue-22 step 0.62-0.79, the
  issue's target 1/3 is NOT met), surge-front RMS 0.216 against 0.287.
"""

import numpy as np
import pytest
from test_hydrostatic import ensemble_statistics, realizations

import solver
from solver.analysis import peaks, reference
from solver.scene import load_scene

pytestmark = pytest.mark.slow

STILL_SPEED_BOUND = 0.3  # m/s, largest fluid speed after 1 s (measured 0.101-0.140)
STILL_RMS = 0.0103  # m/s, ensemble-mean rms speed over [1, 4] s (measured, see the docstring)
STILL_FACTOR = 1.3
SLOPE_MEAN = 0.042  # ensemble-mean slope error of the probe pressures (measured)
SLOPE_BAND = 0.05  # its band, 2.5 standard errors of a mean of four
SURFACE = 0.2929  # m, ensemble-mean fitted surface (measured)
NOISE_RATIO_BOUND = 0.6  # noise measure against the original's (measured 0.45; issue 22: 0.62-0.79)
WINDOW = 0.005  # s, the moving average of the noise measure


@pytest.fixture(scope="module")
def still():
    return [
        solver.run(load_scene("hydrostatic", ["method=stabilised", "time.end=4.0", *extra]))
        for extra in realizations()
    ]


def test_still_water_completes_without_losing_particles(still):
    for run in still:
        assert run.attrs["status"] == "completed"
        assert np.all(run.fluid_particles == run.fluid_particles[0])


def test_still_water_speed_is_below_the_original_level(still):
    for run in still:
        assert float(run.sel(time=slice(1.0, None)).max_speed.max()) < STILL_SPEED_BOUND
    level = ensemble_statistics(still)["rms_speed"].mean()
    assert STILL_RMS / STILL_FACTOR < level < STILL_RMS * STILL_FACTOR


def test_still_water_pressure_and_column(still):
    stats = ensemble_statistics(still)
    assert abs(stats["slope_error"].mean() - SLOPE_MEAN) < SLOPE_BAND
    assert stats["surface"].mean() == pytest.approx(SURFACE, rel=0.02)


@pytest.fixture(scope="module")
def dambreak():
    runs = {}
    for method in ("original", "stabilised"):
        scene = load_scene(
            "dambreak",
            [
                f"method={method}",
                "resolution.l0=0.004",
                "time.end=0.7",
                "time.output_interval=0.001",
                "snapshots=[]",
            ],
        )
        runs[method] = solver.run(scene)
    return runs


def _first_impact(runs):
    t = runs["original"].time.values
    t0, t1, _ = peaks.first_impact(t, runs["original"].pressure.sel(probe="P1").values)
    return t, (t >= t0) & (t <= t1), t0, t1


def test_dambreak_impulse_is_the_original_one(dambreak):
    t, inside, _, _ = _first_impact(dambreak)
    impulse = {
        method: np.trapezoid(run.pressure.sel(probe="P1").values[inside], t[inside])
        for method, run in dambreak.items()
    }
    assert impulse["stabilised"] == pytest.approx(impulse["original"], rel=0.10)


def test_dambreak_pressure_is_quieter(dambreak):
    t, _, t0, t1 = _first_impact(dambreak)
    noise = {
        method: peaks.pressure_noise(t, run.pressure.sel(probe="P1").values, WINDOW, t0, t1)
        for method, run in dambreak.items()
    }
    assert noise["stabilised"] < NOISE_RATIO_BOUND * noise["original"]


def test_dambreak_surge_front_is_the_original_one(dambreak):
    rms = {}
    for method, run in dambreak.items():
        front = run.surge_front.values
        ok = np.isfinite(front)
        rms[method] = reference.surge_front_rms(run.time.values[ok], front[ok], 0.146)
    assert rms["stabilised"] < rms["original"] + 0.05
