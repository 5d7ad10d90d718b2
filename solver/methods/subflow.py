"""The present method (Sueyoshi et al.): the MPS step of eqs. (1)-(7) moves the particles, and
an auxiliary sub-flow field (eqs. 8-11) on the same particle arrangement gives the reported
pressure ``P_ALE``; the sub-flow never moves a particle.  The kernels, and the choices the paper
leaves open, are in :mod:`solver.subflow` (measured: docs/subflow.md); the MPS pressure of the
same run is reported beside ``P_ALE`` (``pressure_mps``).
"""

import time as wallclock

import numpy as np

from solver import guards, projection, subflow
from solver.methods.base import PressureField, SolveReport
from solver.methods.original import OriginalMethod
from solver.operators import DIM
from solver.schema import boolean, enum, integer, mapping, number

SUBFLOW_SCHEMA = mapping(
    "The sub-flow field of the present method (method: subflow; eqs. 8-11).",
    {
        "node_velocity": enum(
            "Particle (node) velocity in the convection term of eq. (8): new = u^{n+1}, "
            "the velocity with which the nodes travel over the step (eq. 7); old = u^n. "
            "Project choice, docs/subflow.md.",
            ["new", "old"],
            "new",
        ),
        "normalisation": enum(
            "Denominator of the divergence eq. (9) and the gradient of eq. (11): n0, as "
            "in the Laplacian of eq. (10), or local, the sum of weights printed in "
            "eqs. (1) and (9). Chosen by measurement, docs/subflow.md.",
            ["n0", "local"],
            "n0",
        ),
        "gradient_minimum_pressure": boolean(
            "Use the neighbourhood minimum pressure as the reference of eq. (1) in "
            "eq. (11), as the MPS step does; false uses P_i as printed (needed by the "
            "corrected operators, which are exact only with P_i). Chosen by measurement, "
            "docs/subflow.md.",
            False,
        ),
        "operators": enum(
            "Divergence of eq. (9) and pressure gradient of eq. (11): mps = as printed "
            "(eqs. 9 and 1); corrected = the same sums with the moment-matrix correction, "
            "exact for linear fields on any arrangement. Chosen by measurement, see "
            "docs/subflow.md.",
            ["mps", "corrected"],
            "corrected",
        ),
        "projection": enum(
            "Pressure equation of the projection: approximate = eq. (10) as printed, the "
            "Laplacian of eq. (3) with the divergence of eq. (9) (the two do not compose, so "
            "one projection leaves a divergence); consistent = the equation built from the "
            "gradient of eq. (11) itself, (G^T G) P = rho / dt G^T u*, with the wall pressure "
            "from the fluid's (Adami, Hu & Adams 2012) and P_ALE = 0 on the Dirichlet "
            "particles, so that D u_ALE = 0 to the solver tolerance (solver.projection; "
            "needs gradient_minimum_pressure false). Measured: docs/subflow.md (issue 39).",
            ["approximate", "consistent"],
            "approximate",
        ),
        "convection_scheme": enum(
            "Discretisation of the convection term of eq. (8): central = eq. (1) over the "
            "fluid neighbours (explicit and centred, it amplifies every mode); upwind = the "
            "corrected gradient over the upstream neighbours, limited to make no new extremum "
            "(solver.operators.upwind_convection_at). Chosen by measurement, docs/subflow.md "
            "(issue 39).",
            ["central", "upwind"],
            "central",
        ),
        "projection_gradient": enum(
            "Gradient of the consistent projection (projection: consistent): corrected = "
            "that of eq. (11) as configured; conservative = the same, changed as little as "
            "possible so that its rows stay exact for linear pressures and its columns on the "
            "fluid unknowns sum to zero (-G^T of a uniform flow vanishes: Chiu, Wang, Hu & "
            "Jameson 2012), one more sparse solve per step (solver.projection). Measured, "
            "docs/subflow.md (issue 39).",
            ["corrected", "conservative"],
            "corrected",
        ),
        "surface_nodes": enum(
            "Fluid Dirichlet particles in the consistent projection (projection: "
            "consistent): material = their u_ALE is the node velocity (they are the free "
            "surface, which moves with the particles) and enters the divergence constraint, "
            "so D u_ALE = 0 holds over every fluid row; free = their u_ALE is left to the "
            "least-squares projection. Chosen by measurement, docs/subflow.md (issue 39).",
            ["free", "material"],
            "free",
        ),
        "convection": boolean(
            "Keep the ALE convection term -((u_ALE - u) . grad) u_ALE of eq. (8).", True
        ),
        "surface_velocity": enum(
            "u_ALE on the free-surface band after each step: extrapolate = weighted mean "
            "of u_ALE over the neighbours inside the fluid (the particle velocity where "
            "there are none); particle = the particle velocity (nodes on the surface are "
            "material); free = left to eqs. (8)-(11). Chosen by measurement, see "
            "docs/subflow.md.",
            ["extrapolate", "particle", "free"],
            "extrapolate",
        ),
        "surface_set": enum(
            "Dirichlet particles (P_ALE = 0) of eq. (10): mps = those of eq. (6); "
            "open = those of them with no neighbour within re_gradient inside the cone "
            "of half-angle surface_cone around the direction where their neighbourhood "
            "is thinnest, so that holes in the jittering interior are not pressure "
            "sinks. Chosen by measurement, docs/subflow.md.",
            ["open", "mps"],
            "open",
        ),
        "hole_density": number(
            "surface_set: open takes back only particles with n* at least this times "
            "n0 (a hole in the bulk is nearly full; spray is not). Project choice.",
            exclusiveMinimum=0,
            maximum=1,
            default=0.9,
        ),
        "surface_cone": number(
            "Half-angle (degrees) of the cone of surface_set: open. Project choice.",
            exclusiveMinimum=0,
            exclusiveMaximum=90,
            default=45.0,
        ),
        "surface_asymmetry": number(
            "A fluid particle whose neighbourhood asymmetry |sum w e_ij| / sum w exceeds "
            "this counts as on the surface for surface_velocity (0 = full neighbourhood, "
            "about 0.4 at a flat surface). Chosen by measurement, docs/subflow.md.",
            minimum=0,
            maximum=1,
            default=0.1,
        ),
        "reset_deviation": number(
            "Set u_ALE = u on a runaway particle (reset_criterion), with this times "
            "the reference speed sqrt(2 g H) as the limit (0 = never). Chosen by "
            "measurement, docs/subflow.md.",
            minimum=0,
            default=1.0,
        ),
        "reset_criterion": enum(
            "Runaway particle: speed = |u_ALE| exceeds |u| by more than the limit (a "
            "sub-flow stopped at a wall is not reset); deviation = |u_ALE - u| exceeds "
            "the limit. Chosen by measurement, docs/subflow.md.",
            ["speed", "deviation"],
            "speed",
        ),
        "resync_interval": integer(
            "Set u_ALE = u every this many steps; 0 = never (the paper mentions no "
            "re-synchronisation). Project default.",
            minimum=0,
            default=0,
        ),
        "relaxation_time": number(
            "Time scale tau (s) over which u_ALE is tied to the particle velocity: "
            "before eq. (8) of every step, u_ALE += min(dt / tau, 1) (u^n - u_ALE); "
            "0 = off, as in the paper. Without it the sub-flow drifts from the particle "
            "flow and P_ALE carries less than the wall load (docs/measured.md). "
            "Project addition; the default is the paper's until one is chosen by "
            "measurement.",
            minimum=0,
            default=0.0,
        ),
        "relaxation": enum(
            "What relaxation_time relaxes: velocity = every fluid particle's u_ALE "
            "towards its u; momentum = only the mean of u_ALE over the fluid towards the "
            "mean of u (a uniform correction: the sub-flow's momentum); smoothed = "
            "each u_ALE towards the kernel mean of u over its neighbours. Project "
            "addition (docs/measured.md).",
            ["velocity", "momentum", "smoothed"],
            "velocity",
        ),
        "tolerance": number(
            "Relative residual tolerance of the eq. (10) solve; null = "
            "pressure_solver.tolerance. Looser than the MPS solve's: the sub-flow never moves "
            "a particle, so its solve error does not grow through the particle chaos. Chosen "
            "by measurement (docs/method.md).",
            nullable=True,
            exclusiveMinimum=0,
            exclusiveMaximum=1,
            default=1.0e-4,
        ),
        "sound_speed": number(
            "Sound speed c of the sub-flow (m/s); 0 = incompressible (eq. 10 with the "
            "compressibility term of eq. 6). With c > 0, eq. (10) gets the term "
            "(P^{n+1} - P^n) / (c dt)^2 of the continuity equation with kappa = "
            "1 / (rho c^2), so that fluid arriving at a wall is stopped over the time "
            "sound takes to cross the impact region instead of within one time step. "
            "The default is about 3 times the fastest flow of the built-in scenes; scale "
            "it with the impact speed. Project addition, chosen by measurement "
            "(docs/method.md).",
            minimum=0,
            default=10.0,
        ),
        "clip_negative_pressure": boolean(
            "Set negative P_ALE to zero (the sub-flow moves no particle, so it needs no "
            "such stabilisation). Project default.",
            False,
        ),
    },
    default={},
)


class SubflowMethod(OriginalMethod):
    """The MPS step, then one sub-flow step on its arrangement ``r^n`` (eqs. 8-11)."""

    name = "subflow"
    label = "present (sub-flow)"
    # measured with tracemalloc over a 0.02 s dam break at l0 = 2 mm (docs/performance.md): the
    # two pressure solves share one matrix and one solver
    bytes_per_particle = 2560
    # two pressure solves a step (solver.cost)
    relative_step_cost = 2.0
    schema_pieces = {"subflow": SUBFLOW_SCHEMA}
    fields = (
        PressureField(
            probe_variable="pressure",
            sensor_variable="sensor_pressure",
            force_variable="wall_force",
            momentum_variable="subflow_momentum",
            snapshot_variable="pressure",
        ),
        PressureField(
            probe_variable="pressure_mps",
            sensor_variable="sensor_pressure_mps",
            force_variable="wall_force_mps",
            momentum_variable="fluid_momentum",
            snapshot_variable="pressure_mps",
        ),
    )
    variables = {
        "pressure_mps": ("Pa", "wall pressure at the probe from the MPS pressure of eq. (6)"),
        "sensor_pressure_mps": (
            "Pa",
            "wall pressure averaged over the sensor face from the MPS pressure of eq. (6) "
            "(outputs.sensor_faces)",
        ),
        "subflow_iterations": (
            "1",
            "mean sub-flow pressure-solver iterations per step since the last sample",
        ),
        "subflow_velocity_deviation": ("m s-1", "rms of |u_ALE - u| over the fluid particles"),
        "subflow_resets": (
            "1",
            "particles whose u_ALE was reset to u (subflow.reset_deviation) since the last sample",
        ),
        "wall_force_mps": (
            "N m-1",
            "horizontal force of the fluid on the end wall per unit breadth from the MPS pressure",
        ),
        "subflow_momentum": (
            "kg s-1",
            "horizontal momentum of the sub-flow velocity u_ALE per unit breadth in the tank frame",
        ),
    }
    snapshot_variables = {
        "particle_pressure_mps": ("Pa", "particle pressure from the MPS pressure of eq. (6)"),
    }
    diagnostics = ("subflow_iterations", "subflow_velocity_deviation", "subflow_resets")
    permuted = OriginalMethod.permuted + (
        "velocity_ale",
        "pressure_ale",
        "position_start",
        "velocity_start",
    )

    def __init__(self, sim):
        super().__init__(sim)
        n = sim.position.shape[0]
        sf = sim.config.subflow
        self.velocity_ale = np.zeros((n, 2))  # u_ALE = u = 0 at t = 0
        self.pressure_ale = np.zeros(n)
        self.position_start = np.zeros((n, 2))  # r^n of the current step
        self.velocity_start = np.zeros((n, 2))  # u^n of the current step
        self.velocity_star_ale = np.zeros((n, 2))
        self.rhs_ale = np.zeros(n)
        self.surface_band = np.zeros(n, np.bool_)  # marked by subflow.pressure_system
        self.unknown_ale = np.zeros(n, np.bool_)
        if sf.projection == "consistent":
            self.consistent = projection.ConsistentProjection(
                n,
                sim.config.pressure_solver.method,
                conservative=sf.projection_gradient == "conservative",
            )
        if sf.relaxation == "smoothed":
            # scratch of subflow.relax_towards_smoothed_particles: <u>_i, and no particle left
            # out of the mean but the non-fluid ones
            self.smoothed_velocity = np.zeros((n, 2))
            self.none_skipped = np.zeros(n, np.bool_)
        self.steps_done = 0
        self.subflow_iterations = 0
        self.subflow_iterations_since = 0  # summed over the steps since the last sample
        self.subflow_resets = 0
        self.subflow_residual = 0.0
        tolerance = sf.tolerance
        self.subflow_tolerance = (
            sim.config.pressure_solver.tolerance if tolerance is None else tolerance
        )

    def step(self, t, dt, timers):
        """The MPS step (eqs. 4-7) from ``r^n``, then the sub-flow on ``r^n`` (eqs. 8-11)."""
        sim = self.sim
        self.position_start[:] = sim.position
        self.velocity_start[:] = sim.velocity
        vmax = self.particle_step(t, dt, timers)
        t4 = wallclock.perf_counter()
        self.subflow_step(dt, first=t == 0.0)
        timers["subflow"] += wallclock.perf_counter() - t4
        self.subflow_iterations_since += self.subflow_iterations
        return self.iterations, vmax

    def subflow_step(self, dt, first=False):
        """One step of the sub-flow field on the arrangement r^n (eqs. 8-11, solver.subflow).

        ``first``: the step from t = 0, where P_ALE has no history yet, so eq. (10) is solved
        without the sub-flow compressibility term (``subflow.sound_speed``) and gives the
        consistent initial pressure.  The body force is that of the particle step, taken at
        the start of the step on ``r^n`` (``body_force``).
        """
        sim = self.sim
        lat = sim.lattice
        sf = sim.config.subflow
        self.steps_done += 1
        if sf.resync_interval and self.steps_done % sf.resync_interval == 0:
            self.velocity_ale[:] = self.velocity_start
        if sf.relaxation_time > 0.0:
            factor = min(dt / sf.relaxation_time, 1.0)
            if sf.relaxation == "velocity":
                subflow.relax_towards_particles(
                    self.velocity_ale, self.velocity_start, sim.kind, factor
                )
            elif sf.relaxation == "momentum":
                subflow.relax_mean_towards_particles(
                    self.velocity_ale, self.velocity_start, sim.kind, factor
                )
            else:
                subflow.relax_towards_smoothed_particles(
                    self.position_start,
                    self.velocity_ale,
                    self.velocity_start,
                    sim.kind,
                    self.none_skipped,
                    *sim.neighbours(lat.re_gradient),
                    lat.re_gradient,
                    factor,
                    self.smoothed_velocity,
                )
        node_velocity = sim.velocity if sf.node_velocity == "new" else self.velocity_start
        unknown = self.unknown
        if sf.surface_set == "open":
            unknown = self.unknown_ale
            self.holes_filled = subflow.surface_set(
                self.position_start,
                sim.kind,
                self.unknown,
                self.number_density,
                sf.hole_density * lat.n0_number_density,
                *sim.neighbours(lat.re_gradient),
                lat.re_gradient,
                np.cos(np.radians(sf.surface_cone)),
                unknown,
            )
        coef = 2.0 * DIM / (lat.lambda_laplacian * lat.n0_laplacian)
        compressible = sf.sound_speed > 0.0 and not first
        if compressible:
            shift = 1.0 / (sf.sound_speed * dt) ** 2  # rho kappa / dt^2, kappa = 1/(rho c^2)
        else:
            shift = sim.density * sim.config.mps.compressibility / dt**2
        subflow.predict(
            self.position_start,
            self.velocity_ale,
            node_velocity,
            sim.kind,
            sim.start,
            sim.index,
            lat.re_gradient,
            lat.re_laplacian,
            coef,
            sim.viscosity,
            self.body_force,
            dt,
            sf.convection,
            sf.convection_scheme == "upwind",
            self.velocity_star_ale,
        )
        if sf.projection == "consistent":
            # incompressible without a sound speed: (C1) needs no shift to be definite
            self.consistent_step(
                dt, unknown, shift if compressible else 0.0, compressible, node_velocity
            )
        else:
            self.approximate_step(dt, unknown, shift, compressible, coef)
        if sf.surface_velocity != "free":
            band = self.surface_band
            if sf.surface_velocity == "particle":
                self.velocity_ale[band] = sim.velocity[band]
            else:
                subflow.extrapolate_band(
                    self.position_start,
                    self.velocity_ale,
                    sim.velocity,
                    sim.kind,
                    band,
                    sim.start,
                    sim.index,
                    lat.re_laplacian,
                )
        if sf.reset_deviation > 0.0:
            self.subflow_resets += subflow.reset_runaways(
                self.velocity_ale,
                sim.velocity,
                sim.kind,
                sf.reset_deviation * sim.speed_ref,
                sf.reset_criterion == "speed",
            )

    def approximate_step(self, dt, unknown, shift, compressible, coef):
        """Eqs. (9)-(11) as printed (``subflow.projection: approximate``): the right-hand side
        from the divergence of eq. (9), the Laplacian of eq. (3) (coefficient ``coef``, that of
        the step's eq. 8), the gradient of eq. (11)."""
        sim = self.sim
        lat = sim.lattice
        sf = sim.config.subflow
        ps = sim.config.pressure_solver
        # the MPS solve of this step is done and nothing reads its matrix again, so eq. (10) is
        # assembled into the same buffers (in the same neighbour pass as its right-hand side)
        # and set up in the same solver object (work space, aggregation buffers): one set, not
        # two (0.76 kB per particle less at l0 = 2.5 mm)
        self.surface_tied = subflow.pressure_system(
            self.position_start,
            self.velocity_star_ale,
            sim.kind,
            unknown,
            sim.start,
            sim.index,
            *sim.neighbours(lat.re_gradient),
            lat.re_gradient,
            lat.n0_gradient,
            sf.normalisation == "local",
            sf.operators == "corrected",
            sim.density,
            dt,
            sf.surface_asymmetry,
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
            self.diag, sim.start, self.row_len, self.col, self.val, unknown, keep_coarse_space=True
        )
        self.subflow_iterations, self.subflow_residual = self.poisson.solve(
            self.rhs_ale, self.pressure_ale, self.subflow_tolerance, ps.max_iterations
        )
        if sf.clip_negative_pressure:
            np.maximum(self.pressure_ale, 0.0, out=self.pressure_ale)
        subflow.project(
            self.position_start,
            self.velocity_star_ale,
            sim.kind,
            self.pressure_ale,
            *sim.neighbours(lat.re_gradient),
            lat.re_gradient,
            lat.n0_gradient,
            sf.normalisation == "local",
            sf.gradient_minimum_pressure,
            sf.operators == "corrected",
            sim.density,
            dt,
            self.velocity_ale,
        )

    def consistent_step(self, dt, unknown, shift, compressible, node_velocity):
        """The consistent projection (``subflow.projection: consistent``, solver.projection):
        ``(G^T G + shift) P_ALE = rho / dt G^T u* - G^T k (+ shift P^n)`` with ``G`` the
        gradient of eq. (11), the wall condition of Adami, Hu & Adams (2012) and ``P_ALE = 0``
        on the Dirichlet particles; then ``u_ALE = u* - dt / rho (G P + k)``."""
        sim = self.sim
        lat = sim.lattice
        sf = sim.config.subflow
        ps = sim.config.pressure_solver
        near = sim.neighbours(lat.re_gradient)
        self.subflow_iterations, self.subflow_residual = self.consistent.step(
            self.position_start, sim.kind, unknown, *near, lat.re_gradient, lat.n0_gradient,
            sf.normalisation == "local", sf.operators == "corrected", lat.re_gradient,
            self.body_force, sim.density, dt, shift, compressible, self.velocity_star_ale,
            self.pressure_ale, self.subflow_tolerance, ps.max_iterations, self.velocity_ale,
            sf.surface_nodes == "material", node_velocity,
        )  # fmt: skip
        if sf.surface_velocity != "free":
            self.surface_tied = subflow.surface_band(
                self.position_start, sim.kind, self.consistent.unknown, *near, lat.re_gradient,
                sf.surface_asymmetry, self.surface_band,
            )  # fmt: skip

    def field_arrays(self):
        return ((self.pressure_ale, self.velocity_ale), (self.sim.pressure, self.sim.velocity))

    def solves(self):
        return super().solves() + (
            SolveReport(
                "sub-flow pressure",
                self.subflow_residual,
                self.subflow_iterations,
                self.subflow_tolerance,
            ),
        )

    def check(self):
        sim = self.sim
        code, _ = guards.check_subflow(
            self.velocity_ale, self.pressure_ale, sim.kind, sim.max_speed, sim.p_bound
        )
        return code

    def sample(self):
        return {
            "subflow_velocity_deviation": subflow.velocity_deviation(
                self.velocity_ale, self.sim.velocity, self.sim.kind
            )
        }

    def interval(self, steps):
        values = {
            "subflow_iterations": self.subflow_iterations_since / steps,
            "subflow_resets": self.subflow_resets,
        }
        return values

    def restart_interval(self):
        self.subflow_iterations_since = 0
        self.subflow_resets = 0
