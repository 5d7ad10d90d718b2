"""The original MPS method (Koshizuka & Oka 1996; the paper's eqs. 1-7), one step.

1. :func:`solver.mps.explicit_step`, eq. (4): viscosity (eq. 3) and the body force, ``r*``.
2. :func:`solver.mps.collide`: the collision model (``collision``).
3. Number density at ``r*`` (eq. 5), the free surface, the pressure Poisson equation (eq. 6) and
   its solve (:mod:`solver.pressure`).
4. :func:`solver.mps.correct`, eq. (7): the pressure gradient (eq. 1) corrects ``u`` and ``r``.
5. The wall surface condition (:func:`solver.walls.wall_surface`).

The reported pressure is the MPS pressure of eq. (6).
"""

import time as wallclock

import numpy as np

from solver import mps, pressure, walls
from solver.methods.base import Method, PressureField, SolveReport
from solver.operators import DIM, number_density
from solver.pressure.sources import SOURCE_SCHEMA
from solver.schema import boolean, enum, mapping, number

KO1996 = "Koshizuka & Oka (1996, Nucl. Sci. Eng. 123)"
MPS_BOOK = (
    "the Koshizuka-lab MPS sample code (Koshizuka, Shibata, Kondo, Matsunaga, "
    "'Moving Particle Semi-implicit Method', Academic Press 2018)"
)

MPS_SCHEMA = mapping(
    "MPS model parameters.",
    {
        "re_number_density": number(
            f"Radius for number density (in l0); {KO1996}.",
            exclusiveMinimum=0,
            default=2.1,
        ),
        "re_gradient": number(
            f"Radius for the gradient (in l0); {KO1996}.",
            exclusiveMinimum=0,
            default=2.1,
        ),
        "re_laplacian": number(
            f"Radius for the Laplacian (in l0); {KO1996}.",
            exclusiveMinimum=0,
            default=4.0,
        ),
        "surface_beta": number(
            f"Free surface if n < beta * n0; {KO1996}.",
            exclusiveMinimum=0,
            exclusiveMaximum=1,
            default=0.97,
        ),
        "relaxation": number(
            f"Relaxation of the pressure source term; {MPS_BOOK}.",
            exclusiveMinimum=0,
            maximum=1,
            default=0.2,
        ),
        "source": SOURCE_SCHEMA,
        "compressibility": number(
            f"Artificial compressibility (1/Pa); {MPS_BOOK}.",
            minimum=0,
            default=0.45e-9,
        ),
        "gradient_normalisation": enum(
            f"Gradient denominator: n0 ({KO1996}) or local, the sum of weights "
            "in Sueyoshi et al.'s eq. (1).",
            ["n0", "local"],
            "n0",
        ),
        "gradient_minimum_pressure": boolean(
            f"Replace phi_i in eq. (1) by the neighbourhood minimum pressure, so that "
            f"every pair repels ({KO1996}); false uses phi_i as printed.",
            True,
        ),
        "clip_negative_pressure": boolean(
            f"Set negative pressure to zero; {KO1996}, {MPS_BOOK}.", True
        ),
        "neighbour_skin": number(
            "Neighbour-list skin (in l0); project default.", minimum=0, default=0.5
        ),
    },
    default={},
)

COLLISION_SCHEMA = mapping(
    "Particle collision model.",
    {
        "enabled": boolean(f"Apply the collision model; {MPS_BOOK}.", True),
        "distance": number(
            f"Collision distance (in l0); {KO1996}, {MPS_BOOK}.",
            exclusiveMinimum=0,
            exclusiveMaximum=1,
            default=0.5,
        ),
        "restitution": number(
            f"Coefficient of restitution; {KO1996}, {MPS_BOOK}.",
            minimum=0,
            maximum=1,
            default=0.2,
        ),
    },
    default={},
)


class OriginalMethod(Method):
    """The MPS step of eqs. (4)-(7); the pressure it reports is that of eq. (6)."""

    name = "original"
    label = "original MPS"
    # measured with tracemalloc over a 0.02 s dam break at l0 = 2 mm (docs/performance.md)
    bytes_per_particle = 2048
    schema_pieces = {"mps": MPS_SCHEMA, "collision": COLLISION_SCHEMA}
    fields = (
        PressureField(
            probe_variable="pressure",
            sensor_variable="sensor_pressure",
            force_variable="wall_force",
            momentum_variable="fluid_momentum",
            snapshot_variable="pressure",
        ),
    )

    def __init__(self, sim):
        super().__init__(sim)
        n = sim.position.shape[0]
        scene = sim.config
        self.number_density = np.zeros(n)
        self.unknown = np.zeros(n, np.bool_)
        self.scratch = np.zeros((n, 2))
        self.body_force = np.zeros((n, 2))  # per unit mass, of the current step (motion)
        # the Poisson matrix in row format and its solver (work space allocated once)
        self.poisson = pressure.make_solver(scene.pressure_solver.method, n)
        self.diag = np.zeros(n)
        self.row_len = np.zeros(n, np.int64)
        self.rhs = np.zeros(n)
        self.col = np.zeros(0, np.int32)
        self.val = np.zeros(0)
        self.n_surface = 0
        self.rebuilds_at_setup = -1  # the list build of the last set-up of eq. (6)
        self.n_collided = 0
        self.iterations = 0
        self.residual = 0.0

    def on_rebuild(self):
        """Grow the matrix buffers with the neighbour list."""
        sim = self.sim
        if self.col.shape[0] < int(sim.index.shape[0] * 1.03) + 16:
            # 10 % headroom: the list grows at impacts, but each entry costs 12 bytes here; the
            # spare tail beyond the list also takes the deflated solver's rows that have no room
            # for their A Z entries in place (a few per thousand, see pressure.DeflatedCG)
            capacity = int(sim.index.shape[0] * 1.1) + 16
            self.col = np.zeros(capacity, np.int32)
            self.val = np.zeros(capacity)

    # -- eq. (6) ------------------------------------------------------------------------------
    permuted = ("body_force",)

    def solve_pressure(self, dt, timers):
        """Number density at r* (eq. 5), free surface, the Poisson matrix and eq. (6).

        Sets ``iterations`` and ``residual``.  The sub-flow solve of the same step (eq. 10)
        then sets up the same solver object again, keeping the deflation aggregates of this
        set-up; the next step's set-up repairs them for its unknowns unless the neighbour list
        was rebuilt (the particles reordered) in between.
        """
        sim = self.sim
        lat = sim.lattice
        m = sim.config.mps
        ps = sim.config.pressure_solver
        t0 = wallclock.perf_counter()
        number_density(
            sim.position,
            sim.not_dummy,
            *sim.neighbours(lat.re_number_density),
            lat.re_number_density,
            self.number_density,
        )
        self.n_surface = self.mark_unknowns()
        higher_order = self.higher_order_laplacian()
        if higher_order:
            coef = self.hl_coefficient
        else:
            coef = 2.0 * DIM / (lat.lambda_laplacian * lat.n0_laplacian)
        shift = sim.density * m.compressibility / dt**2
        rate = self.assembly_rate()
        pressure.assemble_poisson(
            sim.position,
            sim.kind,
            self.unknown,
            sim.start,
            sim.index,
            lat.re_laplacian,
            coef,
            shift,
            self.diag,
            self.row_len,
            self.col,
            self.val,
            higher_order,
            self.missing_weight_n0(),
            None if rate is None else sim.velocity,
            rate,
        )
        if shift == 0.0:
            pressure.pin_isolated_groups(
                self.unknown, self.diag, sim.start, self.row_len, self.col, self.val
            )
        self.fill_source(dt)
        # between two list builds the particle order stays, so the deflation aggregates of the
        # last step carry over, repaired for the new unknowns (half the aggregations)
        same_order = sim.rebuilds == self.rebuilds_at_setup
        self.rebuilds_at_setup = sim.rebuilds
        self.poisson.setup(
            self.diag,
            sim.start,
            self.row_len,
            self.col,
            self.val,
            self.unknown,
            keep_coarse_space="repair" if same_order else False,
        )
        t1 = wallclock.perf_counter()
        self.iterations, self.residual = self.poisson.solve(
            self.rhs, sim.pressure, ps.tolerance, ps.max_iterations
        )
        if m.clip_negative_pressure:
            np.maximum(sim.pressure, 0.0, out=sim.pressure)
        t2 = wallclock.perf_counter()
        timers["pressure_assembly"] += t1 - t0
        timers["pressure_solve"] += t2 - t1

    def surface_rule(self):
        """The kernel that marks the unknowns of eq. (6), ``rule(kind, number_density, n0,
        beta, out_unknown) -> count``: the free surface of Koshizuka & Oka (1996), Dirichlet
        where ``n_i < beta n0`` (:func:`solver.pressure.free_surface`)."""
        return pressure.free_surface

    def mark_unknowns(self):
        """The unknowns of eq. (6) in ``unknown`` by :meth:`surface_rule`.  Returns the number
        of free-surface particles."""
        sim = self.sim
        return self.surface_rule()(
            sim.kind,
            self.number_density,
            sim.lattice.n0_number_density,
            sim.config.mps.surface_beta,
            self.unknown,
        )

    def missing_weight_n0(self):
        """``missing_n0`` of :func:`solver.pressure.assemble_poisson`: 0, no space potential
        particles (a Dirichlet neighbour's entry is already on the diagonal); the stabilised
        method's ``free_surface: space_potential`` gives the Laplacian's ``n0``."""
        return 0.0

    def assembly_rate(self):
        """An array (length N) for the number-density rate that the Poisson assembly computes
        in its pass (``rate`` of :func:`solver.pressure.assemble_poisson`), or None: eq. (6)
        does not read it (the stabilised method's mixed source does)."""
        return None

    def fill_source(self, dt):
        """The right-hand side of eq. (6) in ``rhs``: the scene's ``mps.source``."""
        sim = self.sim
        m = sim.config.mps
        pressure.source_term(m.source)(
            self.number_density,
            self.unknown,
            sim.lattice.n0_number_density,
            sim.density,
            dt,
            m.relaxation,
            self.rhs,
        )

    def start(self, dt, timers):
        self.solve_pressure(dt, timers)

    # -- one step -----------------------------------------------------------------------------
    def particle_step(self, t, dt, timers):
        """Eqs. (4)-(7) and the wall condition: the particles from ``t`` to ``t + dt``.

        Returns the largest particle speed after the step.
        """
        sim = self.sim
        lat = sim.lattice
        m = sim.config.mps
        c = sim.config.collision
        t0 = wallclock.perf_counter()
        sim.motion.body_force(t, sim.position, sim.velocity, self.body_force)
        mps.explicit_step(
            sim.position,
            sim.velocity,
            sim.kind,
            sim.start,
            sim.index,
            lat.re_laplacian,
            2.0 * DIM / (lat.lambda_laplacian * lat.n0_laplacian),
            sim.viscosity,
            self.body_force,
            dt,
            self.scratch,
        )
        if c.enabled:
            self.n_collided = mps.collide(
                sim.position,
                sim.velocity,
                sim.kind,
                *sim.neighbours(c.distance * sim.l0),
                c.distance * sim.l0,
                c.restitution,
                dt,
                self.scratch,
            )
        t1 = wallclock.perf_counter()
        sim.maybe_rebuild()
        t2 = wallclock.perf_counter()
        self.solve_pressure(dt, timers)
        t3 = wallclock.perf_counter()
        vmax = mps.correct(
            sim.position,
            sim.velocity,
            sim.kind,
            sim.pressure,
            *sim.neighbours(lat.re_gradient),
            lat.re_gradient,
            lat.n0_gradient,
            m.gradient_normalisation == "local",
            m.gradient_minimum_pressure,
            sim.density,
            dt,
            self.scratch,
            self.symmetric_gradient(),
            self.space_potential_gradient(),
        )
        self.after_correction(dt)
        tank = sim.config.tank
        beyond, depth = walls.wall_surface(
            sim.position,
            sim.velocity,
            sim.kind,
            tank.length,
            tank.height,
            tank.roof,
            (tank.wall_layers + tank.dummy_layers) * sim.l0,
            sim.config.walls.surface_condition == "no_penetration",
        )
        sim.wall_corrected += beyond
        sim.wall_penetration = max(sim.wall_penetration, depth)
        t4 = wallclock.perf_counter()
        timers["explicit"] += (t1 - t0) + (t4 - t3)
        timers["neighbours"] += t2 - t1
        return vmax

    def space_potential_gradient(self):
        """Whether eq. (7) adds the space potential particle's term (:func:`solver.mps.correct`;
        the stabilised method's ``stabilised.free_surface: space_potential``)."""
        return False

    def after_correction(self, dt):
        """A correction of the particles after eq. (7) (none here; the stabilised method's
        dynamic stabilisation)."""
        return None

    def symmetric_gradient(self):
        """Whether eq. (7) takes the pairwise-antisymmetric gradient (the stabilised method) instead
        of eq. (1) (:func:`solver.mps.correct`)."""
        return False

    def higher_order_laplacian(self):
        """Whether the Poisson matrix of eq. (6) takes the higher-order Laplacian of Khayyer &
        Gotoh (2010) instead of eq. (3) (``higher_order`` of
        :func:`solver.pressure.assemble_poisson`; the stabilised method's
        ``stabilised.laplacian``); ``hl_coefficient`` is then its ``coef``."""
        return False

    def step(self, t, dt, timers):
        vmax = self.particle_step(t, dt, timers)
        return self.iterations, vmax

    def field_arrays(self):
        return ((self.sim.pressure, self.sim.velocity),)

    def solves(self):
        tolerance = self.sim.config.pressure_solver.tolerance
        return (SolveReport("pressure", self.residual, self.iterations, tolerance),)

    def free_surface_particles(self):
        return self.n_surface
