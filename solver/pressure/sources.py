"""Source terms of the pressure Poisson equation (eq. 6), chosen by name from :data:`SOURCES`.

The paper's source (``"paper"``, today the only entry of :data:`SOURCES`) is the number-density
deviation of eq. (6), ``-(rho / dt^2) (n* - n0) / n0``, with the relaxation coefficient of the
Koshizuka-lab sample code (:func:`mps_source`).  The stabilised method's mixed source
(:func:`mixed_source`, ``stabilised.source: mixed``) also reads the predicted velocities, so it
has its own signature and is not an entry there.

Every entry of :data:`SOURCES` is a numba kernel called as

    source(number_density, unknown, n0, density, dt, relaxation, out)

that writes the right-hand side for ``-laplacian(P)`` (:mod:`solver.pressure.poisson`) into
``out``: the source on the unknowns, 0 on every other row (the identity rows).  A new source term
is one kernel with this signature and one entry here; :data:`SOURCE_SCHEMA` (the scene key that
chooses it) lists the entries' names.
"""

import numba
from numba import prange

from solver.kinds import DUMMY
from solver.operators import NON_DUMMY, number_density_rate_at


@numba.njit(parallel=True, cache=True)
def mps_source(number_density, unknown, n0, density, dt, relaxation, out):
    """Right-hand side of eq. (6): ``relaxation * rho / dt^2 * (n* - n0) / n0`` on the unknowns.

    Written for ``-laplacian(P)``, so the sign of eq. (6) flips.  The relaxation coefficient
    (default 0.2, Koshizuka-lab sample code) damps the response to number-density errors.
    """
    c = relaxation * density / (dt * dt * n0)
    for i in prange(number_density.shape[0]):
        out[i] = c * (number_density[i] - n0) if unknown[i] else 0.0


@numba.njit(parallel=True, cache=True)
def mixed_source(
    position,
    velocity,
    kind,
    unknown,
    start,
    index,
    rate_radius,
    rate_n0,
    number_density,
    n0,
    density,
    dt,
    gamma,
    out,
):
    """The mixed source of the stabilised method: a number-density rate and a small deviation.

    ``rhs_i = (rho / (n0_r dt)) Dn_i/Dt + gamma (rho / dt^2) (n*_i - n0) / n0`` on the unknowns
    (for ``-laplacian(P)``; 0 elsewhere).  The first term is the higher-order source (HS) of
    Khayyer & Gotoh (2009, Coast. Eng. 56, 419-440), ``Dn/Dt`` of
    :func:`solver.operators.number_density_rate_at` over the non-dummy neighbours of the
    predicted state ``(r*, u*)``, with the kernel radius ``rate_radius`` and its lattice
    ``rate_n0``; in the continuum limit it is ``-(rho / dt) div u*``, the velocity-divergence
    source.  The second is eq. (6)'s number-density deviation with a small coefficient
    ``gamma``, the mixing of Tanaka & Masunaga (2010, J. Comput. Phys. 229, 4279-4290) that
    keeps the density from drifting (``n*`` and ``n0`` of eq. 5).
    """
    re2 = rate_radius * rate_radius
    for i in prange(position.shape[0]):
        if not unknown[i] or kind[i] == DUMMY:
            out[i] = 0.0
            continue
        dndt = number_density_rate_at(
            i, position, velocity, kind, NON_DUMMY, start, index, rate_radius, re2
        )
        out[i] = _mixed_source_at(dndt, number_density[i], rate_n0, n0, density, dt, gamma)


@numba.njit(inline="always")
def _mixed_source_at(dndt, number_density, rate_n0, n0, density, dt, gamma):
    """:func:`mixed_source` of one unknown from its rate ``Dn/Dt`` and number density."""
    return density / (rate_n0 * dt) * dndt + gamma * density / (dt * dt * n0) * (
        number_density - n0
    )


@numba.njit(parallel=True, cache=True)
def mixed_source_from_rate(
    rate, kind, unknown, rate_n0, number_density, n0, density, dt, gamma, out
):
    """:func:`mixed_source` from the rates ``Dn_i/Dt`` that the Poisson assembly computed in
    its pass over the same pairs (:func:`solver.pressure.poisson.assemble_poisson` with
    ``velocity`` and ``rate``, the Laplacian's radius)."""
    for i in prange(rate.shape[0]):
        if not unknown[i] or kind[i] == DUMMY:
            out[i] = 0.0
            continue
        out[i] = _mixed_source_at(rate[i], number_density[i], rate_n0, n0, density, dt, gamma)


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
