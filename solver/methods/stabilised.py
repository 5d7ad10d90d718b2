"""A stabilised MPS step, beyond the paper: the original step with a momentum-conserving gradient.

The step is that of :mod:`solver.methods.original` (eqs. 4-7: the explicit step, the collision
model, the number-density source of eq. 6 with its relaxation and quasi-compressibility), except
for the pressure gradient of eq. (7).  Eq. (1) with the neighbourhood minimum pressure (Koshizuka
& Oka 1996) makes every pair repel, but the two forces of a pair differ (each particle has its own
minimum), so the pressure forces do not balance and a resting lattice keeps boiling (docs/
stabilised.md).  Here the pressure force is the pairwise-antisymmetric form
``(d / n0) sum_j w (P_i + P_j) r_ij / |r_ij|^2`` (:func:`solver.operators.symmetric_gradient_at`;
Monaghan 1992 for SPH): equal and opposite pair forces, repulsive for ``P >= 0`` (negative
pressures are clipped, ``mps.clip_negative_pressure``), and the adjoint of the divergence of eq. (9)
with the same ``n0``, so the work of the pressure on the particles is that of its divergence.

The ingredients the issue proposed were chosen by measurement (docs/stabilised.md lists each, the
scene and the number): the higher-order source of Khayyer & Gotoh (2009), the mixed source of
Tanaka & Masunaga (2010) with quasi-compressibility, an exact projection with a divergence
consistent with its gradient (``D = -G^T``), the corrected gradient of Khayyer & Gotoh (2011),
the CMPS gradient of Khayyer & Gotoh (2008) and Fickian particle shifting (after Lind et al. 2012)
were each tried on the still-water scene; only the antisymmetric gradient lowered the largest speed
at no extra cost, so it is the only ingredient here, a scene parameter
(``stabilised.pressure_gradient``) that can be switched back to eq. (1) for comparison.

``stabilised.laplacian: higher_order`` swaps the Laplacian of the Poisson matrix (eq. 3) for the
higher-order Laplacian of Khayyer & Gotoh (2010), normalised on the initial lattice (docs/
stabilised.md, "Higher-order Laplacian"); the default ``standard`` is eq. (3).
"""

from solver.geometry import higher_order_laplacian_coefficient
from solver.methods.original import OriginalMethod
from solver.schema import enum, mapping

MONAGHAN1992 = "Monaghan (1992, Annu. Rev. Astron. Astrophys. 30, 543-574)"
KG2010 = "Khayyer & Gotoh (2010, Appl. Ocean Res. 32, 124-131)"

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
    },
    default={},
)


class StabilisedMethod(OriginalMethod):
    """The MPS step of eqs. (4)-(7) with the pairwise-antisymmetric pressure gradient."""

    name = "stabilised"
    label = "stabilised MPS"
    schema_pieces = {**OriginalMethod.schema_pieces, "stabilised": STABILISED_SCHEMA}
    # the same arrays as the original method; the gradient loop costs the same
    bytes_per_particle = OriginalMethod.bytes_per_particle

    def __init__(self, sim):
        super().__init__(sim)
        lat = sim.lattice
        self.hl_coefficient = higher_order_laplacian_coefficient(
            lat.l0, lat.re_laplacian, lat.n0_laplacian
        )

    def symmetric_gradient(self):
        return self.sim.config.stabilised.pressure_gradient == "symmetric"

    def higher_order_laplacian(self):
        return self.sim.config.stabilised.laplacian == "higher_order"
