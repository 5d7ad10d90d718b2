"""Measurements: wall-pressure probes, water-level gauges and the dam-break surge front.

Each estimator is one definition, used for every method, so the methods are compared on the same
footing.  Lengths are in metres; ``l0`` is the particle spacing.
"""

import numba
import numpy as np

from solver.kinds import DUMMY, FLUID
from solver.schema import boolean, mapping, named_mapping, number, point


@numba.njit(cache=True)
def probe_pressure(position, kind, pressure, probe_x, probe_y, radius, out):
    """Wall pressure at each probe point: a kernel-weighted average of the particle pressures.

    ``p = sum_j W_j p_j / sum_j W_j`` with ``W_j = (1 - r_j / R)^2`` over the fluid and wall
    particles (those that carry a pressure of the Poisson equation) within ``R = radius`` of the
    probe point.  The probe point lies on the wall surface, so the disc holds fluid particles on
    one side and wall particles on the other: for a linear (hydrostatic) pressure field the average
    is the value at the point.  A dry probe reads 0 (free-surface and dry wall particles carry
    p = 0).  The smooth weight, finite at r = 0, keeps the reading from jumping when a particle
    crosses the probe point.
    """
    for p in range(probe_x.shape[0]):
        num = 0.0
        den = 0.0
        for i in range(position.shape[0]):
            if kind[i] == DUMMY:
                continue
            r = np.hypot(position[i, 0] - probe_x[p], position[i, 1] - probe_y[p])
            if r < radius:
                w = (1.0 - r / radius) ** 2
                num += w * pressure[i]
                den += w
        out[p] = num / den if den > 0.0 else 0.0


def sensor_pressure(
    position, kind, pressure, centre_x, centre_y, along_x, along_y, diameter, points, radius, out
):
    """Face-averaged wall pressure of each sensor: the mean of :func:`probe_pressure` over its face.

    A flush-mounted pressure transducer reads the mean pressure over its sensing face, not the
    pressure at a point (the sensors of SPHERIC benchmark test 10, Souto-Iglesias & Botia-Vera
    2011, "Sloshing in a rolling rectangular tank: impact pressure", are such transducers on the
    tank wall).  In 2D the face of sensor ``s`` is the segment of the wall through its centre
    ``c = (centre_x[s], centre_y[s])`` along the wall's unit tangent ``e = (along_x[s],
    along_y[s])``, of length ``D = diameter[s]``, centred on ``c``.  With ``K = points[s]`` points
    ``q_k = c + (k - (K - 1) / 2) h e``, ``h = D / (K - 1)``, ``k = 0 .. K - 1``, the reading is
    the trapezoid mean

        ``p_face = (1 / (K - 1)) [p(q_0) / 2 + p(q_1) + ... + p(q_{K-2}) + p(q_{K-1}) / 2]``

    of ``1 / D int_face p ds``, where ``p(q)`` is the point estimator :func:`probe_pressure`
    itself, evaluated at the ``q_k`` of every sensor in one call.  The recorder uses ``K =
    max(3, ceil(D / (l0 / 4)) + 1)`` (:func:`face_points`).  For a field linear along the face
    the mean is the point value at ``c`` (the points are symmetric about it); the trapezoid's own
    error on a field with curvature ``p''`` along the face is ``h^2 p'' / 12``.  A dry point
    reads 0, as a dry probe.  Cost: one pass over the particles per face point.
    """
    points = np.asarray(points, np.int64)
    offsets = np.concatenate([np.arange(k) - 0.5 * (k - 1) for k in points])
    sensor = np.repeat(np.arange(points.size), points)
    step = (np.asarray(diameter, float) / (points - 1))[sensor] * offsets
    qx = np.asarray(centre_x, float)[sensor] + step * np.asarray(along_x, float)[sensor]
    qy = np.asarray(centre_y, float)[sensor] + step * np.asarray(along_y, float)[sensor]
    values = np.zeros(qx.size)
    probe_pressure(position, kind, pressure, qx, qy, radius, values)
    first = 0
    for s, k in enumerate(points):
        v = values[first : first + k]
        out[s] = (0.5 * v[0] + v[1:-1].sum() + 0.5 * v[-1]) / (k - 1)
        first += k


def face_points(diameter, l0):
    """Points of the trapezoid mean over a sensor face of ``diameter`` (m) at spacing ``l0``:
    ``K = max(3, ceil(D / (l0 / 4)) + 1)``, so the points are at most l0 / 4 apart (the point
    estimator's kernel, 2.1 l0 wide, varies little over that) and the centre is one of three
    on a face much smaller than l0."""
    return max(3, int(np.ceil(diameter / (0.25 * l0) - 1e-9)) + 1)


#: how far (m) a probe may be from a wall surface and still count as on it
ON_WALL = 1e-9


def probe_walls(x, y, length, height, roof):
    """The tank walls the point ``(x, y)`` (tank frame) lies on, each as ``(name, (ex, ey))``
    with ``e`` the unit tangent along the wall: ``left`` (x = 0) and ``right`` (x = length)
    are vertical, ``floor`` (y = 0) and, with a roof, ``roof`` (y = height) horizontal.  A
    corner lies on two walls; a point inside the tank on none."""
    walls = []
    if abs(x) <= ON_WALL:
        walls.append(("left", (0.0, 1.0)))
    if abs(x - length) <= ON_WALL:
        walls.append(("right", (0.0, 1.0)))
    if abs(y) <= ON_WALL:
        walls.append(("floor", (1.0, 0.0)))
    if roof and abs(y - height) <= ON_WALL:
        walls.append(("roof", (1.0, 0.0)))
    return walls


@numba.njit(cache=True)
def wall_forces(position, kind, pressure, wall_x, height, spacing, radius, out):
    """Horizontal force of the fluid on each end wall per unit breadth (N/m).

    ``F_w = sum_k p_w(y_k) spacing`` over the points ``y_k = (k + 1/2) spacing`` of the wall
    surface ``x = wall_x[w]`` from the floor to ``height``: the midpoint rule of the integral of
    the wall pressure, with ``p_w(y_k)`` the estimator of :func:`probe_pressure` (the weight
    ``(1 - r / R)^2`` over the fluid and wall particles within ``R = radius``), so a force is
    the sum of the probes a user would place along the wall.  One pass over the particles:
    each particle near a wall adds to the points within R of it.  The force acts along the
    outward normal of each wall (-x on the wall at x = 0, +x on the other).
    """
    n = int(np.ceil(height / spacing - 1e-9))
    num = np.zeros((wall_x.shape[0], n))
    den = np.zeros((wall_x.shape[0], n))
    for i in range(position.shape[0]):
        if kind[i] == DUMMY:
            continue
        y = position[i, 1]
        k0 = max(0, int(np.floor((y - radius) / spacing - 0.5)))
        k1 = min(n - 1, int(np.ceil((y + radius) / spacing - 0.5)))
        for w in range(wall_x.shape[0]):
            dx = position[i, 0] - wall_x[w]
            if abs(dx) >= radius:
                continue
            for k in range(k0, k1 + 1):
                r = np.hypot(dx, y - (k + 0.5) * spacing)
                if r < radius:
                    weight = (1.0 - r / radius) ** 2
                    num[w, k] += weight * pressure[i]
                    den[w, k] += weight
    for w in range(wall_x.shape[0]):
        force = 0.0
        for k in range(n):
            if den[w, k] > 0.0:
                force += num[w, k] / den[w, k] * spacing
        out[w] = force


@numba.njit(cache=True)
def fluid_momentum(velocity, kind, mass):
    """Horizontal momentum of the fluid per unit breadth in the tank frame (kg/s)."""
    total = 0.0
    for i in range(velocity.shape[0]):
        if kind[i] == FLUID:
            total += mass * velocity[i, 0]
    return total


@numba.njit(cache=True)
def _connected_extent(values, start_limit, gap):
    """Sorted scan: the largest value reachable from the first one with steps of at most ``gap``.

    Returns -inf when the smallest value is above ``start_limit`` (nothing connected to the wall).
    """
    if values.shape[0] == 0:
        return -np.inf
    v = np.sort(values)
    if v[0] > start_limit:
        return -np.inf
    top = v[0]
    for k in range(1, v.shape[0]):
        if v[k] - top > gap:
            break
        top = v[k]
    return top


@numba.njit(cache=True)
def water_level(position, kind, gauge_x, halfwidth, gap, l0, out):
    """Free-surface height at each gauge, ignoring detached droplets.

    The fluid particles with ``|x - x_gauge| < halfwidth`` are sorted by height and scanned upward
    from the floor; the first vertical gap larger than ``gap`` ends the connected column (whatever
    lies above it is spray or a detached droplet).  The level is the top particle's height plus
    ``l0 / 2`` (particles are centred in their cells).  A dry strip reads 0.
    """
    for g in range(gauge_x.shape[0]):
        m = 0
        for i in range(position.shape[0]):
            if kind[i] == FLUID and abs(position[i, 0] - gauge_x[g]) < halfwidth:
                m += 1
        ys = np.empty(m)
        m = 0
        for i in range(position.shape[0]):
            if kind[i] == FLUID and abs(position[i, 0] - gauge_x[g]) < halfwidth:
                ys[m] = position[i, 1]
                m += 1
        top = _connected_extent(ys, gap, gap)
        out[g] = top + 0.5 * l0 if np.isfinite(top) else 0.0


@numba.njit(cache=True)
def surge_front(position, kind, band, gap, l0):
    """Dam-break surge front: leading edge of the fluid connected to the back wall (x = 0).

    The fluid particles in the floor band ``y < band`` are sorted by ``x`` and scanned from the back
    wall; the first horizontal gap larger than ``gap`` ends the connected fluid (droplets thrown
    ahead of the front do not count).  The front is the last particle's ``x`` plus ``l0 / 2``, the
    quantity Martin & Moyce (1952) measured.
    """
    m = 0
    for i in range(position.shape[0]):
        if kind[i] == FLUID and position[i, 1] < band:
            m += 1
    xs = np.empty(m)
    m = 0
    for i in range(position.shape[0]):
        if kind[i] == FLUID and position[i, 1] < band:
            xs[m] = position[i, 0]
            m += 1
    front = _connected_extent(xs, gap, gap)
    return front + 0.5 * l0 if np.isfinite(front) else 0.0


@numba.njit(cache=True)
def energies(position, velocity, kind, mass, gravity):
    """Kinetic and potential energy of the fluid per unit depth (J/m), tank frame, floor y = 0,
    and the largest fluid speed (m/s; 0 without fluid), from one pass."""
    kinetic = 0.0
    potential = 0.0
    speed2 = 0.0
    for i in range(position.shape[0]):
        if kind[i] == FLUID:
            v2 = velocity[i, 0] ** 2 + velocity[i, 1] ** 2
            kinetic += 0.5 * mass * v2
            potential += mass * gravity * position[i, 1]
            speed2 = max(speed2, v2)
    return kinetic, potential, np.sqrt(speed2)


# -- schema pieces of the scene (solver.scene assembles them) ------------------------------
PROBES_SCHEMA = named_mapping(
    "Pressure probes: name -> point (m).", point("Probe position (m).", "x", "y")
)

GAUGES_SCHEMA = named_mapping(
    "Free-surface elevation gauges: name -> x (m).", point("Gauge position (m).", "x")
)

OUTPUTS_SCHEMA = mapping(
    "Optional outputs.",
    {
        "surge_front": boolean("Record the surge-front position.", False),
        "sensor_faces": named_mapping(
            "Face-averaged sensors: probe name -> diameter of the sensor face (m).  For each "
            "listed probe the run records sensor_pressure, the mean of the probe's wall "
            "pressure over the segment of the wall of that length centred on the probe "
            "(solver.probes.sensor_pressure: what a flush-mounted transducer of that diameter "
            "reads).  The probe must lie on a tank wall (an end wall: a vertical face; the "
            "floor or the roof: a horizontal one) with the whole face on it.",
            number("Diameter of the sensor face (m).", exclusiveMinimum=0),
        ),
        "wall_forces": boolean(
            "Record the horizontal force of the fluid on the two end walls (the "
            "method's wall pressure integrated over each wall, per unit breadth), the "
            "fluid's momentum and, for a moving tank, its acceleration: the wall "
            "force balance of solver.analysis.forces.",
            False,
        ),
    },
    default={},
)

DIAGNOSTICS_SCHEMA = mapping(
    "Post-processing parameters.",
    {
        "probe_radius": number(
            "Pressure probe averaging radius (in l0); project default.",
            exclusiveMinimum=0,
            default=2.1,
        ),
        "gauge_halfwidth": number(
            "Half-width of the gauge column (in l0); project default.",
            exclusiveMinimum=0,
            default=1.0,
        ),
        "gap": number(
            "A gap larger than this (in l0) separates a detached droplet from the "
            "connected fluid; project default.",
            exclusiveMinimum=0,
            default=2.0,
        ),
    },
    default={},
)
