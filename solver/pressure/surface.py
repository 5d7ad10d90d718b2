"""Free-surface detection for the pressure Poisson equation (eq. 6).

A particle whose number density (eq. 5) falls below ``beta n0`` is on the free surface: a
Dirichlet particle with ``P = 0`` that is not an unknown of the system (see
:mod:`solver.pressure.poisson`).
"""

import numba
from numba import prange

from solver.kinds import DUMMY, FLUID, WALL


@numba.njit(parallel=True, cache=True)
def free_surface(kind, number_density, n0, beta, out_unknown):
    """Free-surface detection: Dirichlet where ``n_i < beta n0`` (Koshizuka & Oka 1996).

    ``out_unknown[i]`` is True for fluid and wall particles in the bulk (unknowns of the system).
    Returns the number of free-surface (Dirichlet) particles among fluid and wall particles.
    """
    count = 0
    for i in prange(kind.shape[0]):
        if kind[i] == DUMMY:
            out_unknown[i] = False
        elif number_density[i] < beta * n0:
            out_unknown[i] = False
            count += 1
        else:
            out_unknown[i] = True
    return count


@numba.njit(parallel=True, cache=True)
def space_potential_unknowns(kind, number_density, n0, beta, out_unknown):
    """Free surface by space potential particles (SPP; Tsuruta, Khayyer & Gotoh 2015, Int. J.
    Comput. Fluid Dyn. 29, 100-119): every fluid and wall particle is an unknown.

    No threshold decides the free surface: a particle with a short neighbourhood gets a virtual
    neighbour of pressure 0 in the Poisson matrix instead (``missing_n0`` of
    :func:`solver.operators.poisson_row_at`) and
    in the gradient (:func:`solver.operators.space_potential_gradient_at`), so its pressure goes
    to 0 smoothly as its neighbours go.  Returns the number of fluid and wall particles that the
    threshold of :func:`free_surface` would call free-surface (a diagnostic only).
    """
    count = 0
    for i in prange(kind.shape[0]):
        if kind[i] == FLUID or kind[i] == WALL:
            out_unknown[i] = True
            if number_density[i] < beta * n0:
                count += 1
        else:
            out_unknown[i] = False
    return count
