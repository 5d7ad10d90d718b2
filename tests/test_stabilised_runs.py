"""Slow tier: the stabilised method (issue 22) on still water and on the dam break.

Still water, the ensemble of ``test_hydrostatic.py`` (l0 = H/40 to 4 s: the exact lattice and
three 1e-6 l0 start perturbations, seeds 1-3), ``method: stabilised``.  Dam break at l0 = 4 mm
to 0.7 s, both the original and the stabilised method, P1 every 1 ms; the first-impact window
is that of the original run (:func:`solver.analysis.peaks.first_impact`), as in
``test_subflow_dambreak.py``.

What was measured, and what the issue asked (its targets 1 and 2), is in docs/stabilised.md; the
tolerances here are set from those measurements so that the method cannot fall back to the
original method's level unnoticed:

Measured on this ensemble (1 thread; exact lattice, seeds 1, 2, 3): largest fluid speed after
1 s 0.141, 0.163, 0.181, 0.144 m/s; rms speed over [1, 4] s 0.0134, 0.0133, 0.0126, 0.0128 m/s;
probe slope error -1.8, -0.04, -3.2, +3.7 % (mean -0.3 %); fitted surface h 0.2998, 0.2970,
0.3083, 0.2929 m (mean 0.2995 m).  The original method: rms 0.135 m/s on the same ensemble
(test_hydrostatic.py), largest speed after 1 s 0.63 m/s in a run with seed 0.

- STILL_SPEED_BOUND: the largest fluid speed after 1 s in every realization below 0.3 m/s,
  between the two methods' levels; the issue's 0.034 m/s is NOT met (issue 22 is blocked on it).
- STILL_RMS: the ensemble-mean rms speed over [1, 4] s within a factor 1.3 of 0.0131 m/s (the
  realizations lie within 4 % of it), as the original's level is held in test_hydrostatic.py.
- the ensemble-mean slope error within 5 % (3.4 standard errors of a mean of four, the
  realizations' standard deviation being 2.9 %) and the mean surface h within 3 % of 0.3 m
  (as for the original method); the issue's 1 % on every probe of every realization is NOT met.
- the dam break: the first-impact impulse within 10 % of the original's and the surge front
  within 0.05 RMS in Z of the original's (the issue's figures); the noise measure of the
  sub-flow issue below the original's (NOISE_RATIO_BOUND = 1).  Measured (1 thread): impulse
  ratio 1.047, noise ratio 0.71, fronts 0.271 and 0.287 on the exact lattice; with the 1e-6 l0
  perturbation, each against the original run of its seed, 1.052 / 0.62 / 0.270 and 0.275
  (seed 1), 1.001 / 0.79 / 0.271 and 0.285 (seed 2).  The issue's 1/3 is NOT met; 0.79 in one
  realization is why the bound is not set nearer the exact lattice's 0.71.
"""

import numpy as np
import pytest
from test_hydrostatic import ensemble_statistics, realizations

import solver
from solver.analysis import peaks, reference
from solver.scene import load_scene

pytestmark = pytest.mark.slow

STILL_SPEED_BOUND = 0.3  # m/s, largest fluid speed after 1 s (measured 0.141-0.181)
STILL_RMS = 0.0131  # m/s, ensemble-mean rms speed over [1, 4] s (measured, see the docstring)
STILL_FACTOR = 1.3
SLOPE_BAND = 0.05  # ensemble-mean slope error of the probe pressures
NOISE_RATIO_BOUND = 1.0  # noise measure against the original's (measured 0.62-0.79)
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
    assert abs(stats["slope_error"].mean()) < SLOPE_BAND
    assert stats["surface"].mean() == pytest.approx(0.3, rel=0.03)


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
    assert abs(rms["stabilised"] - rms["original"]) < 0.05
