"""The pressure Poisson equation (eq. 6; eq. 10 of the sub-flow field): one module per concern.

- :mod:`.surface`: free-surface detection (Dirichlet particles, ``n_i < beta n0``, eq. 5), or the
  space potential particles of Tsuruta et al. (2015) that replace it;
- :mod:`.poisson`: assembly of ``-laplacian(P) + shift P`` (eq. 3) in the project's row format
  and pinning of isolated groups of unknowns;
- :mod:`.sources`: the source terms of eq. (6) (registry :data:`SOURCES`, today the paper's
  number-density deviation :func:`mps_source`), and the mixed source of the stabilised method
  (:func:`mixed_source`);
- :mod:`.linsolve`: the linear solvers behind one interface (registry :data:`SOLVERS`,
  :func:`make_solver`).

The names used outside the package are re-exported here, so ``from solver import pressure`` and
``pressure.assemble_poisson(...)`` work as they did when this was one module.
"""

from solver.pressure.linsolve import (
    SOLVER_SCHEMA,
    SOLVERS,
    AmgCG,
    DeflatedCG,
    DirectLU,
    JacobiCG,
    LinearSolver,
    ScipyMatrixSolver,
    SymmetricGaussSeidelCG,
    aggregate,
    compact_csr,
    make_solver,
    pcg_deflated,
    pcg_jacobi,
    pcg_sgs,
)
from solver.pressure.poisson import (
    assemble_poisson,
    pin_isolated_groups,
)
from solver.pressure.sources import (
    SOURCE_SCHEMA,
    SOURCES,
    mixed_source,
    mixed_source_from_rate,
    mps_source,
    source_term,
)
from solver.pressure.surface import (
    free_surface,
    space_potential_unknowns,
)

__all__ = [
    "SOLVERS",
    "SOLVER_SCHEMA",
    "SOURCES",
    "SOURCE_SCHEMA",
    "AmgCG",
    "DeflatedCG",
    "DirectLU",
    "JacobiCG",
    "LinearSolver",
    "ScipyMatrixSolver",
    "SymmetricGaussSeidelCG",
    "aggregate",
    "assemble_poisson",
    "compact_csr",
    "free_surface",
    "make_solver",
    "mixed_source",
    "mixed_source_from_rate",
    "mps_source",
    "pcg_deflated",
    "pcg_jacobi",
    "pcg_sgs",
    "pin_isolated_groups",
    "source_term",
    "space_potential_unknowns",
]
