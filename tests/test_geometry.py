"""Initial particle arrangement: fluid blocks, wall and dummy layers."""

import numpy as np
import pytest

from solver import geometry
from solver.config import resolve
from solver.kinds import DUMMY, FLUID, WALL
from solver.scene import load_scene


def build_particles(scene):
    return geometry.build_particles(resolve(scene))


def tank_bounds(scene):
    return geometry.tank_bounds(resolve(scene))


def _scene(fluid=None, **tank):
    return load_scene(
        {
            "name": "box",
            "tank": {"length": 0.2, "height": 0.1, **tank},
            "fluid": {"blocks": [{"x0": 0.0, "y0": 0.0, "x1": 0.1, "y1": 0.05}], **(fluid or {})},
            "resolution": {"l0": 0.01},
            "time": {"end": 0.1, "output_interval": 0.01},
        }
    )


def test_counts_and_positions():
    position, kind = build_particles(_scene())
    fluid = position[kind == FLUID]
    assert len(fluid) == 10 * 5
    assert np.isclose(fluid[:, 0].min(), 0.005) and np.isclose(fluid[:, 1].max(), 0.045)
    # closed box, 2 wall + 2 dummy layers: rings of (20 + 2k) x (10 + 2k) lattice points
    rings = [
        (20 + 2 * (k + 1)) * (10 + 2 * (k + 1)) - (20 + 2 * k) * (10 + 2 * k) for k in range(4)
    ]
    assert (kind == WALL).sum() == sum(rings[:2])
    assert (kind == DUMMY).sum() == sum(rings[2:])
    wall = position[kind == WALL]
    assert np.isclose(wall[:, 0].min(), -0.015) and np.isclose(wall[:, 1].max(), 0.115)


def test_open_tank_has_no_roof():
    position, kind = build_particles(_scene(roof=False))
    solid = position[kind != FLUID]
    assert solid[:, 1].max() < 0.1
    assert tank_bounds(_scene(roof=False))[3] > 0.1


def test_layer_counts_are_configurable():
    position, kind = build_particles(_scene(wall_layers=1, dummy_layers=3))
    wall = position[kind == WALL]
    assert np.isclose(wall[:, 0].min(), -0.005)
    assert np.isclose(position[kind == DUMMY][:, 0].min(), -0.035)


def test_perturbation_moves_only_fluid_particles_by_at_most_its_amplitude():
    exact, kind = build_particles(_scene())
    moved, kind_moved = build_particles(_scene(fluid={"perturbation": 0.1, "seed": 3}))
    assert np.array_equal(kind, kind_moved)
    shift = moved - exact
    fluid = kind == FLUID
    assert np.all(shift[~fluid] == 0.0)
    assert np.abs(shift[fluid]).max() <= 0.1 * 0.01
    # every particle moved, and the shifts fill the allowed square (uniform, not a constant)
    assert np.all(np.abs(shift[fluid]).max(axis=1) > 0.0)
    assert np.abs(shift[fluid]).max() > 0.08 * 0.01
    assert abs(shift[fluid].mean()) < 0.03 * 0.01


def test_perturbation_is_reproducible_and_the_seed_matters():
    first, _ = build_particles(_scene(fluid={"perturbation": 0.05, "seed": 1}))
    again, _ = build_particles(_scene(fluid={"perturbation": 0.05, "seed": 1}))
    other, _ = build_particles(_scene(fluid={"perturbation": 0.05, "seed": 2}))
    assert np.array_equal(first, again)
    assert not np.array_equal(first, other)


def _largest_hole(position, kind, scene):
    """Largest distance (in l0) from a point of the solid band around the tank to a solid particle.

    The band is the wall and dummy layers' region (between the wall surface and the outer edge of
    the layers), sampled at l0 / 10: a closed lattice of spacing about l0 gives sqrt(2) / 2.
    """
    from scipy.spatial import cKDTree

    l0 = scene["resolution"]["l0"]
    xmin, xmax, ymin, ymax = tank_bounds(scene)
    length, height = scene["tank"]["length"], scene["tank"]["height"]
    gx, gy = np.meshgrid(np.arange(xmin, xmax, l0 / 10), np.arange(ymin, ymax, l0 / 10))
    points = np.column_stack([gx.ravel(), gy.ravel()])
    # inside the solid band, half a spacing from its outer edge (the lattice ends there)
    outside = (points[:, 0] < 0) | (points[:, 0] > length) | (points[:, 1] < 0)
    outside |= points[:, 1] > height
    edge = 0.5 * l0
    inner = (points[:, 0] > xmin + edge) & (points[:, 0] < xmax - edge)
    inner &= (points[:, 1] > ymin + edge) & (points[:, 1] < ymax - edge)
    band = points[outside & inner]
    distance, _ = cKDTree(position[kind != FLUID]).query(band)
    return distance.max() / l0


@pytest.mark.parametrize(
    ("name", "l0"),
    [
        (name, l0)
        for name in ("dambreak", "dambreak_lobovsky", "sloshing_T1.3")
        for l0 in (0.003, 0.005, 0.006, 0.007, 0.008, 0.014)
    ]
    + [("dambreak_lobovsky", 0.02)],
)
def test_walls_have_no_slot_at_any_spacing(name, l0):
    """Issue 24: at 5 and 6 mm the dam break lost a particle through a 1.8 l0 slot at a far corner.

    With ``tank.wall_fit`` every point of the wall band is within 0.72 l0 of a solid particle
    (a square lattice of spacing l0: 0.707); on the fluid lattice the slot leaves more (0.78 to
    0.9 l0 here) where the length or the height is not a multiple of l0.
    """
    scene = load_scene({**load_scene(name), "resolution": {"l0": l0}})
    position, kind = build_particles(scene)
    assert _largest_hole(position, kind, scene) < 0.72
    # walls on the lattice of the fluid particles where the tank does not fit it: the slot
    tank = scene["tank"]
    if any(abs(e / l0 - round(e / l0)) > 1e-6 for e in (tank["length"], tank["height"])):
        unfit = load_scene({**scene, "tank": {**tank, "wall_fit": False}})
        assert _largest_hole(*build_particles(unfit), unfit) > 0.75


def test_wall_fit_keeps_the_lattice_where_the_tank_fits_it():
    """A tank that is a multiple of l0 gets exactly the lattice it had without the fit."""
    fit = build_particles(_scene())
    unfit = build_particles(_scene(wall_fit=False))
    assert np.array_equal(fit[0], unfit[0]) and np.array_equal(fit[1], unfit[1])
