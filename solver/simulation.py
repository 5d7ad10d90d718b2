"""The time loop: ``run(scene) -> xarray.Dataset`` (no file I/O here).

A step is the scene's method (:mod:`solver.methods`: the original MPS step of eqs. 4-7 around
the pressure Poisson equation of eq. 6, or that step plus the sub-flow of eqs. 8-11); the loop
knows the method only through its interface (:class:`solver.methods.base.Method`).  The loop

- rebuilds the cell-sorted neighbour list when any particle has moved more than half the skin;
- chooses the time step from the Courant limit ``cfl * l0 / max|u|``, the viscous limit
  ``0.2 l0^2 / nu`` and the cap ``dt_max``, floored at ``dt_min`` (faster particles are slowed to
  ``cfl * l0 / dt_min``, see :func:`solver.guards.limit_speed`);
- samples probes, gauges and diagnostics at every ``time.output_interval`` (see :meth:`run`);
- runs on at most one numba thread per ``PARTICLES_PER_THREAD`` particles (:func:`threads_for`);
- stops when the state is no longer finite, a particle leaves the tank, a speed exceeds the bound
  or the pressure solve fails, and returns what it computed up to then with ``status`` saying why.
"""

import time as wallclock
import warnings
from types import SimpleNamespace

import numba
import numpy as np

from solver import guards, output, probes
from solver.config import resolve
from solver.cost import check_memory, reference_speed, time_step_limits
from solver.geometry import build_particles, lattice_constants, tank_bounds
from solver.kinds import DUMMY, FLUID, OUT
from solver.methods import method_class
from solver.motion import make_motion
from solver.neighbours import cell_sort, max_displacement, neighbour_lists
from solver.operators import DIM
from solver.scene import load_scene

#: a pressure solve is accepted if it ends within this factor of the requested tolerance
SOLVE_ACCEPT_FACTOR = 100.0

#: fewest particles (dummies included) per numba thread.  Every parallel loop wakes the other
#: threads, which wait passively (OMP_WAIT_POLICY, solver.operators); with fewer particles a
#: thread's share of a loop is worth less than waking it (measured: docs/performance.md, Threads)
PARTICLES_PER_THREAD = 3000


def threads_for(particles, requested):
    """Numba threads a run of ``particles`` uses when the caller allows ``requested``: at
    most one per :data:`PARTICLES_PER_THREAD`, at least one."""
    return max(1, min(requested, particles // PARTICLES_PER_THREAD))


class Simulation:
    """State and loop of one run.  Build with a resolved scene, then call :meth:`run`."""

    def __init__(self, scene, memory_limit=None):
        """``memory_limit`` in bytes (None: what the machine has free), see solver.cost."""
        check_memory(scene, memory_limit)
        self.scene = scene  # the resolved dict: scene_json, the run's attributes
        self.config = config = resolve(scene)  # what the wrappers read
        self.l0 = l0 = config.resolution.l0
        m = config.mps
        self.lattice = lattice_constants(
            l0, m.re_number_density * l0, m.re_gradient * l0, m.re_laplacian * l0
        )
        self.density = config.fluid.density
        self.viscosity = config.fluid.viscosity
        self.motion = make_motion(config.motion, config.gravity)
        self.skin = m.neighbour_skin * l0
        self.list_radius = (
            max(self.lattice.re_number_density, self.lattice.re_gradient, self.lattice.re_laplacian)
            + self.skin
        )
        # the near list: the radii of the number density and the gradient (the collision and
        # stabilisation distances are shorter), a fifth of the Laplacian's area at 2.1 / 4 l0
        self.near_radius = min(
            max(self.lattice.re_number_density, self.lattice.re_gradient) + self.skin,
            self.list_radius,
        )
        self.dt_max, self.dt_min = time_step_limits(scene)
        speed_ref = self.speed_ref = reference_speed(scene)
        self.speed_cap = config.time.cfl * l0 / self.dt_min
        self.max_speed = config.guards.max_speed or 2.0 * max(self.speed_cap, speed_ref)
        self.p_bound = guards.pressure_bound(
            config.fluid.density, self.max_speed, config.gravity, config.tank.height
        )
        self.bounds = tank_bounds(config)

        position, kind = build_particles(config)
        n = position.shape[0]
        self.position = position
        self.kind = kind
        self.particle_id = np.arange(n, dtype=np.int64)
        self.velocity = np.zeros((n, 2))
        self.pressure = np.zeros(n)  # the particles' pressure, eq. (6)
        self.not_dummy = kind != DUMMY
        self.n_fluid = int((kind == FLUID).sum())
        self.mass = self.density * l0**DIM
        self.permuted = ["position", "velocity", "pressure", "kind", "particle_id", "not_dummy"]
        # the method's state (nothing of the sub-flow is allocated for the original method)
        self.method = method_class(config.method)(self)
        self.rebuilds = 0
        self.wall_corrected = 0  # fluid particles beyond the wall surface since the last sample
        self.wall_penetration = 0.0  # the deepest of them (m)
        self.removed = 0  # fluid particles removed after leaving the tank (guards.left_tank)
        # where removed particles rest: beyond the envelope by more than any neighbour radius
        xmin, _, ymin, _ = self.bounds
        self.park = (xmin - 4.0 * self.list_radius, ymin - 4.0 * self.list_radius)
        self._rebuild()

    # -- neighbour lists -------------------------------------------------------------------
    def _rebuild(self):
        """Sort the particles by cell and build the neighbour lists (radius re_max + skin, and
        the near list of :meth:`neighbours`)."""
        order = cell_sort(self.position, self.list_radius)[0]
        owners = [(self, name) for name in self.permuted]
        owners += [(self.method, name) for name in self.method.permuted]
        for owner, name in owners:
            setattr(owner, name, np.ascontiguousarray(getattr(owner, name)[order]))
        self.start, self.index, self.near_start, self.near_index = neighbour_lists(
            self.position, self.kind, self.list_radius, self.near_radius
        )
        self.method.on_rebuild()
        self.reference_position = self.position.copy()
        self.rebuilds += 1

    def neighbours(self, re):
        """The neighbour list ``(start, index)`` for a kernel of radius ``re`` (m): the near list
        when ``re + skin`` is within its radius, else the full list.  Either holds every pair
        closer than ``re`` until the next rebuild (:meth:`maybe_rebuild`)."""
        if re + self.skin <= self.near_radius * (1.0 + 1e-12):
            return self.near_start, self.near_index
        return self.start, self.index

    def maybe_rebuild(self):
        """Rebuild the neighbour list if a particle moved more than half the skin (called by the
        method's step once the particles have moved)."""
        if max_displacement(self.position, self.reference_position) > 0.5 * self.skin:
            self._rebuild()

    # -- one step ----------------------------------------------------------------------------
    def step(self, t, dt, timers):
        """Advance by ``dt`` with the scene's method.

        Returns (iterations, residual, vmax) of the particle pressure solve and the largest
        particle speed; every solve of the step is in ``method.solves()``.
        """
        iterations, vmax = self.method.step(t, dt, timers)
        return iterations, self.method.solves()[0].residual, vmax

    def next_dt(self, vmax):
        """Time step for a fluid whose fastest particle moves at ``vmax``."""
        dt = self.dt_max
        if vmax > 0.0:
            dt = min(dt, self.config.time.cfl * self.l0 / vmax)
        if self.viscosity > 0.0:
            dt = min(dt, 0.2 * self.l0**2 / self.viscosity)
        return max(dt, self.dt_min)

    # -- measurements ------------------------------------------------------------------------
    def probe_values(self, out):
        """Wall pressure at every probe from the current state (see probes.probe_pressure).

        ``out[row]`` gets the method's pressure field ``row`` (row 0 the method's own pressure,
        e.g. P_ALE for the sub-flow method; row 1 there the MPS pressure of the same run).
        """
        fields = [field for field, _ in self.method.field_arrays()]
        for row, field in zip(out, fields, strict=True):
            probes.probe_pressure(
                self.position,
                self.kind,
                field,
                self.probe_x,
                self.probe_y,
                self.config.diagnostics.probe_radius * self.l0,
                row,
            )

    def sensor_values(self, recorder, out):
        """Face-averaged wall pressure at every sensor of ``outputs.sensor_faces`` from the
        current state (see probes.sensor_pressure); ``out[row]`` as in :meth:`probe_values`."""
        fields = [field for field, _ in self.method.field_arrays()]
        for row, field in zip(out, fields, strict=True):
            probes.sensor_pressure(
                self.position,
                self.kind,
                field,
                recorder.sensor_x,
                recorder.sensor_y,
                recorder.sensor_along[:, 0],
                recorder.sensor_along[:, 1],
                recorder.sensor_diameter,
                recorder.sensor_points,
                self.config.diagnostics.probe_radius * self.l0,
                row,
            )

    def force_values(self, wall_x, out):
        """Wall forces on the walls at ``wall_x`` and the fluid momentum from the current state
        (``outputs.wall_forces``).

        ``out[row] = (F_left, F_right, P_x)`` for the method's pressure field ``row``
        (probes.wall_forces, probes.fluid_momentum).  ``P_x`` is the momentum of the velocity
        field that the row's pressure acts on: the particles' for the MPS pressure, the
        sub-flow's (``u_ALE``) for P_ALE.
        """
        walls = len(output.WALLS)
        for row, (field, velocity) in zip(out, self.method.field_arrays(), strict=True):
            momentum = probes.fluid_momentum(velocity, self.kind, self.mass)
            probes.wall_forces(
                self.position,
                self.kind,
                field,
                wall_x,
                self.config.tank.height,
                self.l0,
                self.config.diagnostics.probe_radius * self.l0,
                row[:walls],
            )
            row[walls] = momentum

    def measure(self, recorder, k, dt, iterations):
        """Gauges and diagnostics of output sample ``k`` from the current state."""
        sc = self.config
        diag = sc.diagnostics
        if recorder.gauge_x.shape[0]:
            probes.water_level(
                self.position,
                self.kind,
                recorder.gauge_x,
                diag.gauge_halfwidth * self.l0,
                diag.gap * self.l0,
                self.l0,
                recorder.water_level[k],
            )
        if recorder.surge_front is not None:
            recorder.surge_front[k] = probes.surge_front(
                self.position, self.kind, diag.gap * self.l0, diag.gap * self.l0, self.l0
            )
        kinetic, potential, max_speed = probes.energies(
            self.position, self.velocity, self.kind, self.mass, sc.gravity
        )
        recorder.record_diagnostics(k, **self.method.sample())
        recorder.record_diagnostics(
            k,
            dt=dt,
            pressure_iterations=iterations,
            kinetic_energy=kinetic,
            potential_energy=potential,
            max_speed=max_speed,
            free_surface_particles=self.method.free_surface_particles(),
            wall_penetration=self.wall_penetration,
        )

    def snapshot(self, recorder, k, t):
        """Particle fields of snapshot ``k``, by particle id; removed particles are NaN."""
        fluid = (self.kind == FLUID) | (self.kind == OUT)
        order = np.argsort(self.particle_id[fluid], kind="stable")
        removed = (self.kind[fluid] == OUT)[order]
        recorder.snapshot_taken_at[k] = t

        def field(values):
            out = values[fluid][order]
            out[removed] = np.nan
            return out

        pressures = {
            name.snapshot_variable: field(pressure)
            for name, (pressure, _) in zip(
                self.method.fields, self.method.field_arrays(), strict=True
            )
        }
        recorder.record_snapshot(
            k,
            x=field(self.position[:, 0]),
            y=field(self.position[:, 1]),
            u=field(self.velocity[:, 0]),
            v=field(self.velocity[:, 1]),
            **pressures,
        )

    # -- the loop ----------------------------------------------------------------------------
    def _start(self):
        """Loop state at t = 0: eq. (6) at rest, so that sample 0 is a solved state."""
        sc = self.config
        recorder = output.Recorder(self.scene, self.n_fluid, self.method, sc)
        recorder.motion = self.motion
        self.probe_x, self.probe_y = recorder.probe_x, recorder.probe_y
        loop = SimpleNamespace(
            recorder=recorder,
            timers=dict.fromkeys(output.TIMERS, 0.0),
            t=0.0,
            steps=0,
            iterations_since=0,
            steps_since=0,
            limited_since=0,
            status="completed",
            vmax=0.0,
            next_sample=1,
            next_snapshot=0,
            wall_time=0.0,  # wall time of the finished segments (a resumed run has several)
        )
        dt = self.next_dt(0.0)
        self.method.start(dt, loop.timers)
        loop.previous = np.zeros((len(self.method.fields), len(recorder.probe_names)))
        loop.current = np.zeros_like(loop.previous)
        self.probe_values(loop.previous)
        recorder.record_probes(0, loop.previous)
        if recorder.sensor_series is not None:
            loop.sensors_previous = np.zeros((len(self.method.fields), len(recorder.sensor_names)))
            loop.sensors_current = np.zeros_like(loop.sensors_previous)
            self.sensor_values(recorder, loop.sensors_previous)
            recorder.record_sensors(0, loop.sensors_previous)
        if recorder.forces is not None:
            loop.forces_previous = np.zeros(recorder.forces[:, 0].shape)
            loop.forces_current = np.zeros_like(loop.forces_previous)
            self.force_values(recorder.wall_x, loop.forces_previous)
            recorder.record_forces(0, loop.forces_previous)
        self.measure(recorder, 0, dt, 0)
        eps = 1e-9 * sc.time.output_interval
        times = recorder.snapshot_times
        while loop.next_snapshot < len(times) and times[loop.next_snapshot] <= eps:
            self.snapshot(recorder, loop.next_snapshot, 0.0)
            loop.next_snapshot += 1
        self.loop = loop

    def run(self, progress=None, checkpoint=None, checkpoint_interval=60.0):
        """Run to ``time.end``; returns the :class:`solver.output.Recorder` with everything.

        Steps are never shortened to land on an output time: the MPS source term scales with
        ``1 / dt^2``, so a short step gives a spurious pressure kick.  Instead the probe pressures
        are evaluated after every step and interpolated linearly onto the output times; gauges and
        diagnostics are taken at the first step end at or after each output time, and a snapshot
        at the first step end at or after its time (the actual time is stored).

        ``checkpoint(sim)`` is called every ``checkpoint_interval`` seconds of wall time, at the
        end of a step, with this object, whose whole state (particles, neighbour lists, loop
        state, recorder) is picklable; unpickling it and calling :meth:`run` again continues the
        run exactly where it stopped (bit for bit with the same thread count; the solver itself
        writes no file).  A run that already finished returns its recorder unchanged.

        The run uses at most the caller's numba thread count (``numba.get_num_threads()``),
        and fewer on a small scene (:func:`threads_for`); the count it used is the output's
        ``numba_threads`` attribute, and the caller's count is set back afterwards.
        """
        requested = numba.get_num_threads()
        numba.set_num_threads(threads_for(self.position.shape[0], requested))
        try:
            return self._run(progress, checkpoint, checkpoint_interval)
        finally:
            numba.set_num_threads(requested)

    def _run(self, progress, checkpoint, checkpoint_interval):
        """:meth:`run` on the thread count it chose."""
        if getattr(self, "loop", None) is None:
            self._start()
        loop = self.loop
        recorder = loop.recorder
        timers = loop.timers
        sc = self.config
        t_end = sc.time.end
        interval = sc.time.output_interval
        snapshot_times = recorder.snapshot_times
        eps = 1e-9 * interval
        started = wallclock.perf_counter()
        last_report = last_checkpoint = started
        while loop.next_sample < recorder.n_samples and loop.status == "completed":
            dt = self.next_dt(loop.vmax)
            iterations, _, loop.vmax = self.step(loop.t, dt, timers)
            t_previous = loop.t
            loop.t = t = loop.t + dt
            loop.steps += 1
            loop.steps_since += 1
            loop.iterations_since += iterations
            if sc.guards.left_tank == "remove":
                removed = guards.remove_escaped(
                    self.position, self.velocity, self.kind, *self.bounds, *self.park
                )
                if removed:
                    self.removed += removed
                    warnings.warn(
                        f"{removed} fluid particle(s) left the tank at t={t:.6g} s and were "
                        f"removed from the run ({self.removed} so far; guards.left_tank = remove)",
                        stacklevel=2,
                    )
            code, _ = guards.check_state(
                self.position, self.velocity, self.pressure, self.kind, *self.bounds, self.max_speed
            )
            if code != guards.OK:
                loop.status = f"unstable: {guards.REASONS[code]} at t={t:.6g}"
                break
            code = self.method.check()
            if code != guards.OK:
                loop.status = f"unstable: {guards.REASONS[code]} at t={t:.6g}"
                break
            unconverged = ""
            for solve in self.method.solves():
                unconverged = _unconverged(
                    solve.name, solve.residual, solve.iterations, solve.tolerance
                )
                if unconverged:
                    break
            if unconverged:
                loop.status = f"unstable: {unconverged} at t={t:.6g}"
                break
            if loop.vmax > self.speed_cap:
                loop.limited_since += guards.limit_speed(self.velocity, self.kind, self.speed_cap)
                loop.vmax = self.speed_cap
            t0 = wallclock.perf_counter()
            previous, current = loop.previous, loop.current
            self.probe_values(current)
            sensors = recorder.sensor_series is not None
            if sensors:
                self.sensor_values(recorder, loop.sensors_current)
            forces = recorder.forces is not None
            if forces:
                self.force_values(recorder.wall_x, loop.forces_current)
            # averages since the previous sample; several samples may fall in one step when the
            # output interval is shorter than dt: they share them
            mean_iterations = loop.iterations_since / loop.steps_since
            method_interval = None  # the method's averages, asked once a sample falls here
            sampled = False
            while loop.next_sample < recorder.n_samples and t >= loop.next_sample * interval - eps:
                k = loop.next_sample
                weight = (k * interval - t_previous) / dt
                recorder.record_probes(k, previous + weight * (current - previous))
                if sensors:
                    recorder.record_sensors(
                        k,
                        loop.sensors_previous
                        + weight * (loop.sensors_current - loop.sensors_previous),
                    )
                if forces:
                    recorder.record_forces(
                        k,
                        loop.forces_previous
                        + weight * (loop.forces_current - loop.forces_previous),
                    )
                self.measure(recorder, k, dt, mean_iterations)
                if method_interval is None:
                    method_interval = self.method.interval(loop.steps_since)
                recorder.record_diagnostics(k, **method_interval)
                recorder.speed_limited[k] = loop.limited_since
                recorder.wall_corrected[k] = self.wall_corrected
                recorder.removed[k] = self.removed
                recorder.steps[k] = loop.steps
                loop.next_sample += 1
                sampled = True
            if sampled:
                loop.iterations_since = loop.steps_since = loop.limited_since = 0
                self.wall_corrected = 0
                self.wall_penetration = 0.0
                self.method.restart_interval()
            while (
                loop.next_snapshot < len(snapshot_times)
                and t >= snapshot_times[loop.next_snapshot] - eps
            ):
                self.snapshot(recorder, loop.next_snapshot, t)
                loop.next_snapshot += 1
            loop.previous, loop.current = current, previous
            if sensors:
                loop.sensors_previous, loop.sensors_current = (
                    loop.sensors_current,
                    loop.sensors_previous,
                )
            if forces:
                loop.forces_previous, loop.forces_current = (
                    loop.forces_current,
                    loop.forces_previous,
                )
            now = wallclock.perf_counter()
            timers["output"] += now - t0
            if progress is not None and now - last_report > 1.0:
                last_report = now
                progress(t, t_end, loop.steps, loop.wall_time + now - started)
            if checkpoint is not None and now - last_checkpoint >= checkpoint_interval:
                segment = now - started
                loop.wall_time += segment
                checkpoint(self)
                loop.wall_time -= segment
                last_checkpoint = wallclock.perf_counter()
        loop.wall_time += wallclock.perf_counter() - started
        recorder.finish(
            samples=loop.next_sample,
            snapshots=loop.next_snapshot,
            status=loop.status,
            steps=loop.steps,
            wall_time=loop.wall_time,
            timers=timers,
            rebuilds=self.rebuilds,
            particles=int(self.not_dummy.sum()),
            removed=self.removed,
        )
        return recorder


def _unconverged(name, residual, iterations, tolerance):
    """Why a solve is not accepted (empty if it is): its residual must end within
    SOLVE_ACCEPT_FACTOR of its tolerance, and a NaN residual fails."""
    if residual <= SOLVE_ACCEPT_FACTOR * tolerance:
        return ""
    return f"{name} solve did not converge (residual {residual:.2e} after {iterations} iterations)"


def run(scene, progress=None, memory_limit=None):
    """Run a scene (a resolved scene dict, a dict, a YAML path or a built-in name).

    Returns an ``xarray.Dataset`` with the probe, gauge and diagnostic time series and, if the scene
    asks for snapshots, the particle snapshots; ``attrs["status"]`` is ``completed`` or
    ``unstable: <reason> at t=<s>``.  No files are read or written beyond loading the scene.
    ``memory_limit`` (bytes, default: what the machine has free) refuses a scene that would not
    fit with :class:`solver.cost.MemoryLimitError` before anything large is allocated.
    """
    scene = load_scene(scene)
    recorder = Simulation(scene, memory_limit=memory_limit).run(progress=progress)
    return recorder.to_dataset()
