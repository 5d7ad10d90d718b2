"""Still water at l0 = H/40 with the present method (sub-flow, eqs. 8-11): the 4 s column in the
slow tier (about 4.5 min on 2 cores), the one-step tests in the regression tier.  In CI the
sub-flow pressure of a run is checked by the quick study's regression bands (P_ALE peaks and
impulses of the sloshing cases).

The particles move exactly as in the original method (the sub-flow never moves them), so the
column keeps the original method's jitter (0.13 m/s rms) and expands by 2-3 %; the sub-flow
pressure P_ALE on that arrangement must still be hydrostatic and steady.  Tolerances (issue 3):

- averaged over the settled window t in [1, 4] s, P_ALE at each probe is within 1 % of
  rho g (h - y), with h the hydrostatic surface fitted to the probes (measured: at most
  0.15 %, slope error 0.11 %, h = 0.3055 m); h must be the surface that is there: within l0 of
  the water level at the middle gauge (measured 0.3088 m, 3.3 mm above h; the gauge reads the top
  of the particles, h the pressure's zero) and within 3 % of the initial depth;
- the temporal standard deviation of P_ALE at each probe is at most 1/5 of that of the MPS
  pressure of the same run (measured ratios 0.068-0.10 with the sub-flow sound speed of 10 m/s,
  0.044-0.092 incompressible; started from P_ALE = 0 instead of the incompressible first step,
  the column rings acoustically and the ratios are 0.31-0.33);
- the run completes and no particle is lost.

One sub-flow step on the resting initial lattice does not leave u_ALE at rest to round-off: the
issue 3 requirement "to round-off" is withdrawn (issue 17, decision 3) and the test below pins
the level instead.  Measured at the current code, the largest velocity component
max |u_ALE_x|, |u_ALE_y| over the fluid particles after the first step, in units of g dt (1 and
2 threads, and subflow.tolerance 1e-4 or 1e-10, agree to 4 digits):

    l0        anywhere in the fluid    at least H/4 from the walls and the surface
    H/20      0.3504                   0.1205
    H/40      0.3563                   0.1187
    H/80      0.3605                   0.1849

(the largest speed |u_ALE| is 0.480, 0.477 and 0.484 g dt). The 0.4 m tall tank is not a
multiple of these spacings, so its side walls are fitted (tank.wall_fit, issue 24); on the fluid
lattice (``tank.wall_fit=false``) the levels were 0.3476 / 0.1330, 0.3566 / 0.1070 (issue 3's
0.357 and 0.107 g dt) and 0.3602 / 0.1969. It does not shrink with l0. The largest values are at
the fluid particles in the bottom corners; deep in the column u_ALE is a smooth downward flow
growing from the floor towards the surface. The tolerance is 5 % either way: the step is
deterministic up to the solver tolerance, so a change of either figure is a change of the
method's first step and should update docs/still_water.md. Why it is not round-off, and why the
exact projection D G does not help with the MPS wall treatment: the solver/subflow.py docstring,
"One step from rest". The first step has no P_ALE history, so ``subflow.sound_speed`` does not
enter it.
"""

import numpy as np
import pytest

import solver
from solver.kinds import FLUID
from solver.scene import load_scene
from solver.simulation import Simulation

RHO_G = 1000.0 * 9.81
SETTLED = slice(1.0, 4.0)


@pytest.fixture(scope="module")
def still_water():
    return solver.run(load_scene("hydrostatic", ["method=subflow", "time.end=4.0"]))


@pytest.mark.slow
def test_completes_without_losing_particles(still_water):
    assert still_water.attrs["status"] == "completed"
    assert np.all(still_water.fluid_particles == still_water.fluid_particles[0])


@pytest.mark.slow
def test_subflow_pressure_is_hydrostatic_below_the_surface_that_is_there(still_water):
    settled = still_water.sel(time=SETTLED)
    y = still_water.probe_y.values
    p = settled.pressure.mean("time").values
    slope, intercept = np.polyfit(y, p, 1)
    h = intercept / -slope
    assert -slope == pytest.approx(RHO_G, rel=0.01)
    assert np.allclose(p, RHO_G * (h - y), rtol=0.01)
    level = float(settled.water_level.sel(gauge="middle").mean())
    assert abs(h - level) <= 0.3 / 40
    assert h == pytest.approx(0.3, rel=0.03)


@pytest.mark.slow
def test_subflow_pressure_is_steady_against_the_mps_pressure(still_water):
    settled = still_water.sel(time=SETTLED)
    ratio = settled.pressure.std("time") / settled.pressure_mps.std("time")
    assert np.all(ratio.values <= 0.2), ratio.values


#: largest |u_ALE| component / (g dt) after one step from rest: l0 divisor of H -> (anywhere,
#: at least H/4 from the walls and the surface), measured (see the module docstring)
ONE_STEP_LEVEL = {20: (0.3504, 0.1205), 40: (0.3563, 0.1187), 80: (0.3605, 0.1849)}


@pytest.mark.parametrize("division", sorted(ONE_STEP_LEVEL))
def test_one_step_on_a_resting_column_leaves_the_measured_subflow_velocity(division):
    depth = 0.3
    scene = load_scene(
        "hydrostatic", ["method=subflow", "time.end=0.01", f"resolution.l0={depth / division}"]
    )
    sim = Simulation(scene)
    sim._start()
    dt = sim.next_dt(0.0)
    sim.step(0.0, dt, dict(sim.loop.timers))
    fluid = sim.kind == FLUID
    x, y = sim.method.position_start[fluid].T  # r^0, the resting lattice
    component = np.abs(sim.method.velocity_ale[fluid]).max(axis=1) / (scene["gravity"] * dt)
    length = scene["tank"]["length"]
    deep = np.minimum.reduce([depth - y, x, length - x, y]) >= depth / 4
    anywhere, deep_level = ONE_STEP_LEVEL[division]
    assert component.max() == pytest.approx(anywhere, rel=0.05)
    assert component[deep].max() == pytest.approx(deep_level, rel=0.05)
