"""Fast tier: walls that hold (issue 24; docs/walls.md).

- :func:`solver.walls.wall_surface` puts a particle beyond the wall surface back on it and removes
  its outward normal velocity, and only that;
- a fluid particle aimed at a wall at the speed cap (the fastest any particle moves in a step)
  does not end any step beyond the wall surface with ``walls.surface_condition =
  no_penetration``, and does without it (so the condition is what holds it);
- ``guards.left_tank``: ``stop`` ends the run unstable, ``remove`` takes the particle out, counts
  it and goes on.
"""

import numba
import numpy as np
import pytest

import solver
from solver.kinds import FLUID, OUT
from solver.scene import load_scene
from solver.simulation import Simulation, threads_for
from solver.walls import wall_surface

LENGTH = 0.1
HEIGHT = 0.08
L0 = 0.005


def box(*overrides):
    """A small closed box with a block of water against the right wall (a multiple of l0)."""
    scene = {
        "name": "wall_box",
        "tank": {"length": LENGTH, "height": HEIGHT},
        "fluid": {"blocks": [{"x0": 0.05, "y0": 0.0, "x1": LENGTH, "y1": 0.03}]},
        "resolution": {"l0": L0},
        "time": {"end": 0.03, "output_interval": 0.001},
        "probes": {"P1": {"x": LENGTH, "y": 0.01}},
        "snapshots": [0.03],
    }
    return load_scene(scene, list(overrides))


def test_wall_surface_puts_back_only_what_is_beyond():
    position = np.array([[-0.01, 0.05], [0.11, -0.002], [0.05, 0.05], [0.05, 0.09], [-0.3, 0.0]])
    velocity = np.array([[-2.0, 1.0], [3.0, -1.0], [-1.0, 1.0], [0.0, 2.0], [-5.0, 0.0]])
    kind = np.array([FLUID, FLUID, FLUID, FLUID, 1], np.int8)  # the last one is a wall particle
    count, deepest = wall_surface(position, velocity, kind, 0.1, 0.08, True, 0.02, True)
    assert count == 3
    assert deepest == pytest.approx(0.01)
    np.testing.assert_array_equal(
        position[:4], [[0.0, 0.05], [0.1, 0.0], [0.05, 0.05], [0.05, 0.08]]
    )
    # outward normal velocity removed, tangential kept, a particle inside untouched
    np.testing.assert_array_equal(velocity[:4], [[0.0, 1.0], [0.0, 0.0], [-1.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(position[4], [-0.3, 0.0])
    # beyond the wall layers (reach) a particle has left the tank: measured, not put back
    position = np.array([[-0.05, 0.04]])
    count, deepest = wall_surface(position, velocity[:1], kind[:1], 0.1, 0.08, True, 0.02, True)
    assert (count, deepest) == (1, pytest.approx(0.05)) and position[0, 0] == -0.05
    # an open tank has no roof, and its side walls end at its height: above them a particle
    # is free, also beyond the side walls' plane
    position = np.array([[0.05, 0.09], [-0.01, 0.09], [-0.01, 0.07]])
    count, _ = wall_surface(position, np.zeros((3, 2)), kind[:3], 0.1, 0.08, False, 0.02, True)
    assert count == 1
    np.testing.assert_array_equal(position, [[0.05, 0.09], [-0.01, 0.09], [0.0, 0.07]])


def test_wall_surface_measures_without_correcting():
    position = np.array([[-0.01, 0.05]])
    velocity = np.array([[-2.0, 1.0]])
    count, deepest = wall_surface(
        position, velocity, np.array([FLUID], np.int8), 0.1, 0.08, True, 0.02, False
    )
    assert (count, deepest) == (1, pytest.approx(0.01))
    assert position[0, 0] == -0.01 and velocity[0, 0] == -2.0


def _aimed_run(*overrides):
    """A lone droplet 1.5 l0 from the right wall, above the water, shot at it at the speed cap.

    Alone it has zero pressure (a free-surface particle), and so have the wall particles it
    meets: only the collision model and the wall condition act, as on the droplet that left the
    5 mm dam break (docs/walls.md).
    """
    sim = Simulation(box(*overrides))
    fluid = np.nonzero(sim.kind == FLUID)[0]
    target = fluid[np.argmax(sim.position[fluid, 1])]
    sim.position[target] = (LENGTH - 1.5 * L0, 0.06)
    sim.velocity[target] = (sim.speed_cap, 0.0)
    sim._rebuild()
    sim._start()
    sim.loop.vmax = sim.speed_cap  # so the first step has the Courant time step of that speed
    beyond = []
    step = sim.step

    def step_and_look(t, dt, timers):
        out = step(t, dt, timers)
        x = sim.position[sim.kind == FLUID]
        beyond.append(
            max(-x[:, 0].min(), x[:, 0].max() - LENGTH, -x[:, 1].min(), x[:, 1].max() - HEIGHT)
        )
        return out

    sim.step = step_and_look
    ds = sim.run().to_dataset()
    return ds, np.array(beyond)


def test_a_particle_at_the_speed_cap_does_not_cross_the_wall():
    ds, beyond = _aimed_run()
    assert ds.attrs["status"] == "completed"
    assert beyond.max() <= 0.0
    # it did reach the surface: the condition acted, and says how deep the step had taken it
    assert int(ds.wall_corrected_particles.sum()) >= 1
    assert 0.0 < float(ds.wall_penetration.max()) < L0


def test_without_the_condition_the_same_particle_ends_a_step_beyond_the_wall():
    ds, beyond = _aimed_run("walls.surface_condition=none")
    assert beyond.max() > 0.0
    assert float(ds.wall_penetration.max()) == pytest.approx(beyond.max())


def _escapee(*overrides):
    """The box with one fluid particle already beyond the outer edge of the wall layers."""
    sim = Simulation(box(*overrides))
    fluid = np.nonzero(sim.kind == FLUID)[0]
    escapee = fluid[np.argmax(sim.position[fluid, 0])]
    sim.position[escapee] = (LENGTH + 5 * L0, 0.01)
    pid = sim.particle_id[escapee]
    sim._rebuild()
    return sim, pid


def test_left_tank_stop_ends_the_run_and_keeps_what_it_computed():
    sim, _ = _escapee()
    ds = sim.run().to_dataset()
    assert ds.attrs["status"].startswith("unstable: a particle left the tank at t=")
    assert ds.attrs["left_tank"] == "stop"
    assert ds.time.size >= 1
    # a run says how many threads it ran on: the caller's, fewer on a small scene
    assert ds.attrs["numba_threads"] == threads_for(len(sim.kind), numba.get_num_threads())


def test_left_tank_remove_counts_the_particle_and_goes_on():
    sim, pid = _escapee("guards.left_tank=remove")
    with pytest.warns(UserWarning, match="left the tank .* removed from the run"):
        ds = sim.run().to_dataset()
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["left_tank"] == "remove" and ds.attrs["removed_particles"] == 1
    n = ds.attrs["fluid_particles"]
    assert list(ds.removed_particles.values[[0, -1]]) == [0, 1]
    assert int(ds.fluid_particles[-1]) == n - 1
    # the snapshot keeps one column per particle id; the removed one is NaN
    x = ds.particle_x.isel(snapshot=-1).values
    assert x.shape == (n,) and np.isnan(x[pid]) and np.isfinite(np.delete(x, pid)).all()
    assert (sim.kind == OUT).sum() == 1


def test_the_5_mm_dam_break_holds_through_its_first_impact():
    """Regression tier (about 40 s): the run that lost a particle through the floor at the bottom
    right corner at t = 0.267 s (docs/walls.md) goes through the first impact at P1 (from about
    0.25 s) with every fluid particle inside the wall surface at every step end."""
    ds = solver.run(
        load_scene("dambreak", ["resolution.l0=0.005", "time.end=0.35", "snapshots=[0.35]"])
    )
    assert ds.attrs["status"] == "completed"
    assert ds.attrs["removed_particles"] == 0
    assert np.all(ds.fluid_particles == ds.attrs["fluid_particles"])
    x, y = ds.particle_x.values[-1], ds.particle_y.values[-1]
    assert x.min() >= 0.0 and x.max() <= 0.584 and y.min() >= 0.0 and y.max() <= 0.4
    # the impact happened in the run, and the wall condition is what kept steps inside
    assert float(ds.pressure.sel(probe="P1").max()) > 1000.0
    assert float(ds.wall_penetration.max()) < 0.5 * 0.005
