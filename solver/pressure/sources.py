"""Source terms of the pressure Poisson equation (eq. 6), chosen by name from :data:`SOURCES`.

The paper's source (``"paper"``, today the only one) is the number-density deviation of eq. (6),
``-(rho / dt^2) (n* - n0) / n0``, with the relaxation coefficient of the Koshizuka-lab sample code
(:func:`mps_source`).

Every entry of :data:`SOURCES` is a numba kernel called as

    source(number_density, unknown, n0, density, dt, relaxation, out)

that writes the right-hand side for ``-laplacian(P)`` (:mod:`solver.pressure.poisson`) into
``out``: the source on the unknowns, 0 on every other row (the identity rows).  A new source term
is one kernel with this signature and one entry here; :data:`SOURCE_SCHEMA` (the scene key that
chooses it) lists the entries' names.
"""

import numba
from numba import prange


@numba.njit(parallel=True, cache=True)
def mps_source(number_density, unknown, n0, density, dt, relaxation, out):
    """Right-hand side of eq. (6): ``relaxation * rho / dt^2 * (n* - n0) / n0`` on the unknowns.

    Written for ``-laplacian(P)``, so the sign of eq. (6) flips.  The relaxation coefficient
    (default 0.2, Koshizuka-lab sample code) damps the response to number-density errors.
    """
    c = relaxation * density / (dt * dt * n0)
    for i in prange(number_density.shape[0]):
        out[i] = c * (number_density[i] - n0) if unknown[i] else 0.0


#: the source terms of eq. (6) by name (signature in the module docstring)
SOURCES = {"paper": mps_source}

#: JSON-Schema piece of the scene key that chooses the source term
SOURCE_SCHEMA = {
    "type": "string",
    "enum": list(SOURCES),
    "description": "Source term of the pressure Poisson equation (eq. 6): paper: the "
    "number-density deviation (n* - n0) / n0 with the relaxation coefficient.",
    "default": "paper",
}


def source_term(name):
    """The source kernel called ``name``; an unknown name raises a one-line ``ValueError``."""
    try:
        return SOURCES[name]
    except KeyError:
        allowed = ", ".join(SOURCES)
        raise ValueError(f"unknown pressure source {name!r}: one of {allowed}") from None
