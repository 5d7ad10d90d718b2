"""Linear solvers of the pressure Poisson equation (eq. 6, and eq. 10 of the sub-flow field).

One solver per module, each a :class:`~solver.pressure.linsolve.base.LinearSolver` registered in
:data:`SOLVERS` under its ``name`` (the scene key ``pressure_solver.method``, schema piece
:data:`SOLVER_SCHEMA`); :func:`make_solver` builds one by name.

- :mod:`.base`: the interface and the kernels every solver uses (residual, start);
- :mod:`.cg`: the CG passes and the Jacobi / symmetric Gauss-Seidel PCG loop;
- :mod:`.jacobi_cg`, :mod:`.sgs_cg`: PCG with either preconditioner;
- :mod:`.deflated_cg` with :mod:`.coarse_space`: Jacobi-PCG deflated by aggregates;
- :mod:`.scipy_matrix`: the scipy copy of the system for :mod:`.amg_cg` and :mod:`.direct_lu`.

Solvers (``pressure_solver.method``, :data:`SOLVERS`), chosen by measurement: ``deflated_cg``
(default) deflates Jacobi-PCG by an aggregation coarse space built from the matrix at every
set-up: at l0 = 2 mm the dam break needs 16 iterations per step instead of about 170 at
tolerance 1e-8, and the set-up costs about as much as five matrix products.  ``jacobi_cg`` is
plain Jacobi-PCG; ``sgs_cg`` (symmetric Gauss-Seidel preconditioner), ``amg_cg`` (pyamg
smoothed aggregation) and ``direct`` (SuperLU) are the alternatives ``python -m solver bench
--solvers`` measures against them (at a 2.5 mm dam-break impact, per step: deflated 19.7 ms,
Jacobi 46.8, AMG 110, SGS 122, direct 356).  The CG solvers warm-start from the previous
pressure; all keep identity rows identity, serve any number of right-hand sides per set-up and
report the true relative residual ``||b - A x|| / ||b||`` recomputed from the caller's matrix.

A new solver is one module with a :class:`LinearSolver` subclass and one entry in
:data:`SOLVERS` (and in the ``method`` enum of :data:`SOLVER_SCHEMA`).
"""

from solver.pressure.linsolve.amg_cg import AmgCG
from solver.pressure.linsolve.base import LinearSolver
from solver.pressure.linsolve.coarse_space import aggregate
from solver.pressure.linsolve.deflated_cg import DeflatedCG, pcg_deflated
from solver.pressure.linsolve.direct_lu import DirectLU
from solver.pressure.linsolve.jacobi_cg import JacobiCG, pcg_jacobi
from solver.pressure.linsolve.scipy_matrix import ScipyMatrixSolver, compact_csr
from solver.pressure.linsolve.sgs_cg import SymmetricGaussSeidelCG, pcg_sgs

__all__ = [
    "SOLVERS",
    "SOLVER_SCHEMA",
    "AmgCG",
    "DeflatedCG",
    "DirectLU",
    "JacobiCG",
    "LinearSolver",
    "ScipyMatrixSolver",
    "SymmetricGaussSeidelCG",
    "aggregate",
    "compact_csr",
    "make_solver",
    "pcg_deflated",
    "pcg_jacobi",
    "pcg_sgs",
]

#: the pressure solvers by name, in the order ``python -m solver bench --solvers`` runs them
SOLVERS = {
    solver.name: solver
    for solver in (JacobiCG, DeflatedCG, SymmetricGaussSeidelCG, AmgCG, DirectLU)
}

#: JSON-Schema properties of the scene's ``pressure_solver`` mapping (the choice of solver,
#: tolerance and default by measurement: docs/performance.md)
SOLVER_SCHEMA = {
    "method": {
        "type": "string",
        "enum": ["deflated_cg", "jacobi_cg", "sgs_cg", "amg_cg", "direct"],
        "description": (
            "Linear solver (solver.pressure.linsolve): deflated_cg, Jacobi-PCG deflated by an "
            "aggregation coarse space (Saad, Yeung, Erhel & Guyomarc'h 2000); jacobi_cg, "
            "Jacobi-preconditioned CG; sgs_cg, CG with a symmetric Gauss-Seidel "
            "preconditioner; amg_cg, CG with a pyamg smoothed-aggregation V-cycle; direct, "
            "SuperLU. Chosen by measurement (python -m solver bench --solvers, "
            "docs/performance.md)."
        ),
        "default": "deflated_cg",
    },
    "tolerance": {
        "type": "number",
        "description": (
            "Relative residual tolerance; its effect on P1 measured with python -m solver "
            "bench --solvers (docs/performance.md)."
        ),
        "exclusiveMinimum": 0,
        "exclusiveMaximum": 1,
        "default": 1.0e-8,
    },
    "max_iterations": {
        "type": "integer",
        "description": "Iteration limit; project default.",
        "minimum": 1,
        "default": 5000,
    },
}


def make_solver(name, n):
    """The pressure solver called ``name`` for systems of ``n`` rows.

    An unknown name raises a one-line ``ValueError`` that names the allowed ones.
    """
    try:
        solver = SOLVERS[name]
    except KeyError:
        allowed = ", ".join(SOLVERS)
        raise ValueError(f"unknown pressure solver {name!r}: one of {allowed}") from None
    return solver(n)
