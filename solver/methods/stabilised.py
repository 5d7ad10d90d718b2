"""A stabilised MPS step, beyond the paper: a refined MPS pressure built on the original step.

The step is that of :mod:`solver.methods.original` (eqs. 4-7: the explicit step, the collision
model, eq. (6)'s Poisson equation with its quasi-compressibility, the correction of eq. 7), with
four ingredients, each a key of the scene's ``stabilised`` section that switches it back (docs/
stabilised.md measures each, and what switching it off does):

1. ``pressure_gradient: symmetric`` (issue 22): the pairwise-antisymmetric gradient
   ``(d / n0) sum_j w (P_i + P_j) r_ij / |r_ij|^2`` (:func:`solver.operators.
   symmetric_gradient_at`; Monaghan 1992 for SPH) instead of eq. (1) with the neighbourhood
   minimum pressure (Koshizuka & Oka 1996), whose two pair forces differ: equal and opposite
   pair forces, repulsive for ``P >= 0`` (negative pressures are clipped), the adjoint of the
   divergence of eq. (9) with the same ``n0``.
2. ``free_surface: space_potential`` (issue 36): no threshold decides the free surface; every
   fluid and wall particle is an unknown, and one whose neighbourhood is short gets a virtual
   neighbour of pressure 0 carrying the missing weight, in the matrix (``missing_n0`` of
   :func:`solver.operators.poisson_row_at`) and in the gradient (:func:`solver.operators.
   space_potential_gradient_at`): the space potential particle of Tsuruta, Khayyer & Gotoh
   (2015).  The pressure goes to 0 continuously as the neighbours go, instead of switching
   between an unknown and ``P = 0`` from one step to the next.
3. ``source: mixed`` (issue 36): the higher-order source of Khayyer & Gotoh (2009), the rate of
   the number density at the Laplacian's radius, plus ``mixed_gamma`` times eq. (6)'s
   number-density deviation, after Tanaka & Masunaga (2010) (:func:`solver.pressure.sources.
   mixed_source`).  With the rate taken over the narrow gradient radius (2.1 l0) the step was
   unstable; over the Laplacian's (4 l0) it is not (docs/stabilised.md).
4. ``dynamic_stabilisation`` (issue 36): pairs closer than ``stabilisation_distance`` are pushed
   apart by a share of their overlap, after Tsuruta, Khayyer & Gotoh (2013)
   (:func:`solver.mps.dynamic_stabilisation`).

``laplacian: higher_order`` swaps eq. (3) in the matrix for the higher-order Laplacian of
Khayyer & Gotoh (2010), normalised on the initial lattice; measured and left off (docs/
stabilised.md, "Higher-order Laplacian").  Tried and not kept (scratch code; docs/stabilised.md):
the mixed source with the narrow divergence, the corrected and CMPS gradients (Khayyer & Gotoh
2011, 2008), an exact projection ``D D^T`` and Fickian shifting (after Lind et al. 2012).
"""

import numpy as np

from solver import mps, pressure
from solver.geometry import higher_order_laplacian_coefficient
from solver.methods.original import OriginalMethod
from solver.schema import enum, mapping, number

MONAGHAN1992 = "Monaghan (1992, Annu. Rev. Astron. Astrophys. 30, 543-574)"
KG2010 = "Khayyer & Gotoh (2010, Appl. Ocean Res. 32, 124-131)"
KG2009 = "Khayyer & Gotoh (2009, Coast. Eng. 56, 419-440)"
TM2010 = "Tanaka & Masunaga (2010, J. Comput. Phys. 229, 4279-4290)"
TKG2013 = "Tsuruta, Khayyer & Gotoh (2013, Comput. Fluids 82, 158-164)"
TKG2015 = "Tsuruta, Khayyer & Gotoh (2015, Int. J. Comput. Fluid Dyn. 29, 100-119)"

STABILISED_SCHEMA = mapping(
    "Stabilised MPS step (method: stabilised).",
    {
        "pressure_gradient": enum(
            "Pressure gradient of eq. (7): symmetric, the pairwise-antisymmetric form "
            f"(d / n0) sum_j w (P_i + P_j) r_ij / r^2 of {MONAGHAN1992} with the MPS kernel; "
            "minimum, eq. (1) with the neighbourhood minimum pressure as in the original method.",
            ["symmetric", "minimum"],
            "symmetric",
        ),
        "laplacian": enum(
            "Laplacian of the pressure Poisson matrix: standard, eq. (3) with lambda; "
            f"higher_order, the HL of {KG2010}, pair weight C (5 - d) re / (n0 r^3) with C "
            "normalised to be exact for a quadratic on the initial lattice "
            "(solver.geometry.higher_order_laplacian_coefficient).",
            ["standard", "higher_order"],
            "standard",
        ),
        "free_surface": enum(
            "Free surface of the Poisson equation: threshold, Dirichlet P = 0 where n < beta n0 "
            "(Koshizuka & Oka 1996, mps.surface_beta); space_potential, every fluid and wall "
            f"particle an unknown with the space potential particle of {TKG2015} in the matrix "
            "and the gradient (missing_n0 of solver.operators.poisson_row_at, "
            "solver.operators.space_potential_gradient_at).",
            ["threshold", "space_potential"],
            "space_potential",
        ),
        "source": enum(
            "Source of the Poisson equation: paper, eq. (6) as the original method (mps.source, "
            f"mps.relaxation); mixed, the higher-order source of {KG2009} (the rate of the "
            "number density, with the Laplacian's radius) plus mixed_gamma times the "
            f"number-density deviation of eq. (6), after {TM2010} "
            "(solver.pressure.sources.mixed_source).",
            ["paper", "mixed"],
            "mixed",
        ),
        "mixed_gamma": number(
            "Coefficient of the number-density deviation in the mixed source (1: eq. 6 "
            f"without relaxation); small, as in {TM2010}.",
            minimum=0,
            maximum=1,
            default=0.05,
        ),
        "dynamic_stabilisation": number(
            f"Coefficient of the pairwise position correction after {TKG2013} "
            "(solver.mps.dynamic_stabilisation): the share of the overlap below "
            "stabilisation_distance removed per step; 0 switches it off.",
            minimum=0,
            maximum=1,
            default=0.2,
        ),
        "stabilisation_distance": number(
            "Pairs closer than this (in l0) are pushed apart by the dynamic stabilisation.",
            exclusiveMinimum=0,
            maximum=1,
            default=0.9,
        ),
    },
    default={},
)


class StabilisedMethod(OriginalMethod):
    """The MPS step of eqs. (4)-(7) with the pairwise-antisymmetric pressure gradient."""

    name = "stabilised"
    label = "stabilised MPS"
    schema_pieces = {**OriginalMethod.schema_pieces, "stabilised": STABILISED_SCHEMA}
    # the same arrays as the original method
    bytes_per_particle = OriginalMethod.bytes_per_particle
    # python -m solver bench --quick --threads 1 --interleave (docs/stabilised.md, target 5):
    # 1.36-1.52 original particle-steps (the rate source and the stabilisation are a neighbour
    # pass each, the space potential entry rides on the matrix assembly)
    relative_step_cost = 1.45

    def __init__(self, sim):
        super().__init__(sim)
        lat = sim.lattice
        self.hl_coefficient = higher_order_laplacian_coefficient(
            lat.l0, lat.re_laplacian, lat.n0_laplacian
        )
        # Dn/Dt of the mixed source, written by the Poisson assembly of each step
        self.number_density_rate = np.zeros(sim.position.shape[0])

    def symmetric_gradient(self):
        return self.sim.config.stabilised.pressure_gradient == "symmetric"

    def space_potential(self):
        """Whether the free surface is that of the space potential particles (Tsuruta et al.
        2015) instead of the threshold ``n < beta n0``."""
        return self.sim.config.stabilised.free_surface == "space_potential"

    def surface_rule(self):
        """Every fluid and wall particle an unknown (:func:`solver.pressure.
        space_potential_unknowns`) with the space potential surface, else the threshold."""
        if self.space_potential():
            return pressure.space_potential_unknowns
        return super().surface_rule()

    def missing_weight_n0(self):
        """The space potential particle's entry of each Poisson row (``missing_n0`` of
        :func:`solver.operators.poisson_row_at`): the Laplacian's ``n0``.  Written for eq. (3)
        (the key check refuses it with the higher-order Laplacian)."""
        return self.sim.lattice.n0_laplacian if self.space_potential() else 0.0

    def space_potential_gradient(self):
        return self.space_potential() and self.symmetric_gradient()

    def fill_source(self, dt):
        """The mixed source (:func:`solver.pressure.sources.mixed_source`) or eq. (6)."""
        sim = self.sim
        st = sim.config.stabilised
        if st.source != "mixed":
            return super().fill_source(dt)
        lat = sim.lattice
        pressure.mixed_source_from_rate(
            self.number_density_rate,
            sim.kind,
            self.unknown,
            lat.n0_laplacian,
            self.number_density,
            lat.n0_number_density,
            sim.density,
            dt,
            st.mixed_gamma,
            self.rhs,
        )
        return None

    def assembly_rate(self):
        """The mixed source's ``Dn/Dt`` (:func:`solver.pressure.sources.mixed_source`, over the
        non-dummy neighbours within the Laplacian's radius at ``(r*, u*)``) from the Poisson
        assembly's pass over the same pairs (``number_density_rate``)."""
        if self.sim.config.stabilised.source != "mixed":
            return None
        return self.number_density_rate

    def after_correction(self, dt):
        """The dynamic stabilisation (:func:`solver.mps.dynamic_stabilisation`) when on.

        It runs after eq. (7), so the largest speed that sets the next time step is that of eq.
        (7); the velocities it changes reach the time step one step later.  Measured (5 mm dam
        break to 0.6 s): in 209 of 1,777 steps a stabilised particle was faster than that
        speed, by at most 5 %, so the Courant number lags by at most 5 % for one step."""
        sim = self.sim
        st = sim.config.stabilised
        if st.dynamic_stabilisation <= 0.0:
            return None
        self.n_stabilised = mps.dynamic_stabilisation(
            sim.position,
            sim.velocity,
            sim.kind,
            *sim.neighbours(st.stabilisation_distance * sim.l0),
            st.stabilisation_distance * sim.l0,
            st.dynamic_stabilisation,
            dt,
            self.scratch,
        )
        return None

    def higher_order_laplacian(self):
        return self.sim.config.stabilised.laplacian == "higher_order"
