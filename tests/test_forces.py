"""The wall force balance (issue 18, requirement 2): the end-wall force kernel, the window
algebra of solver.analysis.forces, and a tank under a constant acceleration, where both wall
forces follow from hydrostatics in the tilted frame and their difference is M a."""

import json

import numpy as np
import pytest
import xarray as xr

from solver import probes
from solver.analysis import forces
from solver.kinds import DUMMY, FLUID, WALL
from solver.motion import smoothstep
from solver.scene import load_scene
from solver.simulation import run

RHO, G = 1000.0, 9.81


def _column(l0, depth=0.1, layers=3):
    """Fluid lattice in 0 < x < 0.2, 0 < y < depth, a left wall of ``layers`` rows (the last
    one dummy) and a floor under both; every particle carries p = rho g max(depth - y, 0)."""
    xs = (np.arange(round(0.2 / l0)) + 0.5) * l0
    ys = (np.arange(round(depth / l0)) + 0.5) * l0
    fluid = np.array([(x, y) for x in xs for y in ys])
    wall_x = -(np.arange(layers) + 0.5) * l0
    wall = np.array([(x, y) for x in wall_x for y in np.concatenate([-ys[:layers][::-1], ys])])
    floor = np.array([(x, y) for x in xs for y in -(np.arange(layers) + 0.5) * l0])
    position = np.vstack([fluid, wall, floor])
    kind = np.concatenate(
        [
            np.full(len(fluid), FLUID),
            np.where(np.isclose(wall[:, 0], wall_x[-1]), DUMMY, WALL),
            np.where(np.isclose(floor[:, 1], -(layers - 0.5) * l0), DUMMY, WALL),
        ]
    ).astype(np.int8)
    pressure = RHO * G * np.maximum(depth - position[:, 1], 0.0)
    return position, kind, pressure


def test_wall_force_of_a_hydrostatic_column():
    """F = rho g d^2 / 2 for a linear pressure field: the midpoint rule of the probe estimator
    along the wall is exact for a linear field except in the cells at the surface (there the
    estimator sees particles below the point only), so the error is O(l0^2 / d^2)."""
    depth = 0.1
    exact = 0.5 * RHO * G * depth**2
    errors = []
    for l0 in (0.01, 0.005, 0.0025):
        position, kind, pressure = _column(l0, depth)
        out = np.zeros(2)
        probes.wall_forces(position, kind, pressure, np.array([0.0, 5.0]), 0.3, l0, 1.5 * l0, out)
        assert out[1] == 0.0  # no particle near x = 5 m
        errors.append(out[0] / exact - 1.0)
    # measured: +1.25 (l0 / d)^2 at every spacing (+1.25 % at 10 mm, +0.078 % at 2.5 mm)
    for l0, error in zip((0.01, 0.005, 0.0025), errors, strict=True):
        assert 0.0 < error < 1.5 * (l0 / depth) ** 2
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.1), orders


def test_fluid_momentum_counts_fluid_particles_only():
    velocity = np.array([[1.0, 5.0], [2.0, 0.0], [7.0, 7.0]])
    kind = np.array([FLUID, FLUID, WALL], np.int8)
    assert probes.fluid_momentum(velocity, kind, 0.5) == pytest.approx(1.5)


def _synthetic_run(accel_amplitude=2.0):
    """A run whose wall forces satisfy the balance exactly: P = 0.3 sin(5 t),
    F_left - F_right = dP/dt + M a with a = a0 cos(3 t), M = 1000 * 0.01^2 * 50 = 5 kg/m."""
    t = np.arange(0.0, 1.0 + 1e-9, 0.001)
    momentum = 0.3 * np.sin(5 * t)
    accel = accel_amplitude * np.cos(3 * t)
    mass = 5.0
    right = 10.0 + np.sin(7 * t)
    left = right + 1.5 * np.cos(5 * t) + mass * accel
    scene = {"fluid": {"density": 1000.0}}
    return xr.Dataset(
        {
            "wall_force": (("time", "wall"), np.column_stack([left, right])),
            "fluid_momentum": ("time", momentum),
            "tank_acceleration": ("time", accel),
            "fluid_particles": ("time", np.full(t.size, 50)),
        },
        coords={"time": t, "wall": ["left", "right"]},
        attrs={"scene_json": json.dumps(scene), "l0": 0.01},
    )


def test_force_balance_of_a_run_that_satisfies_it():
    table = forces.force_balance(_synthetic_run())
    assert len(table) == 200
    summary = forces.balance_summary(table)
    # the window means are exact integrals of the linear interpolation: error O(dt^2)
    assert summary["relative_error"] < 1e-5
    assert summary["slope"] == pytest.approx(1.0, abs=1e-5)
    # a pressure that carries 80 % of the load has slope 0.8
    half = _synthetic_run()
    half["wall_force"] = 0.8 * half["wall_force"]
    slope = forces.balance_summary(forces.force_balance(half))["slope"]
    assert slope == pytest.approx(0.8, abs=1e-4)
    # a wrong mass (the acceleration term off by 10 %) is seen
    ds = _synthetic_run()
    ds["tank_acceleration"] = 1.1 * ds["tank_acceleration"]
    assert forces.balance_summary(forces.force_balance(ds))["relative_error"] > 0.05


def test_force_balance_needs_the_wall_forces():
    with pytest.raises(KeyError, match="outputs.wall_forces"):
        forces.force_balance(_synthetic_run(), "wall_force_mps")


@pytest.fixture(scope="module")
def accelerated_tank(tmp_path_factory):
    """A 0.3 m tank with 0.06 m of water at l0 = 10 mm, accelerated from rest to a = 0.5 m/s^2
    with a quintic ramp over 2 s (2.4 natural periods, T_1 = 0.83 s, so the ramp hardly excites
    sloshing), then held at a: a `table` motion x(t) = double integral of a(t).  Sub-flow method,
    so one run gives both pressures (the particle motion is the original method's)."""
    a0, ramp, end = 0.5, 2.0, 3.5
    t = np.arange(0.0, end + 0.5, 0.002)
    accel = a0 * smoothstep(t / ramp)[0]
    speed = np.concatenate([[0.0], np.cumsum(0.5 * (accel[1:] + accel[:-1]) * np.diff(t))])
    x = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    path = tmp_path_factory.mktemp("motion") / "accelerate.csv"
    np.savetxt(path, np.column_stack([t, x]), delimiter=",", header="t,x", comments="")
    scene = load_scene(
        "sloshing_T1.3",
        overrides=[
            "resolution.l0=0.01",
            "method=subflow",
            f"motion={{kind: table, file: {path}}}",
            f"time.end={end}",
            "time.output_interval=0.001",
            "snapshots=[]",
            "outputs.wall_forces=true",
            "tank={length: 0.3, height: 0.3}",
            "fluid.blocks=[{x0: 0.0, y0: 0.0, x1: 0.3, y1: 0.06}]",
            "probes={P1_left: {x: 0.0, y: 0.05}}",
            "gauges={}",
        ],
    )
    return run(scene), a0


def test_accelerated_tank_wall_forces_are_hydrostatic_in_the_tilted_frame(accelerated_tank):
    """After the ramp the free surface tilts by a / g: depths h +- (L / 2) a / g at the walls,
    forces rho g h_w^2 / 2 (22.44 and 13.44 N/m), difference M a = rho L h a = 9.0 N/m.

    Tolerances from the spread over realizations (t = 2-3.5 s, l0 = 10 mm, 6 particle rows;
    measured on 9 of them: the exact lattice on 1 and 2 threads and seeds 1-7 on 1 thread, an
    AMD EPYC host): each wall force within -4.75 % .. +1.5 % of the tilted hydrostatics (MPS)
    and -3.0 % .. +1.2 % (P_ALE); the difference -9.5 % .. +3.9 % (MPS, median -4.7 %) and
    -5.6 % .. +0.6 % (P_ALE), the residual sloshing left by the ramp in a 1.5 s window.
    (An earlier host gave -1.0 % and +1.7 % for the MPS difference, two realizations.)  The
    bands below are about 1.3 times the largest of these; a wrong wall length, density or sign
    is off by far more.
    """
    ds, a0 = accelerated_tank
    assert ds.attrs["status"] == "completed"
    length, depth = 0.3, 0.06
    rise = 0.5 * length * a0 / G
    exact = 0.5 * RHO * G * np.array([(depth + rise) ** 2, (depth - rise) ** 2])
    late = ds.sel(time=slice(2.0, None))
    for name in ("wall_force", "wall_force_mps"):
        force = late[name].mean("time").to_numpy()
        assert np.all(np.abs(force / exact - 1.0) < 0.06), (name, force, exact)
        net = force[0] - force[1]
        assert abs(net / (RHO * length * depth * a0) - 1.0) < 0.12, (name, net)


def test_accelerated_tank_momentum_balance(accelerated_tank):
    """The balance over 5 ms windows: its mean error is small (the load is right on average)
    while the window-to-window error is the pressure noise of each method.

    Measured over the whole run on the 9 realizations above: mean error / M a -7.2 % .. +0.9 %
    (MPS, median -3.5 %: the fluid also feels the walls through the collision model and the
    non-conservative pressure gradient of eq. (7), which the wall pressure does not carry) and
    -2.8 % .. +0.1 % (P_ALE); RMS error / RMS momentum rate 0.21-0.26 (MPS) and 0.49-0.63
    (P_ALE: the sub-flow pressure is not the pressure that moves the particles).
    """
    ds, a0 = accelerated_tank
    target = RHO * 0.3 * 0.06 * a0
    mps = forces.balance_summary(forces.force_balance(ds, "wall_force_mps"))
    ale = forces.balance_summary(forces.force_balance(ds, "wall_force"))
    for summary, band in ((mps, 0.10), (ale, 0.04)):
        assert summary["windows"] == 700
        assert abs(summary["mean_error"]) < band * target
    assert mps["relative_error"] < 0.35
    assert ale["relative_error"] < 0.8


def test_p_ale_balances_the_momentum_of_its_own_velocity_field(accelerated_tank):
    """``subflow_momentum`` is the momentum of u_ALE, the field P_ALE acts on. Against it the
    balance of P_ALE closes about as well as the MPS pressure's against the particles (RMS
    error / RMS rate 0.214 on the exact lattice and seed 1, 1 thread) and far better than
    against the particles (0.49-0.63): the sub-flow is consistent with its pressure, and the
    P_ALE error of the particle balance is the sub-flow's drift from the particle flow."""
    ds, a0 = accelerated_tank
    target = RHO * 0.3 * 0.06 * a0
    own = forces.balance_summary(
        forces.force_balance(ds, "wall_force", momentum="subflow_momentum")
    )
    particles = forces.balance_summary(forces.force_balance(ds, "wall_force"))
    assert abs(own["mean_error"]) < 0.04 * target
    assert own["relative_error"] < 0.3
    assert own["relative_error"] < 0.6 * particles["relative_error"]
    assert ds["subflow_momentum"].attrs["units"] == "kg s-1"
    with pytest.raises(KeyError, match="subflow_momentum"):
        forces.force_balance(_synthetic_run(), "wall_force", momentum="subflow_momentum")
