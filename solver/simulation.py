"""The time loop: ``run(scene) -> xarray.Dataset`` (no file I/O here).

A step of the original MPS method is the sequence of :mod:`solver.mps` (eqs. 4-7) around the
pressure Poisson equation of :mod:`solver.pressure` (eq. 6).  The loop

- rebuilds the cell-sorted neighbour list when any particle has moved more than half the skin;
- chooses the time step from the Courant limit ``cfl * l0 / max|u|``, the viscous limit
  ``0.2 l0^2 / nu`` and the cap ``dt_max``, floored at ``dt_min`` (faster particles are slowed to
  ``cfl * l0 / dt_min``, see :func:`solver.guards.limit_speed`);
- samples probes, gauges and diagnostics at every ``time.output_interval`` (see :meth:`run`);
- stops when the state is no longer finite, a particle leaves the tank, a speed exceeds the bound
  or the pressure solve fails, and returns what it computed up to then with ``status`` saying why.
"""

import time as wallclock
import warnings
from types import SimpleNamespace

import numpy as np

from solver import guards, mps, output, pressure, probes, subflow, walls
from solver.cost import check_memory, reference_speed, time_step_limits
from solver.geometry import build_particles, lattice_constants, tank_bounds
from solver.kinds import DUMMY, FLUID, OUT
from solver.motion import TankMotion
from solver.neighbours import cell_sort, max_displacement, neighbour_list
from solver.operators import DIM, number_density
from solver.scene import load_scene

#: a pressure solve is accepted if it ends within this factor of the requested tolerance
SOLVE_ACCEPT_FACTOR = 100.0


class Simulation:
    """State and loop of one run.  Build with a resolved scene, then call :meth:`run`."""

    def __init__(self, scene, memory_limit=None):
        """``memory_limit`` in bytes (None: what the machine has free), see solver.memory."""
        check_memory(scene, memory_limit)
        self.scene = scene
        self.l0 = l0 = scene["resolution"]["l0"]
        m = scene["mps"]
        self.lattice = lattice_constants(
            l0, m["re_number_density"] * l0, m["re_gradient"] * l0, m["re_laplacian"] * l0
        )
        self.density = scene["fluid"]["density"]
        self.viscosity = scene["fluid"]["viscosity"]
        self.motion = TankMotion(scene["motion"], scene["gravity"])
        self.skin = m["neighbour_skin"] * l0
        self.list_radius = (
            max(self.lattice.re_number_density, self.lattice.re_gradient, self.lattice.re_laplacian)
            + self.skin
        )
        self.dt_max, self.dt_min = time_step_limits(scene)
        speed_ref = self.speed_ref = reference_speed(scene)
        self.speed_cap = scene["time"]["cfl"] * l0 / self.dt_min
        self.max_speed = scene["guards"]["max_speed"] or 2.0 * max(self.speed_cap, speed_ref)
        self.p_bound = guards.pressure_bound(
            scene["fluid"]["density"], self.max_speed, scene["gravity"], scene["tank"]["height"]
        )
        self.bounds = tank_bounds(scene)

        position, kind = build_particles(scene)
        n = position.shape[0]
        self.position = position
        self.kind = kind
        self.particle_id = np.arange(n, dtype=np.int64)
        self.velocity = np.zeros((n, 2))
        self.pressure = np.zeros(n)
        self.number_density = np.zeros(n)
        self.unknown = np.zeros(n, np.bool_)
        self.not_dummy = kind != DUMMY
        self.n_fluid = int((kind == FLUID).sum())
        self.mass = self.density * l0**DIM
        # scratch, allocated once
        self.scratch = np.zeros((n, 2))
        self.poisson = pressure.make_solver(scene["pressure_solver"]["method"], n)
        self.diag = np.zeros(n)
        self.row_len = np.zeros(n, np.int64)
        self.rhs = np.zeros(n)
        self.col = np.zeros(0, np.int32)
        self.val = np.zeros(0)
        self.subflow = scene["method"] == "subflow"
        self.permuted = ["position", "velocity", "pressure", "kind", "particle_id", "not_dummy"]
        if self.subflow:
            # nothing of this is allocated for the original method
            self.velocity_ale = np.zeros((n, 2))  # u_ALE = u = 0 at t = 0
            self.pressure_ale = np.zeros(n)
            self.position_start = np.zeros((n, 2))  # r^n of the current step
            self.velocity_start = np.zeros((n, 2))  # u^n of the current step
            self.velocity_star_ale = np.zeros((n, 2))
            self.rhs_ale = np.zeros(n)
            self.surface_band = np.zeros(n, np.bool_)  # marked by subflow.pressure_system
            self.unknown_ale = np.zeros(n, np.bool_)
            if scene["subflow"]["relaxation"] == "smoothed":
                # scratch of subflow.relax_towards_smoothed_particles: <u>_i, and no particle
                # left out of the mean but the non-fluid ones
                self.smoothed_velocity = np.zeros((n, 2))
                self.none_skipped = np.zeros(n, np.bool_)
            self.permuted += [
                "velocity_ale",
                "pressure_ale",
                "position_start",
                "velocity_start",
            ]
            self.subflow_iterations = 0
            self.subflow_resets = 0
            self.subflow_residual = 0.0
            tolerance = scene["subflow"]["tolerance"]
            self.subflow_tolerance = (
                scene["pressure_solver"]["tolerance"] if tolerance is None else tolerance
            )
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
        """Sort the particles by cell and build the neighbour list (radius re_max + skin)."""
        order = cell_sort(self.position, self.list_radius)[0]
        for name in self.permuted:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))
        self.start, self.index = neighbour_list(self.position, self.kind, self.list_radius)
        if self.col.shape[0] < int(self.index.shape[0] * 1.03) + 16:
            # 10 % headroom: the list grows at impacts, but each entry costs 12 bytes here; the
            # spare tail beyond the list also takes the deflated solver's rows that have no room
            # for their A Z entries in place (a few per thousand, see pressure.DeflatedCG)
            capacity = int(self.index.shape[0] * 1.1) + 16
            self.col = np.zeros(capacity, np.int32)
            self.val = np.zeros(capacity)
        self.reference_position = self.position.copy()
        self.rebuilds += 1

    def _maybe_rebuild(self):
        if max_displacement(self.position, self.reference_position) > 0.5 * self.skin:
            self._rebuild()

    # -- one step ----------------------------------------------------------------------------
    def solve_pressure(self, dt, timers):
        """Number density at r*, free surface, the Poisson matrix and eq. (6).

        Returns (iterations, residual).  The sub-flow solve of the same step (eq. 10, at r^n and
        with its own free-surface set, so a different matrix) then sets up the same solver
        object, ``self.poisson``, again, keeping the deflation aggregates of this set-up.
        """
        lat = self.lattice
        m = self.scene["mps"]
        ps = self.scene["pressure_solver"]
        t0 = wallclock.perf_counter()
        number_density(
            self.position,
            self.not_dummy,
            self.start,
            self.index,
            lat.re_number_density,
            self.number_density,
        )
        self.n_surface = pressure.free_surface(
            self.kind, self.number_density, lat.n0_number_density, m["surface_beta"], self.unknown
        )
        coef = 2.0 * DIM / (lat.lambda_laplacian * lat.n0_laplacian)
        shift = self.density * m["compressibility"] / dt**2
        pressure.assemble_poisson(
            self.position,
            self.kind,
            self.unknown,
            self.start,
            self.index,
            lat.re_laplacian,
            coef,
            shift,
            self.diag,
            self.row_len,
            self.col,
            self.val,
        )
        if shift == 0.0:
            pressure.pin_isolated_groups(
                self.unknown, self.diag, self.start, self.row_len, self.col, self.val
            )
        pressure.mps_source(
            self.number_density,
            self.unknown,
            lat.n0_number_density,
            self.density,
            dt,
            m["relaxation"],
            self.rhs,
        )
        self.poisson.setup(self.diag, self.start, self.row_len, self.col, self.val, self.unknown)
        t1 = wallclock.perf_counter()
        iterations, residual = self.poisson.solve(
            self.rhs, self.pressure, ps["tolerance"], ps["max_iterations"]
        )
        if m["clip_negative_pressure"]:
            np.maximum(self.pressure, 0.0, out=self.pressure)
        t2 = wallclock.perf_counter()
        timers["pressure_assembly"] += t1 - t0
        timers["pressure_solve"] += t2 - t1
        return iterations, residual

    def step(self, t, dt, timers):
        """Advance by ``dt``: the MPS step (eqs. 4-7), then the sub-flow (eqs. 8-11) if asked.

        Returns (iterations, residual, vmax) of the MPS step; the sub-flow's are kept in
        ``subflow_iterations`` and ``subflow_residual``.
        """
        lat = self.lattice
        m = self.scene["mps"]
        c = self.scene["collision"]
        t0 = wallclock.perf_counter()
        gx, gy = self.motion.body_force(t)
        if self.subflow:
            self.position_start[:] = self.position
            self.velocity_start[:] = self.velocity
        mps.explicit_step(
            self.position,
            self.velocity,
            self.kind,
            self.start,
            self.index,
            lat.re_laplacian,
            2.0 * DIM / (lat.lambda_laplacian * lat.n0_laplacian),
            self.viscosity,
            gx,
            gy,
            dt,
            self.scratch,
        )
        if c["enabled"]:
            self.n_collided = mps.collide(
                self.position,
                self.velocity,
                self.kind,
                self.start,
                self.index,
                c["distance"] * self.l0,
                c["restitution"],
                dt,
                self.scratch,
            )
        t1 = wallclock.perf_counter()
        self._maybe_rebuild()
        t2 = wallclock.perf_counter()
        iterations, residual = self.solve_pressure(dt, timers)
        t3 = wallclock.perf_counter()
        vmax = mps.correct(
            self.position,
            self.velocity,
            self.kind,
            self.pressure,
            self.start,
            self.index,
            lat.re_gradient,
            lat.n0_gradient,
            m["gradient_normalisation"] == "local",
            m["gradient_minimum_pressure"],
            self.density,
            dt,
            self.scratch,
        )
        tank = self.scene["tank"]
        beyond, depth = walls.wall_surface(
            self.position,
            self.velocity,
            self.kind,
            tank["length"],
            tank["height"],
            tank["roof"],
            (tank["wall_layers"] + tank["dummy_layers"]) * self.l0,
            self.scene["walls"]["surface_condition"] == "no_penetration",
        )
        self.wall_corrected += beyond
        self.wall_penetration = max(self.wall_penetration, depth)
        t4 = wallclock.perf_counter()
        timers["explicit"] += (t1 - t0) + (t4 - t3)
        timers["neighbours"] += t2 - t1
        if self.subflow:
            self.subflow_step(dt, gx, gy, first=t == 0.0)
            timers["subflow"] += wallclock.perf_counter() - t4
        return iterations, residual, vmax

    def subflow_step(self, dt, gx, gy, first=False):
        """One step of the sub-flow field on the arrangement r^n (eqs. 8-11, solver.subflow).

        ``first``: the step from t = 0, where P_ALE has no history yet, so eq. (10) is solved
        without the sub-flow compressibility term (``subflow.sound_speed``) and gives the
        consistent initial pressure.
        """
        lat = self.lattice
        sf = self.scene["subflow"]
        ps = self.scene["pressure_solver"]
        self.steps_done = getattr(self, "steps_done", 0) + 1
        if sf["resync_interval"] and self.steps_done % sf["resync_interval"] == 0:
            self.velocity_ale[:] = self.velocity_start
        if sf["relaxation_time"] > 0.0:
            factor = min(dt / sf["relaxation_time"], 1.0)
            if sf["relaxation"] == "velocity":
                subflow.relax_towards_particles(
                    self.velocity_ale, self.velocity_start, self.kind, factor
                )
            elif sf["relaxation"] == "momentum":
                subflow.relax_mean_towards_particles(
                    self.velocity_ale, self.velocity_start, self.kind, factor
                )
            else:
                subflow.relax_towards_smoothed_particles(
                    self.position_start,
                    self.velocity_ale,
                    self.velocity_start,
                    self.kind,
                    self.none_skipped,
                    self.start,
                    self.index,
                    lat.re_gradient,
                    factor,
                    self.smoothed_velocity,
                )
        node_velocity = self.velocity if sf["node_velocity"] == "new" else self.velocity_start
        unknown = self.unknown
        if sf["surface_set"] == "open":
            unknown = self.unknown_ale
            self.holes_filled = subflow.surface_set(
                self.position_start,
                self.kind,
                self.unknown,
                self.number_density,
                sf["hole_density"] * lat.n0_number_density,
                self.start,
                self.index,
                lat.re_gradient,
                np.cos(np.radians(sf["surface_cone"])),
                unknown,
            )
        coef = 2.0 * DIM / (lat.lambda_laplacian * lat.n0_laplacian)
        compressible = sf["sound_speed"] > 0.0 and not first
        if compressible:
            shift = 1.0 / (sf["sound_speed"] * dt) ** 2  # rho kappa / dt^2, kappa = 1/(rho c^2)
        else:
            shift = self.density * self.scene["mps"]["compressibility"] / dt**2
        subflow.predict(
            self.position_start,
            self.velocity_ale,
            node_velocity,
            self.kind,
            self.start,
            self.index,
            lat.re_gradient,
            lat.re_laplacian,
            coef,
            self.viscosity,
            gx,
            gy,
            dt,
            sf["convection"],
            self.velocity_star_ale,
        )
        # the MPS solve of this step is done and nothing reads its matrix again, so eq. (10) is
        # assembled into the same buffers (in the same neighbour pass as its right-hand side)
        # and set up in the same solver object (work space, aggregation buffers): one set, not
        # two (0.76 kB per particle less at l0 = 2.5 mm)
        self.surface_tied = subflow.pressure_system(
            self.position_start,
            self.velocity_star_ale,
            self.kind,
            unknown,
            self.start,
            self.index,
            lat.re_gradient,
            lat.n0_gradient,
            sf["normalisation"] == "local",
            sf["operators"] == "corrected",
            self.density,
            dt,
            sf["surface_asymmetry"],
            lat.re_laplacian,
            coef,
            shift,
            self.rhs_ale,
            self.surface_band,
            self.diag,
            self.row_len,
            self.col,
            self.val,
        )
        if compressible:
            # the P^n part of kappa (P^{n+1} - P^n) / dt, on the unknowns only (Dirichlet rows
            # must keep P_ALE = 0); P^n is the sub-flow pressure of the same particle (node)
            subflow.add_pressure_history(self.rhs_ale, self.pressure_ale, unknown, shift)
        self.poisson.setup(
            self.diag, self.start, self.row_len, self.col, self.val, unknown, keep_coarse_space=True
        )
        self.subflow_iterations, self.subflow_residual = self.poisson.solve(
            self.rhs_ale, self.pressure_ale, self.subflow_tolerance, ps["max_iterations"]
        )
        if sf["clip_negative_pressure"]:
            np.maximum(self.pressure_ale, 0.0, out=self.pressure_ale)
        subflow.project(
            self.position_start,
            self.velocity_star_ale,
            self.kind,
            self.pressure_ale,
            self.start,
            self.index,
            lat.re_gradient,
            lat.n0_gradient,
            sf["normalisation"] == "local",
            sf["gradient_minimum_pressure"],
            sf["operators"] == "corrected",
            self.density,
            dt,
            self.velocity_ale,
        )
        if sf["surface_velocity"] != "free":
            band = self.surface_band
            if sf["surface_velocity"] == "particle":
                self.velocity_ale[band] = self.velocity[band]
            else:
                subflow.extrapolate_band(
                    self.position_start,
                    self.velocity_ale,
                    self.velocity,
                    self.kind,
                    band,
                    self.start,
                    self.index,
                    lat.re_laplacian,
                )
        if sf["reset_deviation"] > 0.0:
            self.subflow_resets += subflow.reset_runaways(
                self.velocity_ale,
                self.velocity,
                self.kind,
                sf["reset_deviation"] * self.speed_ref,
                sf["reset_criterion"] == "speed",
            )

    def next_dt(self, vmax):
        """Time step for a fluid whose fastest particle moves at ``vmax``."""
        dt = self.dt_max
        if vmax > 0.0:
            dt = min(dt, self.scene["time"]["cfl"] * self.l0 / vmax)
        if self.viscosity > 0.0:
            dt = min(dt, 0.2 * self.l0**2 / self.viscosity)
        return max(dt, self.dt_min)

    # -- measurements ------------------------------------------------------------------------
    def probe_values(self, out):
        """Wall pressure at every probe from the current state (see probes.probe_pressure).

        ``out[0]`` gets the method's pressure (P_ALE for the sub-flow method, else the MPS
        pressure); for the sub-flow method ``out[1]`` gets the MPS pressure of the same run.
        """
        fields = [self.pressure_ale, self.pressure] if self.subflow else [self.pressure]
        for row, field in zip(out, fields, strict=True):
            probes.probe_pressure(
                self.position,
                self.kind,
                field,
                self.probe_x,
                self.probe_y,
                self.scene["diagnostics"]["probe_radius"] * self.l0,
                row,
            )

    def force_values(self, wall_x, out):
        """Wall forces on the walls at ``wall_x`` and the fluid momentum from the current state
        (``outputs.wall_forces``).

        ``out[row] = (F_left, F_right, P_x)`` with row 0 the method's pressure and, for the
        sub-flow method, row 1 the MPS pressure (probes.wall_forces, probes.fluid_momentum).
        ``P_x`` is the momentum of the velocity field that the row's pressure acts on: the
        particles' for the MPS pressure, the sub-flow's (``u_ALE``) for P_ALE.
        """
        fields = [self.pressure_ale, self.pressure] if self.subflow else [self.pressure]
        velocities = [self.velocity_ale, self.velocity] if self.subflow else [self.velocity]
        walls = len(output.WALLS)
        for row, field, velocity in zip(out, fields, velocities, strict=True):
            momentum = probes.fluid_momentum(velocity, self.kind, self.mass)
            probes.wall_forces(
                self.position,
                self.kind,
                field,
                wall_x,
                self.scene["tank"]["height"],
                self.l0,
                self.scene["diagnostics"]["probe_radius"] * self.l0,
                row[:walls],
            )
            row[walls] = momentum

    def measure(self, recorder, k, dt, iterations):
        """Gauges and diagnostics of output sample ``k`` from the current state."""
        sc = self.scene
        diag = sc["diagnostics"]
        if recorder.gauge_x.shape[0]:
            probes.water_level(
                self.position,
                self.kind,
                recorder.gauge_x,
                diag["gauge_halfwidth"] * self.l0,
                diag["gap"] * self.l0,
                self.l0,
                recorder.water_level[k],
            )
        if recorder.surge_front is not None:
            recorder.surge_front[k] = probes.surge_front(
                self.position, self.kind, diag["gap"] * self.l0, diag["gap"] * self.l0, self.l0
            )
        kinetic, potential = probes.energies(
            self.position, self.velocity, self.kind, self.mass, sc["gravity"]
        )
        fluid = self.kind == FLUID
        speed = np.hypot(self.velocity[fluid, 0], self.velocity[fluid, 1])
        if self.subflow:
            recorder.record_diagnostics(
                k,
                subflow_velocity_deviation=subflow.velocity_deviation(
                    self.velocity_ale, self.velocity, self.kind
                ),
            )
        recorder.record_diagnostics(
            k,
            dt=dt,
            pressure_iterations=iterations,
            kinetic_energy=kinetic,
            potential_energy=potential,
            max_speed=float(speed.max()) if speed.size else 0.0,
            free_surface_particles=self.n_surface,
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

        recorder.record_snapshot(
            k,
            x=field(self.position[:, 0]),
            y=field(self.position[:, 1]),
            u=field(self.velocity[:, 0]),
            v=field(self.velocity[:, 1]),
            pressure=field(self.pressure_ale if self.subflow else self.pressure),
        )
        if self.subflow:
            recorder.record_snapshot(k, pressure_mps=field(self.pressure))

    # -- the loop ----------------------------------------------------------------------------
    def _start(self):
        """Loop state at t = 0: eq. (6) at rest, so that sample 0 is a solved state."""
        sc = self.scene
        recorder = output.Recorder(sc, self.n_fluid, subflow=self.subflow)
        recorder.motion = self.motion
        self.probe_x, self.probe_y = recorder.probe_x, recorder.probe_y
        loop = SimpleNamespace(
            recorder=recorder,
            timers=dict.fromkeys(output.TIMERS, 0.0),
            t=0.0,
            steps=0,
            iterations_since=0,
            subflow_iterations_since=0,
            steps_since=0,
            limited_since=0,
            status="completed",
            vmax=0.0,
            next_sample=1,
            next_snapshot=0,
            wall_time=0.0,  # wall time of the finished segments (a resumed run has several)
        )
        self.n_surface = 0
        self.n_collided = 0
        dt = self.next_dt(0.0)
        self.solve_pressure(dt, loop.timers)
        loop.previous = np.zeros((2 if self.subflow else 1, len(recorder.probe_names)))
        loop.current = np.zeros_like(loop.previous)
        self.probe_values(loop.previous)
        recorder.record_probes(0, loop.previous)
        if recorder.forces is not None:
            loop.forces_previous = np.zeros(recorder.forces[:, 0].shape)
            loop.forces_current = np.zeros_like(loop.forces_previous)
            self.force_values(recorder.wall_x, loop.forces_previous)
            recorder.record_forces(0, loop.forces_previous)
        self.measure(recorder, 0, dt, 0)
        eps = 1e-9 * sc["time"]["output_interval"]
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
        """
        if getattr(self, "loop", None) is None:
            self._start()
        loop = self.loop
        recorder = loop.recorder
        timers = loop.timers
        sc = self.scene
        t_end = sc["time"]["end"]
        interval = sc["time"]["output_interval"]
        snapshot_times = recorder.snapshot_times
        eps = 1e-9 * interval
        started = wallclock.perf_counter()
        last_report = last_checkpoint = started
        tolerance = sc["pressure_solver"]["tolerance"]
        while loop.next_sample < recorder.n_samples and loop.status == "completed":
            dt = self.next_dt(loop.vmax)
            iterations, residual, loop.vmax = self.step(loop.t, dt, timers)
            t_previous = loop.t
            loop.t = t = loop.t + dt
            loop.steps += 1
            loop.steps_since += 1
            loop.iterations_since += iterations
            if self.subflow:
                loop.subflow_iterations_since += self.subflow_iterations
            if sc["guards"]["left_tank"] == "remove":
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
            if self.subflow:
                code, _ = guards.check_subflow(
                    self.velocity_ale, self.pressure_ale, self.kind, self.max_speed, self.p_bound
                )
                if code != guards.OK:
                    loop.status = f"unstable: {guards.REASONS[code]} at t={t:.6g}"
                    break
            unconverged = _unconverged("pressure", residual, iterations, tolerance)
            if self.subflow and not unconverged:
                unconverged = _unconverged(
                    "sub-flow pressure",
                    self.subflow_residual,
                    self.subflow_iterations,
                    self.subflow_tolerance,
                )
            if unconverged:
                loop.status = f"unstable: {unconverged} at t={t:.6g}"
                break
            if loop.vmax > self.speed_cap:
                loop.limited_since += guards.limit_speed(self.velocity, self.kind, self.speed_cap)
                loop.vmax = self.speed_cap
            t0 = wallclock.perf_counter()
            previous, current = loop.previous, loop.current
            self.probe_values(current)
            forces = recorder.forces is not None
            if forces:
                self.force_values(recorder.wall_x, loop.forces_current)
            # averages since the previous sample; several samples may fall in one step when the
            # output interval is shorter than dt: they share them
            mean_iterations = loop.iterations_since / loop.steps_since
            mean_subflow_iterations = loop.subflow_iterations_since / loop.steps_since
            sampled = False
            while loop.next_sample < recorder.n_samples and t >= loop.next_sample * interval - eps:
                k = loop.next_sample
                weight = (k * interval - t_previous) / dt
                recorder.record_probes(k, previous + weight * (current - previous))
                if forces:
                    recorder.record_forces(
                        k,
                        loop.forces_previous
                        + weight * (loop.forces_current - loop.forces_previous),
                    )
                self.measure(recorder, k, dt, mean_iterations)
                if self.subflow:
                    recorder.record_diagnostics(
                        k,
                        subflow_iterations=mean_subflow_iterations,
                        subflow_resets=self.subflow_resets,
                    )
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
                loop.subflow_iterations_since = 0
                if self.subflow:
                    self.subflow_resets = 0
            while (
                loop.next_snapshot < len(snapshot_times)
                and t >= snapshot_times[loop.next_snapshot] - eps
            ):
                self.snapshot(recorder, loop.next_snapshot, t)
                loop.next_snapshot += 1
            loop.previous, loop.current = current, previous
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
    fit with :class:`solver.memory.MemoryLimitError` before anything large is allocated.
    """
    scene = load_scene(scene)
    recorder = Simulation(scene, memory_limit=memory_limit).run(progress=progress)
    return recorder.to_dataset()
