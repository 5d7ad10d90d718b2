"""Cost model of a run: particles, time steps, memory and work, estimated before anything is built.

Everything here is analytic (no particle array is built, so an absurd spacing is refused in
microseconds instead of exhausting the machine), and it is the one place that estimates a run:
the solver's memory guard and time-step cap use it, and the workflow sizes and orders its jobs
with it (``workflow/rules/common.smk``).

- particles: the lattice points of the fluid blocks plus the wall and dummy layers around the
  tank, roof included (an upper bound of :func:`solver.geometry.build_particles`, exact for a
  closed tank whose sides and fluid blocks are multiples of ``l0``);
- time steps: at most ``dt_max`` each (``cfl l0 / sqrt(2 g H)`` unless the scene sets it), so
  about ``time.end / dt_max`` steps (the Courant and viscous limits only shorten a step where the
  flow is fast, and ``dt_max`` is what a run takes most of the time);
- memory per particle: the neighbour list within ``re_max + skin`` (about 64 candidates at the
  default radii, index + matrix column + matrix value), the state and scratch arrays and the
  pressure solver's work space.  Measured with ``tracemalloc`` over a 0.02 s dam break at
  l0 = 2 mm (14,658 particles): 1.59 kB per particle for ``original``, 1.67 kB for ``subflow``
  (the two pressure solves share one matrix and one solver); the guard uses 2 kB and 2.5 kB
  (each method's ``bytes_per_particle``, :mod:`solver.methods`), scaled by the neighbour-list
  size for other radii; the sub-flow's consistent projection adds its own rows
  (:data:`solver.projection.BYTES_PER_PARTICLE`);
- the recorder: output samples x (probes + gauges + diagnostics) and the snapshots
  (fluid particles x 6 fields), 8 bytes each;
- work: particles x steps, weighted by the method's relative cost per particle-step
  (the method's ``relative_step_cost``: the sub-flow solves two pressure equations a step,
  about twice the original's work).

The default memory limit is what the machine has available (``MemAvailable`` of
``/proc/meminfo``).
"""

import math

import numpy as np

from solver.methods import method_class
from solver.schema import ConfigError, mapping, number

#: candidates in the neighbour list at the default radii (4.0 + 0.5) l0
DEFAULT_CANDIDATES = math.pi * 4.5**2
#: fixed share: interpreter, numba, compiled kernels (RSS of a small run: about 270 MB)
BASE_BYTES = 300 * 2**20


class MemoryLimitError(ConfigError):
    """The scene would need more memory than the limit allows."""


def available_bytes():
    """``MemAvailable`` from ``/proc/meminfo`` in bytes, or None where it cannot be read."""
    try:
        with open("/proc/meminfo") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def particle_count(scene):
    """``(all, fluid)``: upper bound of the number of particles of a resolved scene (fluid +
    wall + dummy) and of its fluid particles."""
    tank = scene["tank"]
    l0 = scene["resolution"]["l0"]
    layers = tank["wall_layers"] + tank["dummy_layers"]
    nx = math.ceil(tank["length"] / l0)
    ny = math.ceil(tank["height"] / l0)
    solid = (nx + 2 * layers) * (ny + 2 * layers) - nx * ny
    fluid = 0
    for block in scene["fluid"]["blocks"]:
        fluid += math.ceil((block["x1"] - block["x0"]) / l0) * math.ceil(
            (block["y1"] - block["y0"]) / l0
        )
    return fluid + solid, fluid


def reference_speed(scene):
    """``sqrt(2 g H)`` with H the highest fluid surface: the free-fall speed scale of the scene."""
    height = max(block["y1"] for block in scene["fluid"]["blocks"])
    return float(np.sqrt(2.0 * max(scene["gravity"], 1e-12) * height))


def time_step_limits(scene):
    """``(dt_max, dt_min)`` of a scene; automatic values derive from the reference speed.

    Automatic ``dt_max = cfl * l0 / sqrt(2 g H)``: the Courant step of a particle at the free-fall
    speed of the fluid column.  Automatic ``dt_min = dt_max / 10``.
    """
    t = scene["time"]
    l0 = scene["resolution"]["l0"]
    dt_max = t["dt_max"]
    if dt_max is None:
        dt_max = t["cfl"] * l0 / reference_speed(scene)
    dt_min = t["dt_min"] if t["dt_min"] is not None else dt_max / 10.0
    return float(dt_max), float(min(dt_min, dt_max))


def estimated_steps(scene):
    """About how many time steps a run of ``scene`` takes: ``time.end / dt_max`` (a float)."""
    return scene["time"]["end"] / time_step_limits(scene)[0]


def estimated_work(scene):
    """Particle-steps of a run, in original-method units: particles x steps x the method's
    ``relative_step_cost`` (:mod:`solver.methods`)."""
    particles, _ = particle_count(scene)
    factor = method_class(scene["method"]).relative_step_cost
    return factor * particles * estimated_steps(scene)


def estimate_bytes(scene):
    """Estimated peak memory of a run of ``scene`` in bytes (see the module docstring)."""
    particles, fluid = particle_count(scene)
    m = scene["mps"]
    reach = max(m["re_number_density"], m["re_gradient"], m["re_laplacian"]) + m["neighbour_skin"]
    per_particle = (
        method_class(scene["method"]).bytes_per_particle * (math.pi * reach**2) / DEFAULT_CANDIDATES
    )
    if scene["method"] == "subflow" and scene["subflow"]["projection"] == "consistent":
        from solver import projection

        conservative = scene["subflow"]["projection_gradient"] == "conservative"
        per_particle += (
            projection.CONSERVATIVE_BYTES_PER_PARTICLE if conservative
            else projection.BYTES_PER_PARTICLE
        )  # fmt: skip
    t = scene["time"]
    samples = math.floor(t["end"] / t["output_interval"] + 1e-9) + 1
    series = samples * (len(scene["probes"]) * 2 + len(scene["gauges"]) + 12) * 8
    snapshots = len(scene["snapshots"]) * fluid * 6 * 8
    return BASE_BYTES + particles * per_particle + series + snapshots


def check_memory(scene, limit_bytes=None):
    """Raise :class:`MemoryLimitError` if ``scene`` needs more than ``limit_bytes``.

    ``limit_bytes=None`` uses what the machine has available; where that is unknown the check
    is skipped.  Returns the estimate in bytes.
    """
    need = estimate_bytes(scene)
    limit = available_bytes() if limit_bytes is None else limit_bytes
    if limit is not None and need > limit:
        particles, _ = particle_count(scene)
        raise MemoryLimitError(
            f"scene: resolution.l0 = {scene['resolution']['l0']!r} is not allowed: the run needs "
            f"about {need / 2**20:.0f} MiB ({particles} particles, {len(scene['snapshots'])} "
            f"snapshots) and the memory limit is {limit / 2**20:.0f} MiB; use a coarser l0, "
            "fewer snapshots or a larger --memory-limit"
        )
    return need


# -- schema piece of the scene (solver.scene assembles them) ------------------------------
TIME_SCHEMA = mapping(
    "Time stepping.",
    {
        "end": number("End time (s).", exclusiveMinimum=0),
        "output_interval": number("Output interval (s).", exclusiveMinimum=0),
        "cfl": number(
            "Courant number for the time step; project default.",
            exclusiveMinimum=0,
            maximum=1,
            default=0.2,
        ),
        "dt_max": number(
            "Largest time step (s); null = automatic.",
            nullable=True,
            exclusiveMinimum=0,
            default=None,
        ),
        "dt_min": number(
            "Smallest time step (s); null = automatic.",
            nullable=True,
            exclusiveMinimum=0,
            default=None,
        ),
    },
    required=["end", "output_interval"],
)
