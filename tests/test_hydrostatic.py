"""Still water with the original MPS method (eqs. 1-7): an ensemble at l0 = H/40 (slow tier:
four 4 s runs, 5-20 min on 2 cores), and in the regression tier the still-water speed against
the stiffness l0/dt and the time step at its cap at H/20.

Still water under the original method is unstable, and that is the method's documented
behaviour (issue 17, decision 1; summary and commands in docs/still_water.md).  Measured (l0 =
H/40, default parameters, 1 thread unless stated; the runs are listed in the closing note of the
solver-core issue):

- The resting lattice is unstable.  The largest fluid speed is 0.0055 m/s at t = 0.1 s, then
  0.036, 0.11 and 0.30 m/s at 0.2, 0.3 and 0.5 s, and saturates near 0.45 m/s (rms 0.13 m/s)
  from 0.75 s on, with kinetic energy 0.75-0.9 J/m; the potential energy grows by 3.1 J/m
  (the column's centre of mass rises 2.4 %).  The energy comes from the scheme, not from the
  start: damping every fluid velocity at 100 /s for the first second holds it at 0.021 m/s,
  and 0.2 s after the damping stops it is back at 0.19 m/s.
- It starts at the two top corners, where the free surface meets the side walls, but needs no
  free surface: a closed tank filled to the roof grows as fast (0.088 m/s at 0.2 s, 0.45 m/s
  at 1.5 s).
- Its size is set by the stiffness l0/dt, not by the spacing.  In still water the time step is
  always its cap ``dt_max = cfl l0 / sqrt(2 g H)`` (solver.simulation.time_step_limits: the
  Courant limit cfl l0 / max|u| is larger while max|u| < sqrt(2 g H) = 2.43 m/s, and max|u|
  stays below 0.6 m/s; the viscous limit 0.2 l0^2 / nu is 11 s at H/40), so l0/dt =
  sqrt(2 g H) / cfl = 12.13 m/s at every spacing (cfl 0.2, H = 0.3 m; asserted below).  That is
  why the rms speed looked independent of the spacing (0.139, 0.135 and 0.133 m/s over the last
  0.5 s of 3 s runs at H/20, H/40 and H/80) and seemed to scale with sqrt(g): the g = 2 m/s2 run
  (0.061 m/s, ratio 0.452 against sqrt(2/9.81) = 0.4515) also had l0/dt = 5.48 m/s, so it does
  not separate g from the stiffness.  At H/20 with dt fixed (time.dt_max = time.dt_min), the rms
  speed over t in [1, 1.5] s, mean of 4 realizations (the exact lattice and seeds 1-3, 1
  thread), is 0.095 m/s at l0/dt = 6 m/s (range 0.089-0.100) and 0.231 m/s at 24 m/s
  (0.227-0.238); at the default 12.13 m/s, 0.132 m/s over [1, 2] s (0.130-0.134, seeds 1-3).
  Independent check (issue 17): the Koshizuka-lab textbook sample code, with its own
  parameters, saturates at 0.085, 0.14, 0.24 and 0.36 m/s at l0/dt = 5, 15, 30 and 60 m/s and
  blows up at dt = 5e-3 s; this solver, run with the sample's parameters, reproduces its max /
  rms speeds at 0.1, 0.3 and 0.5 s (0.0091 / 0.0049, 0.061 / 0.014, 0.24 / 0.047 m/s), so the
  instability is the method's.
- No stabilising parameter of the method removes it: relaxation 0.05 or 0.5 (1.0 goes
  unstable), compressibility 0 or 10x, no collision model, no clipping of negative pressure
  (worse: 0.34 m/s at 0.1 s), the local normalisation of eq. (1), Laplacian radius 2.1 or
  3.1 l0, dt_max 3e-4 s (worse) or 1.25e-3 s, 1 or 3 wall layers, a tank only l0 higher than
  the water; eq. (1) with phi_i as printed instead of the neighbourhood minimum blows up at
  once.  All saturate at 0.3-0.5 m/s (largest speed).

The issue's bound on the spurious speed after settling, 0.02 sqrt(g H) = 0.034 m/s, is
withdrawn (issue 17, decision 1); the tests characterise the level instead, so that a change
that makes it worse (or better) fails and docs/still_water.md is updated with it:

- the ensemble-mean rms speed over t in [1, 4] s at H/40 (l0/dt = 12.13 m/s, the time step at
  its cap in every sample) is within a factor 1.1 of 0.135 m/s (the spread is given below);
- at H/20 on the exact lattice with dt fixed, the rms speed over [1, 1.5] s is within a factor
  1.3 of 0.095 m/s at l0/dt = 6 m/s and of 0.231 m/s at 24 m/s, and the three levels are
  ordered: 6 < 12.13 (the H/40 ensemble) < 24 m/s.  One realization each (the test's, on 2
  threads: 0.0995 and 0.2329 m/s): the 4 realizations above lie within 7 % of their means, so
  the factor 1.3 is not reachable by realization scatter.

The pressure.  The issue asks for the time-averaged probe pressures within 2 % of rho g d once
the column has settled.  In this chaotic state that figure is a property of the realization:
the same build gives a different answer for any change of round-off, and no single realization
is held to it (issue 17, decision 2).  Measured, over the window t in [1, 4] s, the slope error
of the probe pressures (-dp/dy against rho g) in 17 realizations (1 or 2 threads, solver
tolerances 1e-7 to 1e-9, two summation orders, and fluid particles displaced by 1e-6 l0 with
different seeds): -1.9 to +5.0 %, mean +1.8 %, standard deviation 1.7 %; 9 of the 17 pass 2 %.
Longer or later windows do not converge to it: [4, 12] s gives -0.3, +0.9, +2.4 and +2.8 % in
four realizations, [1, 8] s -0.2 to +2.7 % in four others.  The wall-region fluid carries the
error: in one realization, the fluid within 4 l0 of the wall has a pressure 9.5 % steeper than
rho g while the interior is within 0.5 %.  The original method does NOT meet the 2 % reliably.
The present method's P_ALE on the same particle arrangement, read by the same probe estimator,
is within 0.15 % (tests/test_subflow_hydrostatic.py), so the estimator is not what fails.

The tests therefore run an ensemble: the exact lattice and three realizations whose fluid
particles start displaced by 1e-6 l0 (``fluid.perturbation``, seeds 1-3), a displacement that
stands for round-off.  Every assertion is on an ensemble statistic, except completion and the
time step, which are not chaotic:

Measured here (H/40, [1, 4] s; per realization in the order exact lattice, seeds 1, 2, 3, or
seeds 11, 12, 13; the last column: ensemble means of the slope error and of h, and the largest
deviation of the ensemble-mean profile, in %):

    ensemble              slope error (%)            h (m)                    slope, h, profile
    the tests', 2 thr.    +0.96 +3.16 +2.06 -1.90    .3046 .3026 .3019 .3043  +1.07, .3033, 1.22
    same, 1 thread        +2.21 +3.84 +1.40 +3.68    .3028 .2994 .3017 .3059  +2.78, .3025, 3.06
    seeds 11-13, 2 thr.   -2.47 +4.71 +7.68          .3099 .3031 .2996        +3.31, .3042, 3.56

(seed 13 at 1 thread: +2.53 %, h = 0.2995 m).  Over all 12 realizations: slope error mean
+2.3 %, standard deviation 2.75 %, range -2.5 to +7.7 %; h 0.3029 +- 0.0030 m (0.2994 to
0.3099); water level at the middle gauge 0.3083-0.3093 m; rms speed 0.1355 +- 0.0009 m/s
(0.1341 to 0.1367; ensemble means 0.1349, 0.1356, 0.1358).  The three ensembles, two of them
not the one the tolerances were made from, pass every assertion below.

Tolerances and why:
- the ensemble mean of the slope error within 7 %, and every probe of the ensemble-mean
  profile within 7 % of rho g (h - y), h fitted: a regression guard that realizations cannot
  trip (the 12 realizations put the mean of four at +2.3 +- 1.4 %, so 7 % is 3.4 standard
  errors above it; the profile error follows the mean slope error, measured at most 0.3 % more),
  and NOT the issue's 2 %.  It was 5 %, made from 17 earlier realizations within -1.9 to
  +5.0 %, before seed 13 gave +7.7 %;
- the ensemble mean of the hydrostatic surface h within 3 % of the initial depth 0.3 m (4.0
  standard errors of a mean of four above 0.3029 m): the column rearranges from its initial
  square lattice and ends a few per cent taller, so the depth is taken from the surface that is
  actually there.  No realization is held to it: seed 11 gives h = 0.3099 m, and on a fresh
  machine one realization gave 0.3107 m, both outside 3 %;
- the ensemble mean of the water level at the middle gauge within 5 % of 0.3 m (measured
  0.3085-0.3090 m, 2.9 % above, with realizations within 0.3083-0.3093 m);
- the ensemble-mean rms speed within a factor 1.1 of 0.135 m/s (each realization above is
  within 1.1 % of it), the H/20 levels within a factor 1.3 (see above);
- every run completes, loses no fluid particle and keeps dt at its cap (not chaotic).
"""

import json

import numpy as np
import pytest

import solver
from solver.cost import time_step_limits
from solver.scene import load_scene

RHO_G = 1000.0 * 9.81
SETTLED = slice(1.0, 4.0)
#: the exact lattice and three realizations displaced by 1e-6 l0 (standing for round-off)
SEEDS = (1, 2, 3)
#: band of the ensemble-mean slope error and profile (see the docstring: 3.4 standard errors)
PRESSURE_BAND = 0.07
#: ensemble-mean rms fluid speed over SETTLED at H/40, l0/dt = 12.13 m/s (m/s, measured), and
#: the factor (either way) it must stay within
SETTLED_RMS_SPEED = 0.135
SETTLED_FACTOR = 1.1
#: the same for one realization at H/20 with dt fixed
LEVEL_FACTOR = 1.3
#: rms fluid speed over STIFFNESS_WINDOW at H/20 with dt fixed: l0/dt (m/s) -> m/s (measured)
STIFFNESS_RMS_SPEED = {6.0: 0.095, 24.0: 0.231}
STIFFNESS_L0 = 0.015
STIFFNESS_WINDOW = slice(1.0, 1.5)


def realizations(seeds=SEEDS, exact=True):
    """Overrides of the ensemble's members: the exact lattice (if ``exact``), one per seed."""
    members = [["fluid.perturbation=1e-6", f"fluid.seed={seed}"] for seed in seeds]
    return [[]] + members if exact else members


def run_ensemble(seeds=SEEDS, exact=True):
    """The H/40 still-water runs to 4 s of :func:`realizations`."""
    runs = []
    for extra in realizations(seeds, exact):
        scene = load_scene("hydrostatic", ["time.end=4.0", *extra])
        assert scene["resolution"]["l0"] == pytest.approx(0.3 / 40)
        runs.append(solver.run(scene))
    return runs


@pytest.fixture(scope="module")
def ensemble():
    return run_ensemble()


def rms_speed(run):
    """rms fluid speed per sample (m/s) from the kinetic energy per unit depth (J/m)."""
    mass = load_scene_of(run)["fluid"]["density"] * run.attrs["l0"] ** 2  # kg/m per particle
    return np.sqrt(2.0 * run.kinetic_energy / (run.fluid_particles * mass))


def load_scene_of(run):
    """The resolved scene a run was made from."""
    return json.loads(run.attrs["scene_json"])


def _fit(y, p):
    """Hydrostatic line through probe pressures: (rho g, surface h) from p = rho g (h - y)."""
    slope, intercept = np.polyfit(y, p, 1)
    return -slope, intercept / -slope


def _settled_pressure(run):
    return run.sel(time=SETTLED).pressure.mean("time").values


def ensemble_statistics(runs):
    """What the tests assert on, per realization and over the ensemble (see the docstring)."""
    y = runs[0].probe_y.values
    means = [_settled_pressure(run) for run in runs]
    fits = [_fit(y, p) for p in means]
    p = np.mean(means, axis=0)
    _, h = _fit(y, p)
    return {
        "slope_error": np.array([rho_g / RHO_G - 1.0 for rho_g, _ in fits]),
        "surface": np.array([h for _, h in fits]),
        "profile_error": float(np.max(np.abs(p / (RHO_G * (h - y)) - 1.0))),
        "level": np.array(
            [float(r.sel(time=SETTLED).water_level.sel(gauge="middle").mean()) for r in runs]
        ),
        "rms_speed": np.array([float(rms_speed(r.sel(time=SETTLED)).mean()) for r in runs]),
    }


@pytest.mark.slow
def test_completes_without_losing_particles(ensemble):
    for run in ensemble:
        assert run.attrs["status"] == "completed"
        assert np.all(run.fluid_particles == run.fluid_particles[0])
        assert float(run.time[-1]) == pytest.approx(4.0)


@pytest.mark.slow
def test_realizations_differ(ensemble):
    # the perturbation must give independent runs, or the ensemble would average one run
    means = [_settled_pressure(run) for run in ensemble]
    assert all(not np.allclose(means[0], other, rtol=1e-4) for other in means[1:])


@pytest.mark.slow
def test_ensemble_mean_probe_pressure_is_hydrostatic_within_the_regression_band(ensemble):
    stats = ensemble_statistics(ensemble)
    assert abs(stats["slope_error"].mean()) < PRESSURE_BAND
    assert stats["surface"].mean() == pytest.approx(0.3, rel=0.03)
    assert stats["profile_error"] < PRESSURE_BAND


@pytest.mark.slow
def test_ensemble_mean_water_level_stays_within_a_few_percent(ensemble):
    assert ensemble_statistics(ensemble)["level"].mean() == pytest.approx(0.3, rel=0.05)


@pytest.mark.slow
def test_still_water_time_step_is_its_cap(ensemble):
    # the premise of the stiffness l0/dt = sqrt(2 g H) / cfl = 12.13 m/s (see the docstring)
    dt_max, _ = time_step_limits(load_scene_of(ensemble[0]))
    assert ensemble[0].attrs["l0"] / dt_max == pytest.approx(12.13, rel=1e-3)
    for run in ensemble:
        assert np.allclose(run.dt.values, dt_max, rtol=1e-12)


@pytest.mark.slow
def test_settled_rms_speed_is_the_characterised_level(ensemble):
    level = ensemble_statistics(ensemble)["rms_speed"].mean()
    assert SETTLED_RMS_SPEED / SETTLED_FACTOR < level < SETTLED_RMS_SPEED * SETTLED_FACTOR, (
        "the original method's still-water level moved: update docs/still_water.md"
    )


@pytest.fixture(scope="module")
def stiffness_runs():
    """The exact H/20 lattice with dt fixed (dt_max = dt_min) at each l0/dt of the table."""
    runs = {}
    for stiffness in STIFFNESS_RMS_SPEED:
        dt = STIFFNESS_L0 / stiffness
        scene = load_scene(
            "hydrostatic",
            [
                f"resolution.l0={STIFFNESS_L0}",
                f"time.end={STIFFNESS_WINDOW.stop}",
                f"time.dt_max={dt}",
                f"time.dt_min={dt}",
            ],
        )
        runs[stiffness] = solver.run(scene)
    return runs


def test_still_water_speed_grows_with_the_stiffness_l0_over_dt(stiffness_runs):
    levels = {}
    for stiffness, run in stiffness_runs.items():
        assert run.attrs["status"] == "completed"
        assert np.allclose(STIFFNESS_L0 / run.dt.values, stiffness)
        levels[stiffness] = float(rms_speed(run.sel(time=STIFFNESS_WINDOW)).mean())
        measured = STIFFNESS_RMS_SPEED[stiffness]
        assert measured / LEVEL_FACTOR < levels[stiffness] < measured * LEVEL_FACTOR, (
            f"l0/dt = {stiffness} m/s: the level moved, update docs/still_water.md"
        )
    assert levels[6.0] < levels[24.0]


@pytest.mark.slow
def test_the_default_stiffness_lies_between(stiffness_runs, ensemble):
    levels = [
        float(rms_speed(run.sel(time=STIFFNESS_WINDOW)).mean()) for run in stiffness_runs.values()
    ]
    default = ensemble_statistics(ensemble)["rms_speed"].mean()  # l0/dt = 12.13 m/s
    assert levels[0] < default < levels[1]


def test_still_water_completes_with_the_time_step_at_its_cap():
    """Not chaotic, so one run at H/20 tells: it completes, loses no particle and dt stays at
    dt_max, with l0/dt_max = sqrt(2 g H) / cfl = 12.13 m/s at any spacing (the premise above)."""
    run = solver.run(load_scene("hydrostatic", [f"resolution.l0={STIFFNESS_L0}", "time.end=1.0"]))
    assert run.attrs["status"] == "completed"
    assert np.all(run.fluid_particles == run.fluid_particles[0])
    dt_max, _ = time_step_limits(load_scene_of(run))
    assert STIFFNESS_L0 / dt_max == pytest.approx(12.13, rel=1e-3)
    assert np.allclose(run.dt.values, dt_max, rtol=1e-12)
