"""Benchmark: particle-steps per second, the time breakdown of a step, iterations and memory.

``python -m solver bench`` runs the T = 1.3 s sloshing tank (``sloshing_T1.3``) for a fixed
number of steps from rest at l0 = 5, 2.5, 1.25 and 0.625 mm (``--quick``: 5 and 2.5 mm), for the
``original`` and ``subflow`` methods, with 1 and 2 numba threads (``--threads N``: only N), and
prints per case:

- particle-steps per second: particles in the pressure equation (fluid and wall) times steps,
  over the wall time of the run loop; the median of ``--repeats`` runs (default 3) after a
  warm-up run that compiles every kernel;
- the share of the time in neighbour search, explicit step, pressure assembly, pressure solve,
  sub-flow, output and the rest (of the median run);
- pressure-solver iterations per step (MPS and, for ``subflow``, sub-flow);
- memory: the bytes of all arrays the run holds (particles, neighbour lists, matrices, solver
  work space, recorder) per particle, counted from the objects after the run.

``--json`` prints one JSON record per line (``method``, ``l0``, ``particles``, ``threads``,
``particle_steps_per_s``, ...).  ``--solver NAME`` picks the pressure solver
(``pressure_solver.method``).  Performance claims of the project come from here.  Run it on an
idle machine: numba's threads share the two cores with anything else that runs.
"""

import json
import statistics
import sys
import time

import numpy as np

SCENE = "sloshing_T1.3"
SPACINGS = {"full": [0.005, 0.0025, 0.00125, 0.000625], "quick": [0.005, 0.0025]}
METHODS = ["original", "subflow"]
#: steps per measured run: the flow starts from rest under the ramped sway, so every step is a
#: full step (dt = dt_max) and the cost per step is that of the calm phase
STEPS = 120


def array_bytes(obj, seen=None):
    """Bytes of the numpy arrays reachable from ``obj`` through attributes, dicts and lists."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return obj.nbytes
    if isinstance(obj, dict):
        return sum(array_bytes(v, seen) for v in obj.values())
    if isinstance(obj, list | tuple):
        return sum(array_bytes(v, seen) for v in obj)
    if hasattr(obj, "__dict__"):
        return sum(array_bytes(v, seen) for v in vars(obj).values())
    return 0


def _run_once(scene):
    from solver.simulation import Simulation

    sim = Simulation(scene)
    started = time.perf_counter()
    recorder = sim.run()
    return sim, recorder, time.perf_counter() - started


def measure(l0, method="original", steps=STEPS, repeats=3, solver=None, scene_name=SCENE):
    """Benchmark one case; returns a record (dict).  Call once with a tiny case to compile."""
    import numba

    from solver.scene import load_scene
    from solver.simulation import time_step_limits

    base = [f"resolution.l0={l0}", f"method={method}", "snapshots=[]"]
    if solver:
        base.append(f"pressure_solver.method={solver}")
    dt_max = time_step_limits(load_scene(scene_name, base))[0]
    end = steps * dt_max
    scene = load_scene(
        scene_name, [*base, f"time.end={end:.9g}", f"time.output_interval={end / 4:.9g}"]
    )
    runs = [_run_once(scene) for _ in range(repeats)]
    walls = [wall for _, _, wall in runs]
    median = statistics.median(walls)
    sim, recorder, wall = min(runs, key=lambda run: abs(run[2] - median))
    attrs = recorder.attrs
    particles = attrs["particles"]
    timers = {k[5:-2]: v for k, v in attrs.items() if k.startswith("time_") and k.endswith("_s")}
    other = max(wall - sum(timers.values()), 0.0)
    samples = slice(1, recorder.samples)
    iterations = recorder.diagnostics["pressure_iterations"][samples]
    record = {
        "scene": scene_name,
        "method": method,
        "pressure_solver": scene["pressure_solver"]["method"],
        "l0": l0,
        "particles": particles,
        "threads": numba.get_num_threads(),
        "steps": attrs["steps"],
        "repeats": repeats,
        "wall_time_s": median,
        "wall_times_s": walls,
        "particle_steps_per_s": particles * attrs["steps"] / median,
        "pressure_iterations_per_step": float(np.nanmean(iterations)) if iterations.size else 0.0,
        "share": {**{k: v / wall for k, v in timers.items()}, "rest": other / wall},
        "bytes_per_particle": array_bytes(sim) / len(sim.kind),
        "status": attrs["status"],
    }
    if method == "subflow":
        sub = recorder.diagnostics["subflow_iterations"][samples]
        record["subflow_iterations_per_step"] = float(np.nanmean(sub)) if sub.size else 0.0
    return record


def _line(record):
    share = " ".join(f"{k} {100 * v:4.1f}%" for k, v in record["share"].items() if v >= 0.0005)
    sub = record.get("subflow_iterations_per_step")
    iterations = f"{record['pressure_iterations_per_step']:5.1f}"
    if sub is not None:
        iterations += f"+{sub:5.1f}"
    return (
        f"{record['method']:8s} {record['pressure_solver']:11s} l0={record['l0'] * 1000:6.3f} mm "
        f"{record['particles']:7d} particles {record['threads']} thr "
        f"{record['particle_steps_per_s']:9.3g} particle-steps/s  {iterations} it/step  "
        f"{record['bytes_per_particle'] / 1024:4.2f} kB/particle  [{share}]  {record['status']}"
    )


def main(args):
    import numba

    threads = [args.threads] if args.threads else [1, 2]
    threads = sorted({min(n, numba.config.NUMBA_NUM_THREADS) for n in threads})
    repeats = args.repeats if args.repeats else (2 if args.quick else 3)
    for method in METHODS:  # warm-up: compile every kernel of both methods
        measure(0.01, method, steps=5, repeats=1, solver=args.solver)
    for l0 in SPACINGS["quick" if args.quick else "full"]:
        for method in METHODS:
            for n in threads:
                numba.set_num_threads(n)
                record = measure(l0, method, repeats=repeats, solver=args.solver)
                print(json.dumps(record) if args.json else _line(record), flush=True)
    sys.stdout.flush()
    return 0
