"""Free-surface detection for the pressure Poisson equation (eq. 6).

A particle whose number density (eq. 5) falls below ``beta n0`` is on the free surface: a
Dirichlet particle with ``P = 0`` that is not an unknown of the system (see
:mod:`solver.pressure.poisson`).
"""

import numba
from numba import prange

from solver.kinds import DUMMY, FLUID, WALL
from solver.operators import number_density_at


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
    neighbour of pressure 0 in the Poisson matrix instead (:func:`space_potential_diagonal`) and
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


@numba.njit(parallel=True, cache=True)
def space_potential_diagonal(position, unknown, start, index, re, n0, coef, diag):
    """The space potential particle's entry of a Poisson row (Tsuruta et al. 2015).

    With eq. (3), a neighbour of weight ``w`` and pressure 0 adds ``coef w`` to the diagonal
    and nothing else.  The virtual particle of row ``i`` carries the weight its neighbourhood
    misses, ``n0 - n_i`` with ``n_i`` the number density of the Laplacian kernel (every neighbour
    within ``re``, dummies included, so that walls count as full), so ``diag[i] += coef
    max(n0 - n_i, 0)``: the missing part of the support is read as fluid at ``P = 0``.  The
    entry vanishes in a full neighbourhood and grows continuously as it empties.
    """
    re2 = re * re
    for i in prange(position.shape[0]):
        if not unknown[i]:
            continue
        s = number_density_at(i, position, start, index, re, re2)
        if s < n0:
            diag[i] += coef * (n0 - s)
