"""Output: sample buffers, the xarray Dataset with CF attributes, and atomic netCDF writing."""

import json
import os
import subprocess
import tempfile
from pathlib import Path

import numba
import numpy as np
import xarray as xr

from solver import probes
from solver.config import resolve
from solver.version import __version__

TIMERS = ("neighbours", "explicit", "pressure_assembly", "pressure_solve", "subflow", "output")

#: (units, long_name) of the time series variables of every run; a method adds its own
#: (:attr:`solver.methods.base.Method.variables`)
VARIABLES = {
    "pressure": ("Pa", "wall pressure at the probe (the method's pressure)"),
    "sensor_pressure": (
        "Pa",
        "wall pressure averaged over the sensor face (the method's pressure; outputs.sensor_faces)",
    ),
    "water_level": ("m", "free-surface height above the floor at the gauge"),
    "surge_front": ("m", "dam-break surge front position from the back wall"),
    "dt": ("s", "time step of the last step before the sample"),
    "pressure_iterations": ("1", "mean pressure-solver iterations per step since the last sample"),
    "kinetic_energy": ("J m-1", "fluid kinetic energy per unit depth in the tank frame"),
    "potential_energy": ("J m-1", "fluid potential energy per unit depth above the floor"),
    "max_speed": ("m s-1", "largest fluid particle speed in the tank frame"),
    "free_surface_particles": ("1", "number of free-surface (Dirichlet) particles"),
    "fluid_particles": ("1", "number of fluid particles in the run (less the removed ones)"),
    "removed_particles": (
        "1",
        "fluid particles removed from the run after leaving the tank (guards.left_tank), so far",
    ),
    "wall_penetration": (
        "m",
        "deepest fluid particle beyond the wall surface at a step end since the last sample, "
        "before walls.surface_condition",
    ),
    "wall_corrected_particles": (
        "1",
        "fluid particles beyond the wall surface at step ends since the last sample (put back "
        "on it by walls.surface_condition = no_penetration)",
    ),
    "speed_limited_particles": (
        "1",
        "fluid particles slowed to the speed cap since the last sample",
    ),
    "steps": ("1", "time steps taken up to the sample"),
    "tank_displacement": ("m", "horizontal tank displacement x_tank(t)"),
    "tank_acceleration": ("m s-2", "horizontal tank acceleration x_tank''(t)"),
    "tank_angle": ("rad", "tank roll angle theta(t), anticlockwise positive"),
    "tank_angular_velocity": ("rad s-1", "tank roll rate theta'(t)"),
    "tank_angular_acceleration": ("rad s-2", "tank roll angular acceleration theta''(t)"),
    "wall_force": (
        "N m-1",
        "horizontal force of the fluid on the end wall per unit breadth, along the wall's "
        "outward normal (the method's wall pressure integrated over the wall)",
    ),
    "fluid_momentum": ("kg s-1", "horizontal fluid momentum per unit breadth in the tank frame"),
}

#: the end walls of ``outputs.wall_forces``: name and which x of the tank (0 or its length)
WALLS = ("left", "right")

#: the snapshot fields of every run; a method adds its own (``snapshot_variables``)
SNAPSHOT_VARIABLES = {
    "particle_x": ("m", "particle x position in the tank frame"),
    "particle_y": ("m", "particle y position in the tank frame"),
    "particle_u": ("m s-1", "particle x velocity in the tank frame"),
    "particle_v": ("m s-1", "particle y velocity in the tank frame"),
    "particle_pressure": ("Pa", "particle pressure (the method's pressure)"),
}


def git_revision():
    """The git SHA of the solver's checkout (with ``-dirty``), or ``unknown``."""
    root = Path(__file__).resolve().parents[1]
    try:
        sha = subprocess.run(
            ["git", "-C", str(root), "describe", "--always", "--dirty", "--abbrev=12"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        return sha or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


class Recorder:
    """Preallocated buffers for the output samples and snapshots of one run."""

    def __init__(self, scene, n_fluid, method, config=None):
        """Buffers for a run of ``scene`` (the resolved dict; ``config`` its typed form,
        :func:`solver.config.resolve`) with ``n_fluid`` fluid particles by ``method`` (a
        :class:`solver.methods.base.Method` class or object: its pressure fields, variables and
        diagnostics)."""
        self.scene = scene
        config = resolve(scene) if config is None else config
        self.config = config
        t = config.time
        self.n_samples = int(np.floor(t.end / t.output_interval + 1e-9)) + 1
        self.interval = t.output_interval
        self.probe_names = list(config.probes)
        self.probe_x = np.array([p.x for p in config.probes.values()], float)
        self.probe_y = np.array([p.y for p in config.probes.values()], float)
        self.gauge_names = list(config.gauges)
        self.gauge_x = np.array([g.x for g in config.gauges.values()], float)
        ns, npr, ng = self.n_samples, len(self.probe_names), len(self.gauge_names)
        self.fields = method.fields
        self.variables = {**VARIABLES, **method.variables}
        self.snapshot_variables = {**SNAPSHOT_VARIABLES, **method.snapshot_variables}
        # one series per pressure field of the method, the method's own first
        self.probe_series = {f.probe_variable: np.full((ns, npr), np.nan) for f in self.fields}
        self._sensors(config)
        self.sensor_series = (
            {f.sensor_variable: np.full((ns, len(self.sensor_names)), np.nan) for f in self.fields}
            if self.sensor_names
            else None
        )
        self.water_level = np.full((ns, ng), np.nan)
        self.surge_front = np.full(ns, np.nan) if config.outputs.surge_front else None
        self.wall_x = np.array([0.0, config.tank.length]) if config.outputs.wall_forces else None
        # per sample: one row per pressure field; columns the force on each wall, then the
        # momentum of the velocity field that pressure acts on
        self.forces = (
            np.full((len(self.fields), ns, len(WALLS) + 1), np.nan)
            if self.wall_x is not None
            else None
        )
        self.diagnostics = {
            name: np.full(ns, np.nan)
            for name in (
                "dt",
                "pressure_iterations",
                "kinetic_energy",
                "potential_energy",
                "max_speed",
                "free_surface_particles",
                "wall_penetration",
                *method.diagnostics,
            )
        }
        self.speed_limited = np.zeros(ns, np.int64)
        self.wall_corrected = np.zeros(ns, np.int64)
        self.removed = np.zeros(ns, np.int64)
        self.steps = np.zeros(ns, np.int64)
        self.n_fluid = n_fluid
        self.snapshot_times = np.array(sorted(config.snapshots), float)
        nsnap = len(self.snapshot_times)
        self.snapshot_taken_at = np.full(nsnap, np.nan)
        snapshot_names = ["particle_" + name for name in ("x", "y", "u", "v")]
        snapshot_names += ["particle_" + f.snapshot_variable for f in self.fields]
        self.snapshots = {name: np.full((nsnap, n_fluid), np.nan) for name in snapshot_names}
        self.attrs = {}
        self.motion = None

    def _sensors(self, config):
        """The sensor faces of ``outputs.sensor_faces``, in the order of the probes: centre,
        unit tangent of the wall (solver.probes.probe_walls), diameter and points of the mean
        (solver.probes.face_points)."""
        faces = config.outputs.sensor_faces or {}
        tank, l0 = config.tank, config.resolution.l0
        self.sensor_names = [name for name in config.probes if name in faces]
        centre = [(config.probes[n].x, config.probes[n].y) for n in self.sensor_names]
        along = [
            probes.probe_walls(x, y, tank.length, tank.height, tank.roof)[0][1] for x, y in centre
        ]
        self.sensor_x = np.array([c[0] for c in centre], float)
        self.sensor_y = np.array([c[1] for c in centre], float)
        self.sensor_along = np.array(along, float).reshape(-1, 2)
        self.sensor_diameter = np.array([faces[n] for n in self.sensor_names], float)
        self.sensor_points = np.array(
            [probes.face_points(d, l0) for d in self.sensor_diameter], np.int64
        )

    def record_probes(self, k, values):
        """Probe pressures of sample ``k``: ``values[row]`` of the method's pressure field
        ``row`` (row 0 the method's own)."""
        for row, series in enumerate(self.probe_series.values()):
            series[k] = values[row]

    def record_sensors(self, k, values):
        """Sensor-face pressures of sample ``k``: ``values[row]`` of the method's pressure
        field ``row`` (row 0 the method's own)."""
        for row, series in enumerate(self.sensor_series.values()):
            series[k] = values[row]

    def record_forces(self, k, values):
        """Wall forces and momentum of sample ``k``: ``values[row] = (F_left, F_right, P_x)``."""
        self.forces[:, k] = values

    def record_diagnostics(self, k, **values):
        for name, value in values.items():
            self.diagnostics[name][k] = value

    def record_snapshot(self, k, **fields):
        for name, values in fields.items():
            self.snapshots["particle_" + name][k] = values

    def finish(
        self, samples, snapshots, status, steps, wall_time, timers, rebuilds, particles, removed=0
    ):
        self.samples = samples
        self.snapshots_taken = snapshots
        sc = self.config
        self.attrs = {
            "title": f"MPS run of scene {sc.name}",
            "Conventions": "CF-1.10",
            "scene": sc.name,
            "method": sc.method,
            "l0": sc.resolution.l0,
            "l0_units": "m",
            "scene_json": json.dumps(self.scene, sort_keys=True),
            "solver_version": f"{__version__}+{git_revision()}",
            "numba_threads": int(numba.get_num_threads()),
            "steps": int(steps),
            "wall_time_s": float(wall_time),
            "status": status,
            "particles": int(particles),
            "fluid_particles": int(self.n_fluid),
            "left_tank": sc.guards.left_tank,
            "wall_surface_condition": sc.walls.surface_condition,
            "removed_particles": int(removed),
            "neighbour_rebuilds": int(rebuilds),
            "particle_steps_per_s": float(particles * steps / wall_time) if wall_time > 0 else 0.0,
        }
        for name, seconds in timers.items():
            self.attrs[f"time_{name}_s"] = float(seconds)

    def to_dataset(self):
        """The run as an ``xarray.Dataset`` (samples after a blow-up are dropped)."""
        k = self.samples
        time = np.arange(k) * self.interval
        coords = {
            "time": ("time", time, {"units": "s", "long_name": "simulated time", "axis": "T"}),
            "probe": ("probe", np.array(self.probe_names, dtype=object), {"long_name": "probe"}),
            "gauge": ("gauge", np.array(self.gauge_names, dtype=object), {"long_name": "gauge"}),
            "probe_x": ("probe", self.probe_x, {"units": "m", "long_name": "probe x position"}),
            "probe_y": ("probe", self.probe_y, {"units": "m", "long_name": "probe y position"}),
            "gauge_x": ("gauge", self.gauge_x, {"units": "m", "long_name": "gauge x position"}),
        }
        own, *others = self.probe_series.items()
        data = {
            own[0]: (("time", "probe"), own[1][:k]),
            "water_level": (("time", "gauge"), self.water_level[:k]),
            "fluid_particles": ("time", self.n_fluid - self.removed[:k]),
            "removed_particles": ("time", self.removed[:k]),
            "speed_limited_particles": ("time", self.speed_limited[:k]),
            "wall_corrected_particles": ("time", self.wall_corrected[:k]),
            "steps": ("time", self.steps[:k]),
        }
        for name, series in others:
            data[name] = (("time", "probe"), series[:k])
        if self.sensor_series is not None:
            coords["sensor"] = (
                "sensor",
                np.array(self.sensor_names, dtype=object),
                {"long_name": "sensor (the probe at the centre of its face)"},
            )
            coords["sensor_diameter"] = (
                "sensor",
                self.sensor_diameter,
                {"units": "m", "long_name": "diameter of the sensor face along the wall"},
            )
            coords["sensor_points"] = (
                "sensor",
                self.sensor_points,
                {"units": "1", "long_name": "points of the trapezoid mean over the sensor face"},
            )
            for name, series in self.sensor_series.items():
                data[name] = (("time", "sensor"), series[:k])
        if self.surge_front is not None:
            data["surge_front"] = ("time", self.surge_front[:k])
        if self.motion is not None and self.motion.kind != "none":
            for name, values in self.motion.records(time).items():
                data[name] = ("time", values)
        if self.forces is not None:
            coords["wall"] = ("wall", np.array(WALLS, dtype=object), {"long_name": "end wall"})
            coords["wall_x"] = ("wall", self.wall_x, {"units": "m", "long_name": "wall x position"})
            for row, field in enumerate(self.fields):
                data[field.force_variable] = (("time", "wall"), self.forces[row, :k, : len(WALLS)])
            for row, field in enumerate(self.fields):
                data[field.momentum_variable] = ("time", self.forces[row, :k, len(WALLS)])
        for name, values in self.diagnostics.items():
            data[name] = ("time", values[:k])
        if len(self.snapshot_times):
            s = self.snapshots_taken
            coords["snapshot_time"] = (
                "snapshot",
                self.snapshot_taken_at[:s],
                {"units": "s", "long_name": "time of the snapshot (first step end at or after it)"},
            )
            coords["snapshot_requested_time"] = (
                "snapshot",
                self.snapshot_times[:s],
                {"units": "s", "long_name": "snapshot time asked for by the scene"},
            )
            for name, values in self.snapshots.items():
                data[name] = (("snapshot", "particle"), values[:s])
        ds = xr.Dataset(
            {name: (dims, values) for name, (dims, values) in data.items()}, coords=coords
        )
        for name in ds.data_vars:
            units, long_name = {**self.variables, **self.snapshot_variables}[name]
            ds[name].attrs.update(units=units, long_name=long_name)
        ds.attrs.update(self.attrs)
        return ds


def split_snapshots(ds):
    """``(series, snapshots)``: the time series and the particle snapshots as two datasets."""
    snapshot_vars = [v for v in ds.data_vars if "snapshot" in ds[v].dims]
    series = ds.drop_vars(snapshot_vars + [c for c in ds.coords if "snapshot" in ds[c].dims])
    snapshots = ds[snapshot_vars] if snapshot_vars else None
    if snapshots is not None:
        snapshots.attrs.update(ds.attrs)
    return series, snapshots


def write_netcdf(ds, path):
    """Write ``ds`` to ``path`` atomically: a temporary file in the same folder, then a rename.

    A failed write (disk full, unwritable folder) leaves no partial file behind.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_checkpoint(state, path):
    """Pickle ``state`` (a :class:`solver.simulation.Simulation`) to ``path`` atomically.

    The temporary file sits in the same folder and is renamed into place, so a run killed while
    writing keeps the previous checkpoint intact.
    """
    import pickle

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as stream:
            pickle.dump(state, stream, protocol=pickle.HIGHEST_PROTOCOL)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_checkpoint(path):
    """The state pickled by :func:`write_checkpoint` (only read checkpoints you wrote)."""
    import pickle

    with open(path, "rb") as stream:
        return pickle.load(stream)
