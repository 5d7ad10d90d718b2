"""Face-averaged sensors (``outputs.sensor_faces``, solver.probes.sensor_pressure).

The sensor record is the trapezoid mean of the point estimator :func:`probe_pressure` at
``K = max(3, ceil(D / (l0 / 4)) + 1)`` points spaced uniformly over the sensor face, a segment
of the wall of length D centred on the probe.  On a square lattice of spacing l0 that is
symmetric about the face centre (a reflection across the centre maps the particles onto
themselves), with a field p along the wall:

- linear, ``p = p0 + g y``: the point estimate at the centre is p(c) (the weighted centroid of
  a symmetric cloud is its centre), and the points off the centre pair up symmetrically, their
  centroid offsets cancel, so the face mean is p(c) to round-off;
- quadratic, ``p = a y^2``: the face mean of p is ``a (c^2 + D^2 / 12)``.  The trapezoid rule
  over the K points adds ``a h^2 / 6`` (h = D / (K - 1): the error ``h^2 f'' / 12`` of the mean
  of ``f = a y^2``), and the point estimator has its own bias on a curved field, ``a m2`` with
  ``m2`` the second moment of its weight ``(1 - r / R)^2`` over the disc of radius R, which in
  the continuum is ``R^2 / 10`` (``(1/2) int r^3 w dr / int r w dr``).  The trapezoid mean is a
  convex combination of the point values, so ``mean - a (c^2 + D^2 / 12) - a h^2 / 6`` lies
  between the smallest and largest point error of the estimator at the K points (exact); and
  the lattice sum differs from the continuum second moment by O(l0^2 / R^2) of it, which gives
  the tolerance ``a l0^2 / 10`` around ``a (R^2 / 10 + h^2 / 6)``.
"""

import pickle

import numba
import numpy as np
import pytest
import xarray as xr

from solver import probes
from solver.analysis.statistics import scene_fingerprint
from solver.kinds import DUMMY, FLUID, WALL
from solver.scene import ConfigError, builtin_scenes, load_scene
from solver.simulation import Simulation

L0 = 0.01
RADIUS = 2.1 * L0


def _wall_lattice(rows=40):
    """Fluid in x > 0, wall particles in x < 0 (a wall surface at x = 0), rows at
    ``(j + 1/2) l0``, and one column of dummies that the estimator must skip."""
    i, j = np.meshgrid(np.arange(-7, 6), np.arange(rows), indexing="ij")
    position = np.column_stack([(i.ravel() + 0.5) * L0, (j.ravel() + 0.5) * L0])
    kind = np.where(position[:, 0] > 0.0, FLUID, WALL).astype(np.int8)
    kind[position[:, 0] < -6 * L0] = DUMMY
    return position, kind


def _face(position, kind, pressure, diameter, centre=(0.0, 0.2), along=(0.0, 1.0)):
    """(face mean, its points, the point estimates there, the point estimate at the centre)."""
    k_points = probes.face_points(diameter, L0)
    out = np.zeros(1)
    probes.sensor_pressure(
        position,
        kind,
        pressure,
        np.array([centre[0]]),
        np.array([centre[1]]),
        np.array([along[0]]),
        np.array([along[1]]),
        np.array([diameter]),
        np.array([k_points]),
        RADIUS,
        out,
    )
    offsets = (np.arange(k_points) - 0.5 * (k_points - 1)) * (diameter / (k_points - 1))
    qx = centre[0] + offsets * along[0]
    qy = centre[1] + offsets * along[1]
    points = np.zeros(k_points)
    probes.probe_pressure(position, kind, pressure, qx, qy, RADIUS, points)
    at_centre = np.zeros(1)
    probes.probe_pressure(
        position, kind, pressure, np.array([centre[0]]), np.array([centre[1]]), RADIUS, at_centre
    )
    return out[0], (qx, qy), points, at_centre[0]


def test_points_of_the_mean():
    assert probes.face_points(1e-9, L0) == 3
    assert probes.face_points(0.005, L0) == 3  # 2 quarter spacings: 3 points
    assert probes.face_points(0.02, L0) == 9
    assert probes.face_points(0.021, L0) == 10


@pytest.mark.parametrize("centre_y", [0.2, 0.205])  # between two rows, on a row
@pytest.mark.parametrize("diameter", [0.005, 0.02, 0.05])
def test_linear_field_gives_the_centre_value(diameter, centre_y):
    position, kind = _wall_lattice()
    pressure = 1000.0 + 5.0e3 * position[:, 1]
    mean, _, _, at_centre = _face(position, kind, pressure, diameter, centre=(0.0, centre_y))
    exact = 1000.0 + 5.0e3 * centre_y
    assert at_centre == pytest.approx(exact, rel=1e-14)
    assert mean == pytest.approx(at_centre, rel=1e-14)


@pytest.mark.parametrize("diameter", [0.005, 0.02, 0.05])
def test_quadratic_field_within_the_estimators_own_error(diameter):
    position, kind = _wall_lattice()
    a, c = 1.0e5, 0.2
    pressure = a * position[:, 1] ** 2
    mean, (_, qy), points, _ = _face(position, kind, pressure, diameter)
    h = diameter / (len(qy) - 1)
    exact = a * (c**2 + diameter**2 / 12.0)
    trapezoid = a * h**2 / 6.0
    errors = points - a * qy**2  # the point estimator's own error at each point of the face
    rounding = 1e-12 * exact
    assert errors.min() - rounding <= mean - exact - trapezoid <= errors.max() + rounding
    # its size: the weight's second moment R^2 / 10, to O(l0^2 / R^2) of it on a lattice
    assert mean - exact == pytest.approx(a * (RADIUS**2 / 10.0 + h**2 / 6.0), abs=a * L0**2 / 10)


def test_face_mean_is_the_trapezoid_mean_of_the_point_probe():
    # an irregular cloud and an irregular field: the kernel is the point estimator, point by point
    rng = np.random.default_rng(7)
    position, kind = _wall_lattice()
    position = position + rng.uniform(-0.3, 0.3, position.shape) * L0
    pressure = rng.uniform(0.0, 2000.0, position.shape[0])
    for along, centre in (((0.0, 1.0), (0.0, 0.2)), ((1.0, 0.0), (0.0, 0.2))):
        mean, _, points, _ = _face(position, kind, pressure, 0.033, centre, along)
        trapezoid = (0.5 * points[0] + points[1:-1].sum() + 0.5 * points[-1]) / (len(points) - 1)
        assert mean == pytest.approx(trapezoid, rel=1e-14)


def test_a_vanishing_face_is_the_point_probe():
    rng = np.random.default_rng(3)
    position, kind = _wall_lattice()
    position = position + rng.uniform(-0.3, 0.3, position.shape) * L0
    pressure = rng.uniform(0.0, 2000.0, position.shape[0])
    mean, _, _, at_centre = _face(position, kind, pressure, 1e-9)
    # three points 0.5 nm apart with weights 1/4, 1/2, 1/4: the first-order change cancels
    assert mean == pytest.approx(at_centre, rel=1e-12)


def test_a_dry_face_reads_zero():
    position, kind = _wall_lattice()
    mean, *_ = _face(position, kind, np.ones(position.shape[0]), 0.02, centre=(0.0, 1.0))
    assert mean == 0.0


# ---- the scene key --------------------------------------------------------------------


def _scene(**faces):
    return {
        "name": "sensor_test",
        "tank": {"length": 0.584, "height": 0.3},
        "fluid": {"blocks": [{"x0": 0.0, "y0": 0.0, "x1": 0.146, "y1": 0.292}]},
        "resolution": {"l0": 0.01},
        "time": {"end": 0.5, "output_interval": 0.01},
        "probes": {"P1": {"x": 0.584, "y": 0.02}, "P2": {"x": 0.2, "y": 0.1}},
        "outputs": {"sensor_faces": faces},
    }


def _error(config):
    with pytest.raises(ConfigError) as info:
        load_scene(config)
    message = str(info.value)
    assert len(message.splitlines()) == 1, message
    assert message.startswith("scene: "), message
    return message


def test_default_is_no_sensor():
    config = _scene()
    del config["outputs"]
    assert load_scene(config)["outputs"]["sensor_faces"] == {}
    assert load_scene(_scene(P1=0.005))["outputs"]["sensor_faces"] == {"P1": 0.005}


def test_unknown_probe_rejected():
    assert _error(_scene(P9=0.005)) == (
        "scene: outputs.sensor_faces.P9 = 0.005 is not allowed: P9 is not a probe of the "
        "scene; probes: P1, P2"
    )


@pytest.mark.parametrize("diameter", [0.0, -0.005])
def test_diameter_not_positive_rejected(diameter):
    assert _error(_scene(P1=diameter)) == (
        f"scene: outputs.sensor_faces.P1 = {diameter!r} is not allowed: must be a number > 0"
    )


@pytest.mark.parametrize("diameter", ["5 mm", True, None])
def test_diameter_not_a_number_rejected(diameter):
    assert "outputs.sensor_faces.P1 = " in _error(_scene(P1=diameter))


def test_probe_off_the_wall_rejected():
    message = _error(_scene(P2=0.005))
    assert message.startswith("scene: outputs.sensor_faces.P2 = 0.005 is not allowed: ")
    assert "needs a probe on one tank wall" in message and "is on no wall" in message


def test_probe_in_a_corner_rejected():
    config = _scene(P3=0.005)
    config["probes"]["P3"] = {"x": 0.0, "y": 0.0}
    assert "is a corner, on two walls" in _error(config)


def test_face_beyond_the_wall_rejected():
    message = _error(_scene(P1=0.05))  # 25 mm below a probe 20 mm above the floor
    assert message == (
        "scene: outputs.sensor_faces.P1 = 0.05 is not allowed: the face must lie on the right "
        "wall, 0 <= y <= 0.3: a diameter <= 0.04 m for probe P1 at y = 0.02"
    )
    assert load_scene(_scene(P1=0.04))["outputs"]["sensor_faces"]["P1"] == 0.04


def test_floor_probe_has_a_horizontal_face():
    config = _scene(F1=0.02)
    config["probes"]["F1"] = {"x": 0.3, "y": 0.0}
    load_scene(config)
    assert probes.probe_walls(0.3, 0.0, 0.584, 0.3, True) == [("floor", (1.0, 0.0))]
    assert probes.probe_walls(0.584, 0.1, 0.584, 0.3, True) == [("right", (0.0, 1.0))]


def test_a_recording_key_the_fingerprint_leaves_out():
    for name in builtin_scenes():
        scene = load_scene(name)
        probe = next(
            (p for p, at in scene["probes"].items() if at["x"] in (0.0, scene["tank"]["length"])),
            None,
        )
        if probe is None:
            continue
        with_sensor = load_scene(name, [f"outputs.sensor_faces={{{probe}: 0.004}}"])
        assert scene_fingerprint(with_sensor) == scene_fingerprint(scene), name


# ---- runs -----------------------------------------------------------------------------


class _Killed(Exception):
    pass


HYDROSTATIC = ["resolution.l0=0.02", "time.end=0.1", "time.output_interval=0.01"]


@pytest.mark.parametrize("method", ["original", "subflow"])
def test_still_water_sensor_reads_the_probe(method):
    scene = load_scene(
        "hydrostatic",
        [*HYDROSTATIC, f"method={method}", "outputs.sensor_faces={d150: 0.02, d250: 0.02}"],
    )
    ds = Simulation(scene).run().to_dataset()
    assert ds.attrs["status"] == "completed"
    variables = ["sensor_pressure"] + (["sensor_pressure_mps"] if method == "subflow" else [])
    assert [v for v in ds.data_vars if v.startswith("sensor_")] == variables
    assert list(ds["sensor"].values) == ["d250", "d150"]  # in the order of the probes
    np.testing.assert_array_equal(ds["sensor_diameter"].values, [0.02, 0.02])
    assert ds["sensor_diameter"].attrs["units"] == "m"
    np.testing.assert_array_equal(ds["sensor_points"].values, [5, 5])  # 0.02 / (l0 / 4) + 1
    for variable in variables:
        sensor = ds[variable]
        assert sensor.dims == ("time", "sensor")
        assert sensor.attrs["units"] == "Pa" and "sensor face" in sensor.attrs["long_name"]
        point = ds[variable.removeprefix("sensor_")].sel(probe=["d250", "d150"]).values
        # still water: the field is linear along the face, so the face mean is the point value
        # (measured: within 0.13 %; both read 0 in the sample at t = 0)
        np.testing.assert_allclose(sensor.values, point, rtol=0.01)


def test_without_sensor_faces_no_sensor_record():
    ds = Simulation(load_scene("hydrostatic", [*HYDROSTATIC, "time.end=0.02"])).run().to_dataset()
    assert not [name for name in ds.variables if name.startswith("sensor")]


def test_resumed_run_with_sensors_is_bit_identical():
    scene = load_scene(
        "dambreak",
        [
            "resolution.l0=0.02",
            "time.end=0.1",
            "time.output_interval=0.005",
            "snapshots=[]",
            "outputs.sensor_faces={P1: 0.02}",
        ],
    )
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        straight = Simulation(scene).run().to_dataset()
        saved = {}

        def checkpoint(state):
            saved["calls"] = saved.get("calls", 0) + 1
            if saved["calls"] == 20:  # mid-run
                saved["state"] = pickle.dumps(state)
                raise _Killed

        with pytest.raises(_Killed):
            Simulation(scene).run(checkpoint=checkpoint, checkpoint_interval=0.0)
        resumed = pickle.loads(saved["state"]).run().to_dataset()
    finally:
        numba.set_num_threads(threads)
    assert "sensor_pressure" in straight and np.isfinite(straight["sensor_pressure"]).all()
    xr.testing.assert_identical(straight.drop_attrs(), resumed.drop_attrs())
