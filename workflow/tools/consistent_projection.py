"""The sub-flow's projection made consistent, on the resting lattice of the still-water column:
groundwork for issue 39 (docs/subflow.md, "A consistent projection on the resting lattice").

    python workflow/tools/consistent_projection.py [l0 ...] [--after T]   # default 0.02 0.01 (m)
    python workflow/tools/consistent_projection.py --adjoint [l0 ...] [--after T]  # T 0.5 s
    python workflow/tools/consistent_projection.py --flow SCENE [l0 ...] [--after T]  # 0.08 s

``--after T``: on the arrangement the still-water column has after T seconds of the sub-flow
method (the MPS particles jitter), instead of the resting lattice.

The gradient ``G`` is the sub-flow's of eq. (11) as the scene configures it
(:func:`solver.operators.corrected_gradient_at`: the moment-matrix correction, the local
normalisation, ``P_j - P_i``), read off column by column: ``G[:, k]`` is the gradient at every
fluid particle of a pressure that is 1 at node ``k`` and 0 elsewhere, over the non-dummy nodes.
With equal particle masses the divergence adjoint to it is ``D = -G^T``, and ``L = D G`` makes
the projection exact for its own operators: ``P`` minimises ``|u* - dt / rho G P|``, so one
projection leaves ``D u = 0`` to round-off. Dense linear algebra (numpy's SVD and least
squares): a prototype to measure what such a projection needs, not a solver.

On the hydrostatic scene at rest, after one sub-flow step (which sets the Dirichlet set of the
sub-flow, ``unknown_ale``), ``u* = -g dt`` on every fluid particle, and it prints, for these
sets of pressure unknowns:

- ``sub-flow set``: the unknowns of ``unknown_ale`` (wall particles near the surface are
  Dirichlet there, as in the MPS step);
- ``walls free``: every fluid unknown of ``unknown_ale`` and every wall particle;
- ``wall condition``: the fluid unknowns alone, the wall pressure extrapolated from the
  fluid's (:func:`wall_extrapolation`, Adami, Hu & Adams 2012), with ``P = 0`` on the
  Dirichlet particles, and again with ``rho g (h - y)`` there (a diagnosis: it shows what the
  free-surface condition costs);
- ``ghost surface``: the wall condition, every fluid particle an unknown, and ``P = 0`` on a
  ghost node half a spacing outside each Dirichlet particle (:func:`report_ghost_surface`);

``--adjoint``: the solver's sparse consistent projection (:mod:`solver.projection`) on the
still-water column after T seconds (0.5 s unless given), and how good a divergence its
``D = -G^T`` is (:func:`report_adjoint`): ``D`` of a uniform flow (0 exactly for a consistent
divergence) and of ``u = (x, 0)`` (1 exactly) over the interior unknowns, against the sub-flow's
corrected divergence of eq. (9) on the same arrangement.  ``--flow SCENE``: the particles' own
velocity after T seconds (0.08 s unless given) of that scene, seen by both divergences, and
how much one consistent projection changes it (:func:`report_particle_flow`).

Otherwise it prints the wall nodes that no fluid gradient reads (their pressure is free), the
smallest singular values of ``G`` over the other unknowns (the null space of ``L``) and where
their modes live, ``max |u| / (g dt)`` after the projection (and, with the wall condition, how
many particles keep more than 1e-6 and 1e-2 g dt), and the pressure against ``rho g (h - y)``
(``h`` the mean height of the fluid's Dirichlet particles).
"""

import sys

import numpy as np

from solver.kinds import DUMMY, FLUID, WALL
from solver.operators import NON_DUMMY, corrected_gradient_at
from solver.scene import load_scene
from solver.simulation import Simulation
from solver.subflow import asymmetry

DT = 1e-3  # s: the projection's dt (the result is independent of it)


def gradient_matrix(sim, position=None, kind=None, start=None, index=None):
    """``G`` (2 n_fluid x N): rows (x, y) of every fluid particle, a column per particle (zero
    for dummies), and the fluid indices; on the simulation's arrangement and near list, or on
    ``position``/``kind`` with their list ``(start, index)`` (the same particles first)."""
    lat = sim.lattice
    sf = sim.config.subflow
    if position is None:
        position, kind = sim.position, sim.kind
        start, index = sim.neighbours(lat.re_gradient)
    fluid = np.flatnonzero(kind == FLUID)
    matrix = np.zeros((2 * fluid.size, kind.size))
    unit = np.zeros(kind.size)
    for k in np.flatnonzero(kind != DUMMY):
        unit[:] = 0.0
        unit[k] = 1.0
        for row, i in enumerate(fluid):
            matrix[2 * row : 2 * row + 2, k] = corrected_gradient_at(
                i, position, unit, kind, NON_DUMMY, start, index, lat.re_gradient,
                lat.re_gradient**2, lat.n0_gradient, sf.normalisation == "local", False,
                sf.operators == "corrected",
            )  # fmt: skip
    return matrix, fluid


def project(sim, effective, known):
    """The least-squares pressure of ``u* - dt / rho (effective P + known) = u``, ``u* = -g dt``
    on every fluid particle, and ``|u| / (g dt)`` per fluid particle after the projection."""
    rho, g = sim.density, sim.config.gravity
    u_star = np.zeros(effective.shape[0])
    u_star[1::2] = -g * DT
    target = u_star - DT / rho * known
    pressure = np.linalg.lstsq(effective * DT / rho, target, rcond=None)[0]
    residual = target - DT / rho * effective @ pressure
    return pressure, np.hypot(residual[0::2], residual[1::2]) / (g * DT)


def report(sim, matrix, fluid, unknowns, label):
    """Print the measures of the module docstring for the pressure unknowns ``unknowns``."""
    kind, position = sim.kind, sim.position
    rho, g = sim.density, sim.config.gravity
    read = np.abs(matrix[:, unknowns]).sum(axis=0) > 0
    unread = unknowns[~read]
    unknowns = unknowns[read]
    g_u = matrix[:, unknowns]
    _, singular, modes = np.linalg.svd(g_u, full_matrices=False)
    pressure, speed = project(sim, g_u, 0.0)
    dirichlet = fluid[~sim.method.unknown_ale[fluid]]
    h = position[dirichlet, 1].mean()
    hydrostatic = rho * g * (h - position[unknowns, 1])
    is_fluid = kind[unknowns] == FLUID
    bottom = rho * g * (h - position[fluid, 1].min())
    print(f"  {label}: {unknowns.size} unknowns ({np.sum(~is_fluid)} wall)")
    print(f"    left out: {unread.size} wall nodes that no fluid gradient reads")
    small = ", ".join(f"{s:.2g}" for s in singular[-5:][::-1])
    print(f"    singular values of G: largest {singular[0]:.3g}, smallest {small}")
    for k in range(1, 4):
        mode = modes[-k]
        on_walls = np.sum(mode[~is_fluid] ** 2)
        peak = unknowns[np.argmax(np.abs(mode))]
        print(
            f"      mode {k}: {on_walls:.3f} of it on wall nodes, largest at "
            f"({position[peak, 0]:.3f}, {position[peak, 1]:.3f}) m"
        )
    l0 = sim.l0
    checker = (-1.0) ** np.rint(position[unknowns, 0] / l0 + position[unknowns, 1] / l0)
    ratio = np.linalg.norm(g_u @ checker) / np.linalg.norm(checker)
    print(f"    checkerboard (-1)^(i+j) over the unknowns: |G c| / |c| = {ratio:.3g}")
    print(f"    after one projection max |u| / (g dt) = {speed.max():.3g}")
    error = np.abs(pressure - hydrostatic)[is_fluid].max() / bottom
    print(f"    fluid P - rho g (h - y): at most {error:.3g} of the bottom pressure")
    print(
        f"    wall P {pressure[~is_fluid].min():.4g} .. {pressure[~is_fluid].max():.4g} Pa "
        f"(hydrostatic extension {hydrostatic[~is_fluid].min():.4g} .. "
        f"{hydrostatic[~is_fluid].max():.4g})"
    )


def wall_extrapolation(sim, radius):
    """The wall pressure as a linear map of the fluid's, ``P_w = E P_f + b``: the Neumann
    condition of Adami, Hu & Adams 2012 (J. Comput. Phys. 231, 7057-7075, eq. 27) with the
    project's weight ``w(r) = re / r - 1``,
    ``P_w = sum_f w_wf (P_f + rho (g - a_w) . (r_w - r_f)) / sum_f w_wf`` over the fluid
    particles within ``radius`` (the tank at rest: ``a_w = 0``, ``g = (0, -g)``).  Returns
    ``(E, b, walls)``: ``E`` (N x N, nonzero in the wall rows only), ``b`` (N) and the wall
    particles that have fluid neighbours."""
    kind, position = sim.kind, sim.position
    rho, g = sim.density, sim.config.gravity
    start, index = sim.start, sim.index
    extrapolation = np.zeros((kind.size, kind.size))
    offset = np.zeros(kind.size)
    walls = []
    for w in np.flatnonzero(kind == WALL):
        total = 0.0
        for k in range(start[w], start[w + 1]):
            f = index[k]
            r = np.hypot(*(position[f] - position[w]))
            if kind[f] != FLUID or r >= radius:
                continue
            weight = radius / r - 1.0
            extrapolation[w, f] += weight
            offset[w] += weight * rho * (-g) * (position[w, 1] - position[f, 1])
            total += weight
        if total > 0.0:
            extrapolation[w] /= total
            offset[w] /= total
            walls.append(w)
    return extrapolation, offset, np.array(walls, np.int64)


def report_wall_condition(sim, matrix, fluid, radius, surface_values=False):
    """The projection with the fluid unknowns of ``unknown_ale`` only and the wall pressure
    from :func:`wall_extrapolation` within ``radius``: ``G P = (G_f + G_w E) P_f + G_w b``.
    ``surface_values``: the Dirichlet particles hold ``rho g (h - y)`` instead of 0, a
    diagnosis only (it uses the answer): what is left is not the free-surface condition's."""
    kind, position = sim.kind, sim.position
    rho, g = sim.density, sim.config.gravity
    extrapolation, offset, walls = wall_extrapolation(sim, radius)
    unknowns = fluid[sim.method.unknown_ale[fluid]]
    dirichlet = fluid[~sim.method.unknown_ale[fluid]]
    h = position[dirichlet, 1].mean()
    on_walls = matrix[:, walls]
    effective = matrix[:, unknowns] + on_walls @ extrapolation[np.ix_(walls, unknowns)]
    known = np.zeros(kind.size)
    if surface_values:
        known[dirichlet] = rho * g * (h - position[dirichlet, 1])
    wall_known = extrapolation[walls] @ known + offset[walls]
    pressure, speed = project(
        sim, effective, on_walls @ wall_known + matrix[:, dirichlet] @ known[dirichlet]
    )
    singular = np.linalg.svd(effective, compute_uv=False)
    bottom = rho * g * (h - position[fluid, 1].min())
    error = np.abs(pressure - rho * g * (h - position[unknowns, 1])).max() / bottom
    full = known.copy()
    full[unknowns] = pressure
    wall_pressure = extrapolation[walls] @ full + offset[walls]
    wall_error = np.abs(wall_pressure - rho * g * (h - position[walls, 1])).max()
    small = ", ".join(f"{s:.2g}" for s in singular[-3:][::-1])
    surface = "rho g (h - y) on the Dirichlet particles" if surface_values else "P = 0 there"
    reach = radius / sim.l0
    print(f"  wall condition (Adami et al. 2012, fluid within {reach:.1f} l0), {surface}:")
    print(f"    {unknowns.size} unknowns, all fluid; {walls.size} wall particles extrapolated")
    print(f"    singular values of G: largest {singular[0]:.3g}, smallest {small}")
    print(f"    after one projection max |u| / (g dt) = {speed.max():.3g}")
    print(f"    fluid P - rho g (h - y): at most {error:.3g} of the bottom pressure")
    print(f"    wall P - rho g (h - y): at most {wall_error:.3g} Pa")
    dirichlet_rows = ~sim.method.unknown_ale[fluid]
    for threshold in (1e-6, 1e-2):
        over = speed > threshold
        print(
            f"    |u| > {threshold:g} g dt at {over.sum()} fluid particles, "
            f"{np.sum(over & dirichlet_rows)} of them Dirichlet; the deepest at "
            f"{h - position[fluid[over], 1].min():.3f} m "
            "below the surface row"
            if over.any()
            else f"    |u| > {threshold:g} g dt nowhere"
        )


def report_ghost_surface(sim, fluid, radius):
    """The projection with the wall condition and ``P = 0`` on a ghost layer instead of on the
    Dirichlet particles: each Dirichlet particle becomes an unknown and gets a ghost node half
    a spacing outside it, along the outward normal of its neighbourhood (the direction away
    from the weighted mean of its neighbours within ``re_gradient``), where ``P = 0``.  The
    surface of a resting lattice is half a spacing above its top row, so this is exact there."""
    from solver.neighbours import neighbour_lists

    kind, position, l0 = sim.kind, sim.position, sim.l0
    rho, g = sim.density, sim.config.gravity
    lat = sim.lattice
    dirichlet = fluid[~sim.method.unknown_ale[fluid]]
    start, index = sim.neighbours(lat.re_gradient)
    ghosts = np.zeros((dirichlet.size, 2))
    for n, i in enumerate(dirichlet):
        pull = np.zeros(2)
        for k in range(start[i], start[i + 1]):
            j = index[k]
            r = np.hypot(*(position[j] - position[i]))
            if kind[j] != DUMMY and 0.0 < r < lat.re_gradient:
                pull += (lat.re_gradient / r - 1.0) * (position[j] - position[i])
        normal = -pull / np.hypot(*pull)
        ghosts[n] = position[i] + 0.5 * l0 * normal
    ext_position = np.vstack([position, ghosts])
    ext_kind = np.concatenate([kind, np.full(dirichlet.size, WALL, kind.dtype)])
    ext_start, ext_index, _, _ = neighbour_lists(ext_position, ext_kind, sim.list_radius, 0.0)
    matrix, _ = gradient_matrix(sim, ext_position, ext_kind, ext_start, ext_index)
    extrapolation, offset, walls = wall_extrapolation(sim, radius)
    effective = matrix[:, fluid] + matrix[:, walls] @ extrapolation[np.ix_(walls, fluid)]
    pressure, speed = project(sim, effective, matrix[:, walls] @ offset[walls])
    h = ghosts[:, 1].mean()
    bottom = rho * g * (h - position[fluid, 1].min())
    error = np.abs(pressure - rho * g * (h - position[fluid, 1])).max() / bottom
    low, high = ghosts[:, 1].min(), ghosts[:, 1].max()
    print(f"  ghost surface: {dirichlet.size} ghosts with P = 0, half a spacing outside the")
    print(f"    Dirichlet particles, at heights {low:.4f} .. {high:.4f} m")
    print(f"    after one projection max |u| / (g dt) = {speed.max():.3g}")
    print(f"    |u| > 0.01 g dt at {np.sum(speed > 0.01)} of {fluid.size} fluid particles")
    print(f"    fluid P - rho g (h - y): at most {error:.3g} of the bottom pressure")
    print("    (h the ghosts' mean height)")


def consistent_run(name, l0, after):
    """Scene ``name`` at spacing ``l0`` run for ``after`` seconds with the consistent
    projection, upwind convection and none of our additions (issue 39's requirement 2)."""
    scene = load_scene(
        name,
        [f"resolution.l0={l0}", "method=subflow", f"time.end={after}",
         f"time.output_interval={after}", "snapshots=[]", "subflow.projection=consistent",
         "subflow.convection_scheme=upwind", "subflow.sound_speed=0",
         "subflow.surface_velocity=free", "subflow.reset_deviation=1e6"],
    )  # fmt: skip
    sim = Simulation(scene)
    sim.run()
    return sim


def report_adjoint(l0, after):
    """Print how far ``D = -G^T`` of the consistent projection is from a divergence on the
    still-water column's arrangement after ``after`` seconds at spacing ``l0``."""
    from solver import projection
    from solver.operators import divergence_at

    sim = consistent_run("hydrostatic", l0, after)
    method, lat = sim.method, sim.lattice
    solve = method.consistent
    position = method.position_start  # the arrangement of the last projection
    kind = sim.kind
    start, index = sim.neighbours(lat.re_gradient)
    x, y = position.T
    depth = position[kind == FLUID, 1].max() - y
    tank = sim.config.tank.length
    margin = 3.0 * l0
    inner = solve.unknown & (x > margin) & (x < tank - margin) & (y > margin) & (depth > margin)
    fluid = kind == FLUID
    fields = {"uniform (1, 0) m/s": (np.where(fluid, 1.0, 0.0), 0.0),
              "linear (x, 0) 1/s": (np.where(fluid, x, 0.0), 1.0)}  # fmt: skip
    asym = np.array([asymmetry(position, kind, start, index, lat.re_gradient, i)
                     for i in np.flatnonzero(inner)])  # fmt: skip
    print(f"l0 = {l0} m after {after} s: {inner.sum()} interior unknowns, neighbourhood "
          f"asymmetry {asym.mean():.3f} (0 on the lattice)")  # fmt: skip
    for label, (ux, exact) in fields.items():
        velocity = np.column_stack([ux, np.zeros_like(ux)])
        adjoint = np.zeros(kind.size)
        projection.divergence(
            solve.unknown,
            solve.t_ptr,
            solve.t_row,
            solve.t_entry,
            solve.gx,
            solve.gy,
            velocity,
            adjoint,
        )
        d_adjoint = -adjoint[inner]
        d_mps = np.array([divergence_at(
            i, position, velocity, kind, NON_DUMMY, start, index, lat.re_gradient,
            lat.re_gradient**2, lat.n0_gradient, True, True)
            for i in np.flatnonzero(inner)])  # fmt: skip
        error = np.sqrt(np.mean((d_adjoint - exact) ** 2))
        reference = np.sqrt(np.mean((d_mps - exact) ** 2))
        print(
            f"  {label}: exact {exact:g}; -G^T mean {d_adjoint.mean():.3g}, rms error "
            f"{error:.3g} 1/s; eq. (9) corrected rms error {reference:.2g}"
        )


def report_particle_flow(name, l0, after):
    """The particles' own velocity ``u`` of scene ``name`` after ``after`` seconds at spacing
    ``l0`` (the MPS flow, nearly incompressible), seen by the two divergences: the rms over the
    fluid unknowns of ``-G^T u`` and of the corrected eq. (9), and how much one consistent
    projection changes ``u`` (rms of the change over rms of ``u``)."""
    from solver import projection
    from solver.operators import divergence_at

    sim = consistent_run(name, l0, after)
    method, lat = sim.method, sim.lattice
    solve = method.consistent
    position, kind, velocity = method.position_start, sim.kind, sim.velocity.copy()
    start, index = sim.neighbours(lat.re_gradient)
    unknowns = np.flatnonzero(solve.unknown)
    adjoint = np.zeros(kind.size)
    args = (solve.unknown, solve.t_ptr, solve.t_row, solve.t_entry, solve.gx, solve.gy)
    projection.divergence(*args, velocity, adjoint)
    corrected = np.array([divergence_at(
        i, position, velocity, kind, NON_DUMMY, start, index, lat.re_gradient,
        lat.re_gradient**2, lat.n0_gradient, True, True) for i in unknowns])  # fmt: skip
    fluid = kind == FLUID
    projected = np.zeros_like(velocity)
    fresh = projection.ConsistentProjection(kind.size, sim.config.pressure_solver.method)
    fresh.step(
        position, kind, solve.unknown, start, index, lat.re_gradient, lat.n0_gradient, True, True,
        lat.re_gradient, method.body_force, sim.density, 1e-4, 0.0, False, velocity,
        np.zeros(kind.size), 1e-10, 5000, projected,
    )  # fmt: skip
    change = np.sqrt(np.mean(np.sum((projected - velocity)[fluid] ** 2, axis=1)))
    size = np.sqrt(np.mean(np.sum(velocity[fluid] ** 2, axis=1)))
    print(
        f"{name}, l0 = {l0} m, t = {after} s: rms |u| {size:.3g} m/s; rms divergence over "
        f"{unknowns.size} unknowns: -G^T u {np.sqrt(np.mean(adjoint[unknowns] ** 2)):.3g} 1/s, "
        f"eq. (9) corrected {np.sqrt(np.mean(corrected**2)):.3g} 1/s; one consistent "
        f"projection changes u by {change / size:.3f} of its rms"
    )


def main(spacings, after=0.0):
    end = after if after > 0.0 else 0.0001
    for l0 in spacings:
        scene = load_scene(
            "hydrostatic",
            [f"resolution.l0={l0}", "method=subflow", f"time.end={end}",
             f"time.output_interval={end}", "snapshots=[]"],
        )  # fmt: skip
        sim = Simulation(scene)
        sim.run()  # at least one step: the sub-flow's Dirichlet set
        matrix, fluid = gradient_matrix(sim)
        kind = sim.kind
        print(f"l0 = {l0} m: {fluid.size} fluid, {np.sum(kind == WALL)} wall particles")
        subflow_set = np.flatnonzero(sim.method.unknown_ale & (kind != DUMMY))
        report(sim, matrix, fluid, subflow_set, "sub-flow set")
        free_walls = np.flatnonzero((sim.method.unknown_ale & (kind == FLUID)) | (kind == WALL))
        report(sim, matrix, fluid, free_walls, "walls free")
        report_wall_condition(sim, matrix, fluid, sim.lattice.re_gradient)
        report_wall_condition(sim, matrix, fluid, sim.lattice.re_gradient, surface_values=True)
        report_ghost_surface(sim, fluid, sim.lattice.re_gradient)


if __name__ == "__main__":
    args = sys.argv[1:]
    adjoint = "--adjoint" in args
    if adjoint:
        args.remove("--adjoint")
    flow = None
    if "--flow" in args:  # --flow SCENE: the particles' own velocity field of that scene
        k = args.index("--flow")
        flow = args[k + 1]
        del args[k : k + 2]
    after = 0.0
    if "--after" in args:  # the arrangement after this many seconds of the MPS step
        k = args.index("--after")
        after = float(args[k + 1])
        del args[k : k + 2]
    spacings = [float(a) for a in args] or [0.02, 0.01]
    if flow:
        for l0 in spacings:
            report_particle_flow(flow, l0, after or 0.08)
    elif adjoint:
        for l0 in spacings:
            report_adjoint(l0, after or 0.5)
    else:
        main(spacings, after)
