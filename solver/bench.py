"""Benchmark: particle-steps per second and the time breakdown of a step.

``python -m solver bench`` runs the dam break for a short simulated time at three spacings (after
a warm-up run that compiles the kernels) and prints, per spacing, the particles in the pressure
equation, the steps, particle-steps per second, and the share of time in neighbour search,
pressure assembly, pressure solve and the rest.  Performance claims of the project come from here.
"""

import json
import sys
import time

CASES = {
    "full": [("dambreak", 0.004), ("dambreak", 0.002), ("dambreak", 0.001)],
    "quick": [("dambreak", 0.004), ("dambreak", 0.002)],
}
#: simulated time per case (s): long enough for the flow to be under way, short enough to be quick
BENCH_TIME = 0.15


def measure(scene_name, l0, method="original", end=BENCH_TIME, overrides=()):
    """Run one scene for ``end`` seconds and return a benchmark record (dict).

    ``overrides`` are extra ``key=value`` scene overrides (e.g. ``pressure_solver.method=...``).
    """
    import numba

    from solver.scene import load_scene
    from solver.simulation import Simulation

    scene = load_scene(
        scene_name,
        [
            f"resolution.l0={l0}",
            f"time.end={end}",
            f"time.output_interval={end / 10}",
            f"method={method}",
            "snapshots=[]",
            *overrides,
        ],
    )
    sim = Simulation(scene)
    started = time.perf_counter()
    recorder = sim.run()
    wall = time.perf_counter() - started
    attrs = recorder.attrs
    steps = attrs["steps"]
    particles = attrs["particles"]
    timers = {k[5:-2]: v for k, v in attrs.items() if k.startswith("time_") and k.endswith("_s")}
    other = max(wall - sum(timers.values()), 0.0)
    iterations = recorder.diagnostics["pressure_iterations"][1 : recorder.samples]
    return {
        "scene": scene_name,
        "method": method,
        "pressure_solver": scene["pressure_solver"]["method"],
        "l0": l0,
        "particles": particles,
        "steps": steps,
        "threads": numba.get_num_threads(),
        "wall_time_s": wall,
        "particle_steps_per_s": particles * steps / wall,
        "pressure_iterations_per_step": float(iterations.mean()) if iterations.size else 0.0,
        "share": {**{k: v / wall for k, v in timers.items()}, "rest": other / wall},
        "status": attrs["status"],
    }


def main(args):
    import numba

    if args.threads:
        numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    measure("dambreak", 0.01, end=0.02)  # warm-up: compile every kernel
    for scene_name, l0 in CASES["quick" if args.quick else "full"]:
        record = measure(scene_name, l0)
        if args.json:
            print(json.dumps(record), flush=True)
        else:
            share = "  ".join(f"{k} {100 * v:4.1f}%" for k, v in record["share"].items())
            print(
                f"{scene_name:10s} {record['method']:8s} {record['pressure_solver']:11s} "
                f"l0={l0 * 1000:5.2f} mm  "
                f"{record['particles']:7d} particles  {record['steps']:5d} steps  "
                f"{record['particle_steps_per_s']:10.3g} particle-steps/s  "
                f"{record['pressure_iterations_per_step']:6.1f} it/step  [{share}]",
                flush=True,
            )
    sys.stdout.flush()
    return 0
