"""The thread count of a run: at most the caller's, one per PARTICLES_PER_THREAD particles
(solver.simulation.threads_for; why and the measurements: docs/performance.md)."""

import numba
import pytest

import solver
from solver.scene import load_scene
from solver.simulation import PARTICLES_PER_THREAD, Simulation, threads_for


def test_threads_for_caps_by_particles_and_by_the_caller():
    assert threads_for(10, 4) == 1
    assert threads_for(PARTICLES_PER_THREAD - 1, 2) == 1
    assert threads_for(2 * PARTICLES_PER_THREAD, 2) == 2
    assert threads_for(2 * PARTICLES_PER_THREAD, 1) == 1
    assert threads_for(100 * PARTICLES_PER_THREAD, 3) == 3


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
def test_a_small_run_uses_one_thread_and_gives_the_callers_count_back():
    scene = load_scene("dambreak", ["resolution.l0=0.02", "time.end=0.01", "snapshots=[]"])
    particles = len(Simulation(scene).kind)
    assert particles < PARTICLES_PER_THREAD
    before = numba.get_num_threads()
    numba.set_num_threads(2)
    try:
        one = solver.run(scene)
        assert numba.get_num_threads() == 2
        numba.set_num_threads(1)
        other = solver.run(scene)
    finally:
        numba.set_num_threads(before)
    assert one.attrs["numba_threads"] == other.attrs["numba_threads"] == 1
    # the same thread count: the same bits
    assert (one.pressure.values == other.pressure.values).all()
