"""The cost model (solver.cost) against a hand count on a small scene."""

import math

import pytest

from solver.config import resolve
from solver.cost import (
    BASE_BYTES,
    estimate_bytes,
    estimated_steps,
    estimated_work,
    particle_count,
    reference_speed,
    time_step_limits,
)
from solver.geometry import build_particles
from solver.kinds import FLUID
from solver.methods import METHODS
from solver.scene import load_scene

#: the hydrostatic column (0.3 m deep in a closed 0.3 m x 0.4 m tank) at l0 = 5 cm
SMALL = ["resolution.l0=0.05"]


def _small(method="original"):
    return load_scene("hydrostatic", [*SMALL, f"method={method}"])


def test_particles_of_a_small_scene_by_hand():
    scene = _small()
    # 6 x 8 lattice points inside, 2 wall + 2 dummy layers on every side (roof included):
    # (6 + 8) x (8 + 8) - 6 x 8 = 176 solid; the 0.3 m column holds 6 x 6 = 36 fluid points
    assert particle_count(scene) == (212, 36)
    _, kind = build_particles(resolve(scene))
    assert len(kind) == 212 and int((kind == FLUID).sum()) == 36


def test_time_step_cap_and_steps_by_hand():
    scene = _small()
    speed = math.sqrt(2 * 9.81 * 0.3)
    assert reference_speed(scene) == pytest.approx(speed, rel=1e-15)
    dt_max, dt_min = time_step_limits(scene)
    assert dt_max == pytest.approx(0.2 * 0.05 / speed, rel=1e-15)
    assert dt_min == pytest.approx(dt_max / 10, rel=1e-15)
    assert estimated_steps(scene) == pytest.approx(2.0 / dt_max, rel=1e-15)
    fixed = load_scene("hydrostatic", [*SMALL, "time.dt_max=0.001"])
    assert time_step_limits(fixed)[0] == 0.001 and estimated_steps(fixed) == pytest.approx(2000)


def test_work_and_memory_per_method():
    original, subflow = _small("original"), _small("subflow")
    steps = estimated_steps(original)
    assert estimated_work(original) == pytest.approx(212 * steps, rel=1e-15)
    assert estimated_work(subflow) == pytest.approx(2.0 * 212 * steps, rel=1e-15)
    # default radii: the per-particle bytes are the dict's, unscaled; 201 samples of 4 probes
    # (pressure and its MPS twin), 1 gauge and 12 diagnostics; no snapshots in this scene
    series = 201 * (4 * 2 + 1 + 12) * 8
    for scene in (original, subflow):
        per_particle = METHODS[scene["method"]].bytes_per_particle
        expected = BASE_BYTES + 212 * per_particle + series
        assert estimate_bytes(scene) == pytest.approx(expected, rel=1e-12)
