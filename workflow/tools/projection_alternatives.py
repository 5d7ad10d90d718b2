"""Alternatives to the consistent projection's ``D = -G^T`` (issue 39, docs/subflow.md, "Which
operator property fails"), measured on one arrangement of a scene; scipy, not a solver.

    python workflow/tools/projection_alternatives.py [SCENE] [l0] [T]   # dambreak 0.008 0.08

The scene runs for T seconds with the consistent projection (upwind convection, none of our
additions; ``consistent_run`` of consistent_projection.py).  On the arrangement of its last
projection, with the wall pressure from the fluid's
(:func:`solver.projection.wall_extrapolation`) and ``P = 0`` on the Dirichlet particles, the
particles' own velocity ``u`` (the MPS flow) is projected once (``dt`` 1e-4 s) with:

- ``G^T G``: the consistent projection of the solver, ``G`` the corrected gradient of eq. (11);
- ``D G``: the corrected divergence of eq. (9) (walls at rest) times the same ``G``: exact
  (``D u = 0``) but not adjoint, so its matrix is not symmetric (direct solve);
- ``G' ^T G'`` with ``G'`` the corrected gradient changed as little as possible (least squares
  over its entries) so that its rows stay exact for linear pressures while its columns satisfy
  a discrete divergence theorem, after the conservative meshfree operators of Chiu, Wang, Hu &
  Jameson (2012, SIAM J. Sci. Comput. 34, A2896): columns summing to zero on the interior
  unknowns (farther than 2 re from a wall or a Dirichlet particle), on every fluid unknown, or
  exact for linear velocities (``-G'^T (x, 0) = 1`` and so on) on every fluid unknown.  Wall and
  Dirichlet columns carry the boundary terms and are left free.

For each it prints the rms of ``-G^T`` of a uniform 1 m/s flow over the fluid unknowns (0 for a
divergence consistent for constants), how much the projection changes ``u`` (rms of the change
over rms of ``u``, over all fluid particles and over those farther than 2 re from walls and
the surface) and the range of ``P``.  A change of ``u`` is not all operator error: the MPS
velocity has a non-solenoidal noise of its own (in still water one projection changes it by
0.6 of its rms).
"""

import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from consistent_projection import consistent_run  # the tool beside this one
from scipy.spatial import cKDTree

from solver import projection
from solver.kinds import FLUID, WALL

DT = 1e-4  # s: the projection's dt (the change of u does not depend on it)


def gradient_rows(position, kind, start, index, lattice):
    """The corrected gradient of eq. (11) at every fluid particle over the non-dummy
    neighbours (:func:`solver.projection.raw_gradient_rows`), ``{i: (columns, coefficients
    (m x 2))}``, the particle itself last."""
    n = kind.size
    ptr = np.zeros(n + 1, np.int64)
    entries = projection.raw_row_room(start, ptr)
    length, col = np.zeros(n, np.int64), np.zeros(entries, np.int64)
    gx, gy = np.zeros(entries), np.zeros(entries)
    projection.raw_gradient_rows(
        position, kind, start, index, lattice.re_gradient, lattice.n0_gradient, True, True, ptr,
        length, col, gx, gy,
    )  # fmt: skip
    rows = {}
    for i in np.flatnonzero(kind == FLUID):
        row = slice(ptr[i], ptr[i] + length[i])
        rows[i] = (col[row].copy(), np.column_stack([gx[row], gy[row]]))
    return rows


def as_matrices(rows, n):
    """``(G_x, G_y)``, each n x n (rows of the fluid particles)."""
    r = np.concatenate([np.full(cols.size, i) for i, (cols, _) in rows.items()])
    c = np.concatenate([cols for cols, _ in rows.values()])
    v = np.vstack([coef for _, coef in rows.values()])
    return (sp.csr_matrix((v[:, k], (r, c)), shape=(n, n)) for k in (0, 1))


def conservative(rows, position, columns, linear):
    """The rows changed least (sum of squared changes) so that each stays exact for linear
    pressures (the change is orthogonal to (1, x_j - x_i, y_j - y_i) over the row) and each
    column ``k`` in ``columns`` has ``sum_i G_ik = 0`` or, with ``linear``, also
    ``-sum_i G_ik (x_i - x_k, y_i - y_k) = (1, 0)`` for the x component and ``(0, 1)`` for y:
    ``-G^T`` exact for constant (and linear) velocities there.  One multiplier per condition:
    ``change_i = (I - P_i) (Psi_i mu)``, with ``P_i`` the row's projector onto linear functions,
    and ``mu`` from the sparse system of the column conditions."""
    where = -np.ones(position.shape[0], np.int64)
    where[columns] = np.arange(columns.size)
    size = 3 if linear else 1
    parts, blocks = {}, ([], [], [])
    for i, (cols, _) in rows.items():
        offset = position[cols] - position[i]
        phi = np.column_stack([np.ones(cols.size), offset])
        residual = np.eye(cols.size) - phi @ np.linalg.pinv(phi.T @ phi) @ phi.T
        psi = np.column_stack([np.ones(cols.size), -offset])[:, :size]  # (1, x_i - x_k, ...)
        keep = np.flatnonzero(where[cols] >= 0)
        parts[i] = (residual, psi, keep)
        for a in range(size):
            for b in range(size):
                block = psi[keep, a, None] * residual[np.ix_(keep, keep)] * psi[None, keep, b]
                slot = size * where[cols[keep]]
                left, right = np.meshgrid(slot + a, slot + b, indexing="ij")
                for store, values in zip(blocks, (left, right, block), strict=True):
                    store.append(values.ravel())
    system = sp.csc_matrix(
        (np.concatenate(blocks[2]), (np.concatenate(blocks[0]), np.concatenate(blocks[1]))),
        shape=(size * columns.size,) * 2,
    )
    changed = {i: (cols, coef.copy()) for i, (cols, coef) in rows.items()}
    for component in (0, 1):
        sums = np.zeros((columns.size, size))
        for i, (cols, coef) in rows.items():
            _, psi, keep = parts[i]
            np.add.at(sums, where[cols[keep]], psi[keep] * coef[keep, component, None])
        target = np.zeros((columns.size, size))
        if linear:
            target[:, 1 + component] = -1.0
        mu = spl.spsolve(system, (target - sums).ravel()).reshape(-1, size)
        for i, (cols, coef) in changed.items():
            residual, psi, keep = parts[i]
            lifted = np.zeros(cols.size)
            lifted[keep] = np.sum(psi[keep] * mu[where[cols[keep]]], axis=1)
            coef[:, component] += residual @ lifted
    return changed


def effective(gx, gy, sim, position, unknown, start, index, re):
    """``G`` on the fluid unknowns with the wall pressure from the fluid's: ``(F, k)`` with
    ``F`` (2 n_fluid x n_unknown) and the known part ``k``."""
    kind, n = sim.kind, sim.kind.size
    total, offset, weight = np.zeros(n), np.zeros(n), np.zeros(index.size)
    projection.wall_extrapolation(
        position, kind, start, index, re, sim.method.body_force, sim.density, total, offset,
        weight,
    )  # fmt: skip
    rows = np.repeat(np.arange(n), np.diff(start))
    extrapolate = sp.csr_matrix((weight, (rows, index)), shape=(n, n))
    walls = sp.diags((kind == WALL).astype(float))
    columns = np.flatnonzero(unknown)
    pick = sp.csr_matrix((np.ones(columns.size), (columns, np.arange(columns.size))),
                         shape=(n, columns.size))  # fmt: skip
    fluid = kind == FLUID
    blocks = [((g + g @ walls @ extrapolate) @ pick)[fluid] for g in (gx, gy)]
    known = np.concatenate([(g @ walls @ offset)[fluid] for g in (gx, gy)])
    return sp.vstack(blocks).tocsr(), known


def report(label, matrix, rhs, gradient, known, u_star, rho, inner, interior_rows):
    """Solve, project, print."""
    pressure = spl.spsolve(matrix.tocsc(), rhs)
    u = u_star - DT / rho * (gradient @ pressure + known)
    change = np.hypot(*(u - u_star).reshape(2, -1))
    size = np.sqrt(np.mean(np.sum(u_star.reshape(2, -1) ** 2, axis=0)))
    whole = np.sqrt(np.mean(change**2)) / size
    away = np.sqrt(np.mean(change[interior_rows] ** 2)) / size
    print(f"  {label}: -G^T of a uniform flow {inner}; the projection changes u by {whole:.3f} "
          f"of its rms ({away:.3f} away from walls and surface); P {pressure.min():.3g} .. "
          f"{pressure.max():.3g} Pa")  # fmt: skip


def main(name="dambreak", l0=0.008, after=0.08):
    sim = consistent_run(name, l0, after)
    method, lat, kind = sim.method, sim.lattice, sim.kind
    position, re, rho, n = method.position_start, lat.re_gradient, sim.density, kind.size
    start, index = sim.neighbours(re)
    unknown = method.consistent.unknown
    fluid = kind == FLUID
    edge = cKDTree(position[(kind == WALL) | (fluid & ~unknown)]).query(position)[0]
    interior = fluid & unknown & (edge > 2 * re)
    u_star = np.concatenate([sim.velocity[fluid, 0], sim.velocity[fluid, 1]])
    rows = gradient_rows(position, kind, start, index, lat)
    print(f"{name}, l0 = {l0} m, t = {after} s: {fluid.sum()} fluid, {unknown.sum()} unknowns, "
          f"{interior.sum()} of them farther than 2 re from walls and the surface")  # fmt: skip
    uniform = np.where(fluid, 1.0, 0.0)
    variants = [("G^T G (the solver's)", rows)]
    for label, columns, linear in (
        ("G' conservative on the interior columns", interior, False),
        ("G' conservative on every fluid unknown", unknown, False),
        ("G' linear-exact columns on every fluid unknown", unknown, True),
    ):
        variants.append((label, conservative(rows, position, np.flatnonzero(columns), linear)))
    base = np.vstack([coef for _, coef in rows.values()])
    for label, variant in variants:
        gx, gy = as_matrices(variant, n)
        divergence = -(gx.T @ uniform)[unknown]
        change = np.linalg.norm(np.vstack([c for _, c in variant.values()]) - base)
        inner = f"{np.sqrt(np.mean(divergence**2)):.3g} 1/s rms"
        if variant is not rows:
            inner += f" (entries changed by {change / np.linalg.norm(base):.3f} of their norm)"
        gradient, known = effective(gx, gy, sim, position, unknown, start, index, re)
        rhs = rho / DT * (gradient.T @ (u_star - DT / rho * known))
        report(label, gradient.T @ gradient, rhs, gradient, known, u_star, rho, inner,
               interior[fluid])  # fmt: skip
        if variant is rows:  # the exact, non-adjoint D G with eq. (9) on the same rows
            div_x, div_y = as_matrices(rows, n)  # eq. (9): the gradient's coefficients on u
            div = sp.hstack([div_x[:, fluid], div_y[:, fluid]]).tocsr()[np.flatnonzero(unknown)]
            product = div @ gradient
            asym = spl.norm(product - product.T) / spl.norm(product)
            rhs = rho / DT * (div @ (u_star - DT / rho * known))
            report(f"D G, eq. (9) times G (|A - A^T| / |A| = {asym:.2f})", product, rhs,
                   gradient, known, u_star, rho, "(not adjoint)",
                   interior[fluid])  # fmt: skip


if __name__ == "__main__":
    args = sys.argv[1:]
    main(*(args[:1] + [float(a) for a in args[1:3]]))
