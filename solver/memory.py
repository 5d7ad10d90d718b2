"""Memory guard: estimate what a scene needs before anything large is allocated.

The estimate is analytic (no particle array is built, so an absurd spacing is refused in
microseconds instead of exhausting the machine):

- particles: the lattice points of the fluid blocks plus the wall and dummy layers around the
  tank (an upper bound of :func:`solver.geometry.build_particles`);
- per particle: the neighbour list within ``re_max + skin`` (about 64 candidates at the default
  radii, index + matrix column + matrix value), the state and scratch arrays and the pressure
  solver's work space.  Measured with ``tracemalloc`` over a 0.02 s dam break at l0 = 2 mm
  (14,658 particles): 1.59 kB per particle for ``original``, 1.67 kB for ``subflow`` (the two
  pressure solves share one matrix and one solver); the guard uses 2 kB and 2.5 kB, scaled by
  the neighbour-list size for other radii;
- the recorder: output samples x (probes + gauges + diagnostics) and the snapshots
  (fluid particles x 6 fields), 8 bytes each.

The default limit is what the machine has available (``MemAvailable`` of ``/proc/meminfo``).
"""

import math

from solver.schema import ConfigError

#: bytes per particle at the default radii (see the module docstring)
BYTES_PER_PARTICLE = {"original": 2048, "subflow": 2560}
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
    """Upper bound of the number of particles of a resolved scene (fluid + wall + dummy)."""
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


def estimate_bytes(scene):
    """Estimated peak memory of a run of ``scene`` in bytes (see the module docstring)."""
    particles, fluid = particle_count(scene)
    m = scene["mps"]
    reach = max(m["re_number_density"], m["re_gradient"], m["re_laplacian"]) + m["neighbour_skin"]
    per_particle = BYTES_PER_PARTICLE[scene["method"]] * (math.pi * reach**2) / DEFAULT_CANDIDATES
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
