"""Regression tier: the dam break at a coarse spacing against Martin & Moyce (1952), Table 2.

Tolerance: RMS of Z = x / a over the Table 2 points before the front reaches the far wall, at
most 0.45 at l0 = 8 mm (18 particles across the column).  Numerical fronts lead the measured one:
the experiment's front lags while the column is released and by floor friction, and Koshizuka &
Oka (1996) and later MPS/VOF results run ahead by about 0.2-0.4 in Z at T = 2-3.  We measured
0.30 at l0 = 4 mm and 0.23 at 8 mm; a frozen front (Z = 1) or a front twice as fast gives an RMS
above 1, so the test separates right from wrong.

Realizations (issue 17, requirement 5): every assertion was re-run on the exact lattice with 1
and 2 numba threads and with the start displaced by 1e-6 l0 (``fluid.perturbation=1e-6``,
``fluid.seed`` 11, 12, 13).  Measured over these five: front RMS 0.2295-0.2308 (bound 0.45);
largest front position 0.5861-0.5865 m (0.584 +- 0.02); P1 exactly zero before 0.15 s in all;
total energy at most 1.00017 times the initial (bound 1.02).  These are the front before the
first impact and are not chaotic.  The P1 maximum is the first-impact peak of one realization
and is chaotic: 12166, 12166, 6209, 12374 and 8951 Pa, a factor two between realizations, so it
is held only to a bound six times below the smallest (1000 Pa: the surge arrived and loads the
wall), not to a value.
"""

import numpy as np
import pytest

import solver
from solver.analysis.reference import martin_moyce_surge_front
from solver.analysis.theory import surge_front_nondim
from solver.scene import load_scene

A = 0.146  # column width (m)
LENGTH = 0.584


@pytest.fixture(scope="module")
def dambreak():
    scene = load_scene(
        "dambreak",
        ["resolution.l0=0.008", "time.end=0.3", "time.output_interval=0.002", "snapshots=[0.1]"],
    )
    return solver.run(scene)


def _front_rms(ds):
    T, Z = surge_front_nondim(ds.time.values, ds.surge_front.values, A)
    ref = martin_moyce_surge_front()
    ref = ref[(ref["Z"] < LENGTH / A) & (ref["T"] <= T.max())]
    return float(np.sqrt(np.mean((np.interp(ref["T"], T, Z) - ref["Z"]) ** 2)))


def test_completes(dambreak):
    assert dambreak.attrs["status"] == "completed"


def test_surge_front_against_martin_moyce(dambreak):
    assert _front_rms(dambreak) < 0.45


def test_front_reaches_the_far_wall_and_loads_p1(dambreak):
    assert float(dambreak.surge_front.max()) == pytest.approx(LENGTH, abs=0.02)
    before = dambreak.pressure.sel(probe="P1", time=slice(0.0, 0.15))
    assert float(np.abs(before).max()) == 0.0  # dry wall before the surge arrives
    assert float(dambreak.pressure.sel(probe="P1").max()) > 1000.0


def test_energy_is_bounded_by_the_initial_potential_energy(dambreak):
    total = dambreak.kinetic_energy + dambreak.potential_energy
    assert float(total.max()) <= float(total[0]) * 1.02


def test_snapshot_holds_every_fluid_particle(dambreak):
    assert dambreak.particle_x.shape == (1, int(dambreak.fluid_particles[0]))
    assert float(dambreak.snapshot_time[0]) >= 0.1
