"""Initial particle arrangement: fluid blocks, wall and dummy layers, and the lattice constants.

Fluid particles sit on a square lattice of spacing ``l0``.  The tank interior is the rectangle
``[0, length] x [0, height]``; the wall surface is the boundary of that rectangle and the first
layer of wall particles lies half a spacing outside it, so an undisturbed fluid particle next to a
wall sees the same lattice as one in the bulk.  Along each wall the wall and dummy particles are
spaced evenly between the corners (``tank.wall_fit``): where the length or the height is not a
multiple of ``l0``, the fluid lattice would leave a slot up to ``2 l0`` wide in the wall at the far
corners, through which fluid particles fell out of the tank (docs/walls.md).  Wall layers
closest to the fluid take part in the pressure Poisson equation (eq. 6); the outer dummy layers
only complete the number density (eq. 5).
"""

from dataclasses import dataclass

import numpy as np

from solver.kinds import DUMMY, FLUID, WALL
from solver.schema import boolean, integer, mapping, number


@dataclass(frozen=True)
class Lattice:
    """Constants of the ideal initial lattice (computed, never hard-coded)."""

    l0: float
    re_number_density: float  #: m
    re_gradient: float  #: m
    re_laplacian: float  #: m
    n0_number_density: float  #: eq. (5) on the ideal lattice, radius re_number_density
    n0_gradient: float  #: eq. (5) on the ideal lattice, radius re_gradient
    n0_laplacian: float  #: eq. (5) on the ideal lattice, radius re_laplacian
    lambda_laplacian: float  #: m^2, the lambda of eq. (3)


def kernel_weight(r, re):
    """Kernel of eq. (2): ``w = re/r - 1`` for ``0 < r <= re``, else 0 (numpy, vectorised)."""
    r = np.asarray(r, dtype=float)
    out = np.zeros_like(r)
    inside = (r > 0.0) & (r <= re)
    out[inside] = re / r[inside] - 1.0
    return out


def lattice_constants(l0, re_number_density, re_gradient, re_laplacian, dim=2):
    """n0 (eq. 5) and lambda (eq. 3) of a particle in an ideal square lattice of spacing l0.

    ``lambda = sum_j w(r_ij) r_ij^2 / sum_j w(r_ij)`` (Koshizuka & Oka 1996), the constant
    that makes eq. (3) reproduce the analytical Laplacian.  The radii are given in metres.
    """
    if dim != 2:
        raise ValueError("only 2D lattices are supported")
    reach = int(np.ceil(max(re_number_density, re_gradient, re_laplacian) / l0)) + 1
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    r = l0 * np.hypot(i, j).ravel()
    r = r[r > 0.0]
    w_lap = kernel_weight(r, re_laplacian)
    return Lattice(
        l0=l0,
        re_number_density=re_number_density,
        re_gradient=re_gradient,
        re_laplacian=re_laplacian,
        n0_number_density=float(kernel_weight(r, re_number_density).sum()),
        n0_gradient=float(kernel_weight(r, re_gradient).sum()),
        n0_laplacian=float(w_lap.sum()),
        lambda_laplacian=float((w_lap * r**2).sum() / w_lap.sum()),
    )


def higher_order_laplacian_coefficient(l0, re, n0, dim=2, normalised=True):
    """``coef = C (5 - d) re / n0`` of the higher-order Laplacian (HL) of Khayyer & Gotoh (2010,
    Appl. Ocean Res. 32:124-131), ``lap phi_i = coef sum_j (phi_j - phi_i) / r_ij^3``
    (``higher_order`` of :func:`solver.operators.poisson_row_at`); ``re`` and ``n0`` those of the
    Laplacian's radius, as eq. (3) uses them.

    As written (``C = 1``) HL is not exact for a quadratic on the MPS lattice: for ``phi = x^2 +
    y^2`` (``lap phi = 2d = 4``) the sum is ``3 re sum_j (1/r_j) / n0``, which in the continuum
    limit is ``3 re (2 pi re) / (pi re^2) = 6`` (sum of 1/r against ``n0 = sum(re/r - 1)``), and
    on the square lattice 8.50, 7.43, 6.71 for re = 2.1, 3.1, 4 l0.  ``normalised`` (the default)
    takes ``C = 2d n0 / ((5 - d) re sum_j 1/r_j)`` over the ideal lattice (0 < r < re, the support
    of the matrix row), which makes it exact for a quadratic there, as lambda makes eq. (3):
    C = 0.470, 0.539, 0.596 for re = 2.1, 3.1, 4 l0 (2/3 in the continuum limit).
    """
    if dim != 2:
        raise ValueError("only 2D lattices are supported")
    reach = int(np.ceil(re / l0)) + 1
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    r = l0 * np.hypot(i, j).ravel()
    r = r[(r > 0.0) & (r < re)]
    c = 2.0 * dim * n0 / ((5 - dim) * re * float((1.0 / r).sum())) if normalised else 1.0
    return c * (5 - dim) * re / n0


def wall_spacing(extent, l0):
    """Spacing of the wall particles along a wall of inner length ``extent`` (``tank.wall_fit``).

    ``extent / n`` with ``n = round(extent / l0)`` points between the corners: the wall row then
    meets the layers of both end walls at about ``l0`` (within ``l0 / (2 n)``) instead of leaving
    a gap of ``l0 + (extent mod l0)``.  Exactly ``l0`` where ``extent`` is a multiple of it.
    """
    n = max(int(np.rint(extent / l0)), 1)
    if abs(n * l0 - extent) <= 1e-9 * extent:
        return l0
    return extent / n


def _axis_points(extent, l0, layers, fit=False):
    """Lattice coordinates along one axis: inside points and the layer index (-1 inside).

    Inside points are ``(i + 1/2) s`` below ``extent``, with ``s = l0`` for the fluid lattice and
    ``s = wall_spacing(extent, l0)`` for the wall lattice (``fit``); wall layers ``k = 0, 1, ...``
    lie at ``-(k + 1/2) l0`` and ``extent + (k + 1/2) l0``.
    """
    spacing = wall_spacing(extent, l0) if fit else l0
    n_inside = int(np.floor(extent / spacing + 1e-9))
    inside = (np.arange(n_inside) + 0.5) * spacing
    k = np.arange(layers)
    low = -(k + 0.5) * l0
    high = extent + (k + 0.5) * l0
    coords = np.concatenate([low[::-1], inside, high])
    layer = np.concatenate([k[::-1], np.full(n_inside, -1), k])
    side = np.concatenate([np.full(layers, -1), np.zeros(n_inside, int), np.full(layers, 1)])
    return coords, layer, side


def _grid(tank, l0, layers, fit):
    """Lattice points ``(x, y, layer, side_y)`` of the tank with ``layers`` solid layers around."""
    xs, x_layer, _ = _axis_points(tank.length, l0, layers, fit)
    ys, y_layer, y_side = _axis_points(tank.height, l0, layers, fit)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    lx, ly = np.meshgrid(x_layer, y_layer, indexing="ij")
    _, side_y = np.meshgrid(x_layer, y_side, indexing="ij")
    return gx, gy, np.maximum(lx, ly), side_y


def build_particles(config):
    """Initial positions and kinds of all particles of a resolved scene.

    Returns ``(position (N, 2), kind (N,) int8)``: fluid particles at the lattice points inside any
    fluid block (``x0 < x < x1``, ``y0 < y < y1``), then ``tank.wall_layers`` wall layers and
    ``tank.dummy_layers`` dummy layers around the floor, the side walls and (if ``tank.roof``) the
    roof, corners included.  ``fluid.perturbation > 0`` displaces every fluid particle by a
    uniform random vector of at most that many l0 per coordinate (``fluid.seed``), so that runs
    which differ only in it are independent realizations of a chaotic flow.
    """
    tank = config.tank
    l0 = config.resolution.l0
    layers = tank.wall_layers + tank.dummy_layers
    # the fluid lattice, and the wall lattice (the same unless tank.wall_fit spaces it out)
    fx, fy, f_layer, _ = _grid(tank, l0, 0, fit=False)
    fluid = np.zeros(fx.shape, bool)
    for block in config.fluid.blocks:
        fluid |= (fx > block.x0) & (fx < block.x1) & (fy > block.y0) & (fy < block.y1)
    fluid &= f_layer < 0

    sx, sy, layer, side_y = _grid(tank, l0, layers, fit=tank.wall_fit)
    solid = layer >= 0
    if not tank.roof:
        # open tank: no roof layers, side walls end at the tank height
        solid &= side_y <= 0
    wall = solid & (layer < tank.wall_layers)
    dummy = solid & (layer >= tank.wall_layers)

    position = np.concatenate(
        [np.column_stack([fx[fluid], fy[fluid]])]
        + [np.column_stack([sx[mask], sy[mask]]) for mask in (wall, dummy)]
    )
    n_fluid = int(fluid.sum())
    amplitude = config.fluid.perturbation * l0
    if amplitude > 0.0:
        # fluid particles come first; at most 0.1 l0, so none reaches a wall layer
        rng = np.random.default_rng(config.fluid.seed)
        position[:n_fluid] += rng.uniform(-amplitude, amplitude, (n_fluid, 2))
    kind = np.concatenate(
        [
            np.full(n_fluid, FLUID, np.int8),
            np.full(int(wall.sum()), WALL, np.int8),
            np.full(int(dummy.sum()), DUMMY, np.int8),
        ]
    )
    return np.ascontiguousarray(position), kind


def tank_bounds(config):
    """Outer edge of the wall envelope ``(xmin, xmax, ymin, ymax)``: beyond it a particle has left.

    An open tank has no roof: the upper bound is then the tank height plus its length and height
    (room for a splash to rise and fall back).
    """
    tank = config.tank
    l0 = config.resolution.l0
    margin = (tank.wall_layers + tank.dummy_layers) * l0
    top = tank.height + margin if tank.roof else 2.0 * tank.height + tank.length
    return -margin, tank.length + margin, -margin, top


# -- schema pieces of the scene (solver.scene assembles them) ------------------------------
TANK_SCHEMA = mapping(
    "Rectangular tank, lower-left inner corner at (0, 0).",
    {
        "length": number("Inner length (m).", exclusiveMinimum=0),
        "height": number("Inner height (m).", exclusiveMinimum=0),
        "wall_layers": integer("Wall particle layers.", minimum=1, default=2),
        "dummy_layers": integer("Dummy particle layers behind the wall.", minimum=0, default=2),
        "roof": boolean("Closed tank with a roof wall.", True),
        "wall_fit": boolean(
            "Space the wall and dummy particles evenly along each wall, length / "
            "round(length / l0) apart, so that no wall has a slot at a corner where the "
            "length or the height is not a multiple of l0; false: on the fluid lattice, "
            "whose far corners then have a slot up to 2 l0 wide (docs/walls.md).",
            True,
        ),
    },
    required=["length", "height"],
)

FLUID_SCHEMA = mapping(
    "Initial fluid.",
    {
        "blocks": {
            "type": "array",
            "description": "Rectangular fluid blocks filled with particles.",
            "minItems": 1,
            "items": mapping(
                "Block [x0, x1] x [y0, y1] (m).",
                {key: number(f"{key} (m).") for key in ("x0", "y0", "x1", "y1")},
                required=["x0", "y0", "x1", "y1"],
            ),
        },
        "density": number("Density (kg/m3).", exclusiveMinimum=0, default=1000.0),
        "viscosity": number(
            "Kinematic viscosity (m2/s); default: water.", minimum=0, default=1.0e-6
        ),
        "perturbation": number(
            "Random initial displacement of every fluid particle, uniform in [-a, a] "
            "per coordinate, in l0 (0 = the exact lattice).  Gives independent "
            "realizations of a chaotic run (ensembles); project choice.",
            minimum=0,
            maximum=0.1,
            default=0.0,
        ),
        "seed": integer(
            "Seed of the random generator of fluid.perturbation.", minimum=0, default=0
        ),
    },
    required=["blocks"],
)

RESOLUTION_SCHEMA = mapping(
    "Particle resolution.",
    {"l0": number("Initial particle spacing l0 (m).", exclusiveMinimum=0)},
    required=["l0"],
)
