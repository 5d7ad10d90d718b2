"""Regression tier: still water at l0 = H/40 with the present method (sub-flow, eqs. 8-11).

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

One requirement is not met and stays a strict xfail: one sub-flow step on the resting initial
lattice should leave u_ALE at rest to round-off, but the Laplacian of eq. (10) is that of eq. (3),
not the product of the divergence and gradient of eqs. (9) and (11), so the first pressure is
only approximately hydrostatic (measured: |u_ALE| up to 0.107 g dt deep in the column, 0.357 g dt
anywhere, after one step); later steps correct it, as the settled averages above show.  (The
first step has no P_ALE history, so ``subflow.sound_speed`` does not enter it.)  The exact
projection does not help either: with eq. (10) built as D G from the corrected operators (a
scipy prototype on this lattice, 1,874 unknowns, direct solve) one step leaves 0.0023 g dt (at
the Dirichlet particles in the top corners), but P_ALE on the wall
particles is not determined by it (up to 1.4e9 Pa, against 3 kPa hydrostatic) and reaches
0.83 MPa at the fluid particles in the corners; G also has the checkerboard null space of wide
gradient stencils (|G (-1)^(i+j)| = 1e-12 in the interior).  The wall pressure is what the
probes read, so D G needs a different wall condition than the MPS step's.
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


def test_completes_without_losing_particles(still_water):
    assert still_water.attrs["status"] == "completed"
    assert np.all(still_water.fluid_particles == still_water.fluid_particles[0])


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


def test_subflow_pressure_is_steady_against_the_mps_pressure(still_water):
    settled = still_water.sel(time=SETTLED)
    ratio = settled.pressure.std("time") / settled.pressure_mps.std("time")
    assert np.all(ratio.values <= 0.2), ratio.values


@pytest.mark.xfail(strict=True, reason="eq. (10) Laplacian is not D G (see module docstring)")
def test_one_step_on_a_resting_column_leaves_the_subflow_at_rest():
    sim = Simulation(load_scene("hydrostatic", ["method=subflow", "time.end=0.01"]))
    sim._start()
    dt = sim.next_dt(0.0)
    sim.step(0.0, dt, dict(sim.loop.timers))
    fluid = sim.kind == FLUID
    assert np.abs(sim.velocity_ale[fluid]).max() <= 1e-10 * 9.81 * dt
