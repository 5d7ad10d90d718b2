"""Benchmark: particle-steps per second, the time breakdown of a step, iterations and memory.

``python -m solver bench`` runs the T = 1.3 s sloshing tank (``sloshing_T1.3``) for a fixed
number of steps from rest at l0 = 5, 2.5, 1.25 and 0.625 mm (``--quick``: 5 and 2.5 mm), for
every registered method (:data:`solver.methods.METHODS`), with 1 and 2 numba threads
(``--threads N``: only N; a run uses fewer on a small scene,
:func:`solver.simulation.threads_for`, and the record's ``threads`` is the count it used,
``threads_requested`` the one asked for), and prints per case:

- particle-steps per second: particles in the pressure equation (fluid and wall) times steps,
  over the wall time of the run loop; the median of ``--repeats`` runs (default 3) after a
  warm-up run that compiles every kernel;
- the share of the time in neighbour search, explicit step, pressure assembly, pressure solve,
  sub-flow, output and the rest (of the median run);
- pressure-solver iterations per step (MPS and, for ``subflow``, sub-flow);
- with ``--interleave``, the runs of the methods of one spacing and thread count are taken in
  turn (original, subflow, stabilised, original, ...), so that the methods' costs compare on
  the same machine state (the host's speed drifts by tens of per cent within minutes);
- memory: the bytes of all arrays the run holds (particles, neighbour lists, matrices, solver
  work space, recorder) per particle, counted from the objects after the run.

``--json`` prints one JSON record per line (``method``, ``l0``, ``particles``, ``threads``,
``particle_steps_per_s``, ...).  ``--solver NAME`` picks the pressure solver
(``pressure_solver.method``).  Performance claims of the project come from here.  Run it on an
idle machine: numba's threads share the two cores with anything else that runs.

``--products`` times, instead, the pressure solve's matrix product in nanoseconds per matrix
entry on the matrix of a violent state (:func:`product_records`; issue 38): the T = 1.3 s tank
at 5 and 2.5 mm (``--quick``: 5 mm) one forcing period after the ramp.

``--kernels`` gives, instead, the time of a violent step per compiled kernel, every method,
with its calls per step (:func:`kernel_records`: the passes a step makes, issue 38).

``--solvers`` runs, instead, the measurements that choose the pressure solver and its tolerance
(records with ``"table": "solver"`` and ``"table": "tolerance"``):

- :func:`compare_solvers`: the dam break at l0 = 2.5 mm (about 8k particles, like the sloshing
  tank at the paper's spacing) is run with the default solver to the first impact on the right
  wall (t = 0.30 s); from that state every solver of :data:`solver.pressure.SOLVERS` takes the
  same steps, and the record gives its set-up and solve time per step, iterations and residual.
  An impact is where the pressure solve is hardest (large right-hand sides, a changing free
  surface), so a calm start would flatter the simple solvers.
- :func:`tolerance_effect`: the dam break at l0 = 4 mm to t = 0.45 s (the first impact and the
  run-up), each tolerance against a 1e-10 solve.  Same state: every step of the impact window
  is solved again at the tolerance, and the P1 change is taken relative to the P1 peak; this
  is the tolerance's own effect.  History: whole runs at each tolerance; the same 1e-10 run on
  another thread count (a different summation order, round-off only) shows that the particle
  motion amplifies any perturbation to changes of tens of per cent of the peak, so a history
  comparison cannot tell tolerances apart.
"""

import json
import math
import pickle
import statistics
import sys
import time

import numpy as np

from solver.methods import METHODS as REGISTERED_METHODS

SCENE = "sloshing_T1.3"
SPACINGS = {"full": [0.005, 0.0025, 0.00125, 0.000625], "quick": [0.005, 0.0025]}
#: every registered method, in the registry's order
METHODS = list(REGISTERED_METHODS)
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


def bench_scene(l0, method="original", steps=STEPS, solver=None, scene_name=SCENE):
    """The scene of one benchmark case: ``steps`` steps of ``dt_max`` from rest."""
    from solver.cost import time_step_limits
    from solver.scene import load_scene

    base = [f"resolution.l0={l0}", f"method={method}", "snapshots=[]"]
    if solver:
        base.append(f"pressure_solver.method={solver}")
    dt_max = time_step_limits(load_scene(scene_name, base))[0]
    end = steps * dt_max
    return load_scene(
        scene_name, [*base, f"time.end={end:.9g}", f"time.output_interval={end / 4:.9g}"]
    )


def measure(l0, method="original", steps=STEPS, repeats=3, solver=None, scene_name=SCENE):
    """Benchmark one case; returns a record (dict).  Call once with a tiny case to compile."""
    scene = bench_scene(l0, method, steps, solver, scene_name)
    return bench_record(scene, [_run_once(scene) for _ in range(repeats)])


def measure_interleaved(l0, methods, steps=STEPS, repeats=3, solver=None, scene_name=SCENE):
    """:func:`measure` of every method of ``methods`` with the runs taken in turn (one run of
    each method per round), so that a drift of the machine's speed falls on all of them
    alike.  Returns one record per method, in order; each has ``interleaved: true``."""
    scenes = [bench_scene(l0, method, steps, solver, scene_name) for method in methods]
    runs = [[] for _ in methods]
    for _ in range(repeats):
        for scene, taken in zip(scenes, runs, strict=True):
            taken.append(_run_once(scene))
    return [
        {**bench_record(scene, taken), "interleaved": True}
        for scene, taken in zip(scenes, runs, strict=True)
    ]


def bench_record(scene, runs):
    """The record of the runs ``(sim, recorder, wall)`` of one benchmark scene (the median)."""
    import numba

    method = scene["method"]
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
        "scene": scene["name"],
        "method": method,
        "pressure_solver": scene["pressure_solver"]["method"],
        "l0": scene["resolution"]["l0"],
        "particles": particles,
        "threads": attrs["numba_threads"],  # the run's: fewer than asked on a small scene
        "threads_requested": numba.get_num_threads(),
        "steps": attrs["steps"],
        "repeats": len(runs),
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


#: the solver comparison: scene, spacing (m), capture time (s), steps per solver
COMPARISON = {"scene": "dambreak", "l0": 0.0025, "capture": 0.30, "steps": 40}
#: the tolerance study: scene, spacing (m), end (s), probe, output interval (s), the window of
#: the same-state comparison (from the first impact on the right wall, t = 0.25 s, to the end)
TOLERANCES = {
    "scene": "dambreak",
    "l0": 0.004,
    "end": 0.45,
    "probe": "P1",
    "output_interval": 0.0005,
    "window_start": 0.25,
    "tolerances": [1e-2, 1e-3, 1e-4, 1e-6, 1e-8],
    "reference": 1e-10,
    "method": "original",
}


def _timed_setup(poisson, totals):
    """Wrap ``poisson.setup`` so that its wall time adds to ``totals["setup"]``."""
    setup = poisson.setup

    def timed(*args, **kwargs):
        started = time.perf_counter()
        setup(*args, **kwargs)
        totals["setup"] += time.perf_counter() - started

    poisson.setup = timed


def _advance(sim, t, vmax, timers):
    """One MPS step as the run loop takes it (time step, step, speed cap); returns
    ``(t, vmax, iterations, residual)``."""
    from solver import guards

    dt = sim.next_dt(vmax)
    iterations, residual, vmax = sim.step(t, dt, timers)
    if vmax > sim.speed_cap:
        guards.limit_speed(sim.velocity, sim.kind, sim.speed_cap)
        vmax = sim.speed_cap
    return t + dt, vmax, iterations, residual


def _steps_from(state, name, steps):
    """Take ``steps`` MPS steps from a pickled simulation with the pressure solver ``name``."""
    from solver import output, pressure

    sim = pickle.loads(state)
    sim.method.poisson = pressure.make_solver(name, len(sim.kind))
    totals = {"setup": 0.0}
    _timed_setup(sim.method.poisson, totals)
    timers = dict.fromkeys(output.TIMERS, 0.0)
    t, vmax = sim.loop.t, sim.loop.vmax
    iterations, residuals = [], []
    for _ in range(steps):
        t, vmax, it, residual = _advance(sim, t, vmax, timers)
        iterations.append(it)
        residuals.append(residual)
    return sim, totals["setup"], timers, iterations, residuals


def compare_solvers(scene_name=None, l0=None, capture=None, steps=None, solvers=None):
    """One record per pressure solver: the same ``steps`` MPS steps from one captured state.

    Times per step: ``setup_ms`` (aggregation / AMG hierarchy / factorisation), ``solve_ms``
    (the iterations) and ``pressure_ms``, their sum; ``assembly_ms`` is the matrix and source
    assembly, the same for every solver.  Each solver first takes 3 steps from the state to
    compile its kernels.
    """
    import numba

    from solver import pressure
    from solver.scene import load_scene
    from solver.simulation import Simulation

    c = COMPARISON
    scene_name = scene_name or c["scene"]
    l0 = l0 or c["l0"]
    capture = capture or c["capture"]
    steps = steps or c["steps"]
    scene = load_scene(
        scene_name,
        [
            f"resolution.l0={l0}",
            "method=original",
            "snapshots=[]",
            f"time.end={capture}",
            f"time.output_interval={capture / 10:.9g}",
        ],
    )
    sim = Simulation(scene)
    sim.run()
    state = pickle.dumps(sim)
    particles = int(sim.not_dummy.sum())
    tolerance = scene["pressure_solver"]["tolerance"]
    records = []
    for name in solvers or list(pressure.SOLVERS):
        _steps_from(state, name, 3)
        _, setup, timers, iterations, residuals = _steps_from(state, name, steps)
        solve = timers["pressure_solve"]
        records.append(
            {
                "table": "solver",
                "scene": scene_name,
                "l0": l0,
                "t": capture,
                "particles": particles,
                "threads": numba.get_num_threads(),
                "pressure_solver": name,
                "tolerance": tolerance,
                "steps": steps,
                "setup_ms": 1e3 * setup / steps,
                "solve_ms": 1e3 * solve / steps,
                "pressure_ms": 1e3 * (setup + solve) / steps,
                "assembly_ms": 1e3 * (timers["pressure_assembly"] - setup) / steps,
                "iterations_per_step": float(np.mean(iterations)),
                "max_residual": float(np.max(residuals)),
            }
        )
    fastest = min(r["pressure_ms"] for r in records)
    for r in records:
        r["relative_cost"] = r["pressure_ms"] / fastest
    return records


def _same_state_changes(spec, tolerances):
    """Per tolerance, the P1 change of each step's solve against the reference solve.

    The run itself solves at the reference tolerance; after every step of the window
    ``[window_start, end]`` the same system (matrix, right-hand side, and the previous step's
    pressure as the warm start, as in the run) is solved again at each tolerance and the probe
    pressure of that solution is compared with the run's.  For ``method: subflow`` that system
    is the sub-flow's, eq. (10), the last one the step sets up, and the pressure compared is
    P_ALE, the method's wall pressure.  Returns ``{tolerance: (max, rms, iterations)}`` with max
    and RMS of ``|p - p_ref|`` over the steps, and the peak of ``|p_ref|`` under the key
    ``"peak"``.
    """
    from solver import output
    from solver.simulation import Simulation

    sim = Simulation(_tolerance_scene(spec, spec["reference"]))
    sim._start()
    timers = dict.fromkeys(output.TIMERS, 0.0)
    t, vmax = 0.0, 0.0
    # row 0: the method's pressure (row 1: the sub-flow run's MPS pressure, not compared)
    reference = np.zeros((len(sim.method.fields), len(sim.probe_x)))
    trial = np.zeros_like(reference)
    column = list(sim.scene["probes"]).index(spec["probe"])
    changes = {tol: [] for tol in tolerances}
    iterations = {tol: [] for tol in tolerances}
    peak = 0.0
    # the system the step solved last: its solution, its right-hand side and its clipping
    subflow = sim.scene["method"] == "subflow"
    owner, field, rhs_name = (
        (sim.method, "pressure_ale", "rhs_ale") if subflow else (sim, "pressure", "rhs")
    )
    clip = sim.scene["subflow" if subflow else "mps"]["clip_negative_pressure"]
    while t < spec["end"]:
        previous = getattr(owner, field).copy()
        rebuilds = sim.rebuilds
        t, vmax, _, _ = _advance(sim, t, vmax, timers)
        if t < spec["window_start"] or sim.rebuilds != rebuilds:  # a rebuild reorders
            continue
        sim.probe_values(reference)
        peak = max(peak, abs(float(reference[0, column])))
        solved = getattr(owner, field)
        for tol in tolerances:
            x = previous.copy()
            it, _ = sim.method.poisson.solve(
                getattr(sim.method, rhs_name),
                x,
                tol,
                sim.scene["pressure_solver"]["max_iterations"],
            )
            if clip:
                np.maximum(x, 0.0, out=x)
            setattr(owner, field, x)
            sim.probe_values(trial)
            setattr(owner, field, solved)
            changes[tol].append(float(trial[0, column] - reference[0, column]))
            iterations[tol].append(it)
    out = {"peak": peak}
    for tol in tolerances:
        c = np.abs(np.array(changes[tol]))
        out[tol] = (float(c.max()), float(np.sqrt(np.mean(c**2))), float(np.mean(iterations[tol])))
    return out


#: the start displacement (in l0) and seed of the tolerance study's round-off floor run: an
#: ensemble member's (issue 17), since a small run uses one thread whatever it is given
FLOOR_PERTURBATION = (1e-6, 1)


def _tolerance_scene(spec, tolerance, perturbed=False):
    """The study's scene with both solves (eq. 6 and, for ``subflow``, eq. 10) at ``tolerance``;
    ``perturbed``: started from the lattice displaced by :data:`FLOOR_PERTURBATION`."""
    from solver.scene import load_scene

    overrides = [
        f"resolution.l0={spec['l0']}",
        f"method={spec['method']}",
        "snapshots=[]",
        f"time.end={spec['end']}",
        f"time.output_interval={spec['output_interval']}",
        f"pressure_solver.tolerance={tolerance:g}",
    ]
    if spec["method"] == "subflow":
        overrides.append(f"subflow.tolerance={tolerance:g}")
    if perturbed:
        amount, seed = FLOOR_PERTURBATION
        overrides += [f"fluid.perturbation={amount:g}", f"fluid.seed={seed}"]
    return load_scene(spec["scene"], overrides)


def tolerance_effect(spec=None):
    """One record per tolerance: its effect on the probe pressure against the reference solve.

    ``same_state_max`` / ``same_state_rms``: the change of the probe pressure when the same
    system of a step is solved at the tolerance instead of the reference tolerance, over the
    steps of the window (:func:`_same_state_changes`), relative to the probe's peak there.  This
    is the tolerance's own effect, the one the criterion (below 0.5 % of the peak) applies to.
    ``history_max`` / ``history_rms``: the change of the whole probe history of a separate run at
    that tolerance, relative to the peak of the reference history.  The record ``"floor"`` is
    the reference tolerance again from a start displaced by 1e-6 l0 (:data:`FLOOR_PERTURBATION`):
    its history change is a round-off-sized difference amplified by the particle motion, so a
    history change at or below it says nothing about the tolerance.
    """

    import solver

    spec = {**TOLERANCES, **(spec or {})}

    def history(tolerance, perturbed=False):
        ds = solver.run(_tolerance_scene(spec, tolerance, perturbed))
        p = ds.pressure.sel(probe=spec["probe"]).values
        iterations = float(ds.pressure_iterations[1:].mean())
        if "subflow_iterations" in ds:  # both solves of a step
            iterations += float(ds.subflow_iterations[1:].mean())
        return p, iterations, float(ds.attrs["wall_time_s"]), int(ds.attrs["numba_threads"])

    reference = history(spec["reference"])
    peak = float(np.max(np.abs(reference[0])))
    if not peak > 0.0:
        raise ValueError(f"probe {spec['probe']} stays at zero pressure up to t = {spec['end']} s")
    same = _same_state_changes(spec, spec["tolerances"])
    runs = [(f"{tol:g}", tol) for tol in spec["tolerances"]] + [("floor", spec["reference"])]
    records = []
    for label, tol in [("reference", spec["reference"]), *runs]:
        if label == "reference":
            p, iterations, wall, n = reference
        else:
            p, iterations, wall, n = history(tol, perturbed=label == "floor")
        change = p - reference[0]
        same_max, same_rms = (0.0, 0.0) if label == "reference" else (np.nan, np.nan)
        if label not in ("reference", "floor"):
            same_max, same_rms = same[tol][0] / same["peak"], same[tol][1] / same["peak"]
        records.append(
            {
                "table": "tolerance",
                "method": spec["method"],
                "scene": spec["scene"],
                "l0": spec["l0"],
                "window": [spec["window_start"], spec["end"]],
                "end": spec["end"],
                "probe": spec["probe"],
                "run": label,
                "tolerance": tol,
                "threads": n,
                "peak_pa": peak,
                "same_state_max": same_max,
                "same_state_rms": same_rms,
                "history_max": float(np.max(np.abs(change))) / peak,
                "history_rms": float(np.sqrt(np.mean(change**2))) / peak,
                "iterations_per_step": iterations,
                "wall_time_s": wall,
            }
        )
    return records


#: the state the product table times (issue 38): the T = 1.3 s tank one forcing period after
#: the ramp (t = 5.2 s: the waves break on the walls), the spacings (``--quick``: the first)
PRODUCT_STATE = {"scene": SCENE, "t": 5.2, "method": "original", "spacings": [0.005, 0.0025]}


def _violent_state(l0, method=None, state=None):
    """The simulation of :data:`PRODUCT_STATE` (updated by ``state``) run to its ``t`` at ``l0``
    with ``method`` (default the state's), and the state's spec."""
    from solver.scene import load_scene
    from solver.simulation import Simulation

    spec = {**PRODUCT_STATE, **(state or {})}
    scene = load_scene(
        spec["scene"],
        [
            f"resolution.l0={l0}",
            f"method={method or spec['method']}",
            "snapshots=[]",
            "outputs={}",
            f"time.end={spec['t']}",
            f"time.output_interval={spec['t'] / 4:.9g}",
        ],
    )
    sim = Simulation(scene)
    sim.run()
    return sim, spec


def _time_kernel(kernel, args, calls, repeats):
    """The best over ``repeats`` of the mean wall time (s) of ``calls`` calls of ``kernel``."""
    kernel(*args)  # compiled
    best = math.inf
    for _ in range(repeats):
        started = time.perf_counter()
        for _ in range(calls):
            kernel(*args)
        best = min(best, (time.perf_counter() - started) / calls)
    return best


def product_records(l0, threads=(1, 2), state=None, calls=200, repeats=5):
    """Nanoseconds per matrix entry of the pressure solve's matrix product on the matrix of a
    violent state (:data:`PRODUCT_STATE`: the scene run to ``t`` at ``l0``), one record per
    thread count: the deflated CG's fused direction update (``_deflated_direction``: ``w = A p``
    over the extended rows ``[A | A Z]`` with the vector updates) per entry of ``A`` and per
    extended entry, and the Jacobi CG's (``_cg_direction``, ``w = A p`` over the rows of ``A``)
    per entry.  The particles are in cell order, as every neighbour-list build leaves them
    (:meth:`solver.simulation.Simulation._rebuild`)."""
    import numba

    sim, spec = _violent_state(l0, state=state)
    records = []
    for count in threads:
        numba.set_num_threads(count)
        timing = _product_timing(sim, calls, repeats)
        records.append(
            {
                "table": "product",
                "scene": spec["scene"],
                "method": spec["method"],
                "l0": l0,
                "t": spec["t"],
                "threads": numba.get_num_threads(),
                **timing,
            }
        )
    return records


def _product_timing(sim, calls=200, repeats=5):
    """The product kernels' times on the system the method's solver holds now (the fields of a
    :func:`product_records` record from ``rows`` on)."""
    from solver.pressure.linsolve.cg import _cg_direction
    from solver.pressure.linsolve.deflated_cg import _deflated_direction

    method, solver = sim.method, sim.method.poisson
    diag, start, row_len, col, val = method.diag, sim.start, method.row_len, method.col, method.val
    n = diag.shape[0]
    entries = int(row_len.sum())
    extended_start, extended_col, extended_val = solver.extended
    az_entries = int(solver.az_len.sum())
    rng = np.random.default_rng(0)
    v = rng.normal(size=n + solver.n_aggregates)
    z = v[:n].copy()
    deflated = _time_kernel(
        _deflated_direction,
        (diag, solver.agg, extended_start, row_len, solver.az_len, extended_col,
         extended_val, 0.5, v, np.zeros(n), np.zeros(n)),
        calls,
        repeats,
    )  # fmt: skip
    plain = _time_kernel(
        _cg_direction, (diag, start, row_len, col, val, 0.5, z, np.zeros(n), np.zeros(n)), calls,
        repeats,
    )  # fmt: skip
    return {
        "rows": n,
        "entries": entries,
        "entries_per_row": entries / n,
        "az_entries": az_entries,
        "deflated_us": 1e6 * deflated,
        "deflated_ns_per_entry": 1e9 * deflated / entries,
        "deflated_ns_per_extended_entry": 1e9 * deflated / (entries + az_entries),
        "jacobi_us": 1e6 * plain,
        "jacobi_ns_per_entry": 1e9 * plain / entries,
    }


#: what one call of each compiled kernel of a step scans (:func:`kernel_records`' pass table):
#: ``{rows: passes}``.  ``full``: the neighbour list (radius re_max + skin), ``near``: the near
#: list (:meth:`solver.simulation.Simulation.neighbours`), ``search``: the cell search of a list
#: build (a count and a fill), ``matrix``: the rows of the pressure matrix (the CG solve's
#: passes are counted from its iterations), ``coarse``: the rows of ``A Z`` only (a few entries
#: per row), ``particles``: one value per particle, no pairs (not a pass)
KERNEL_PASSES = {
    "explicit_step": {"full": 1},
    "collide": {"near": 1},
    "number_density": {"near": 1},
    "assemble_poisson": {"full": 1},
    "correct": {"near": 1},
    "dynamic_stabilisation": {"near": 1},
    "mixed_source": {"full": 1},
    "neighbour_lists": {"search": 2},
    "predict": {"full": 1},
    "pressure_system": {"full": 1, "near": 1},
    "project": {"near": 1},
    "extrapolate_band": {"full": 1},
    "surface_set": {"near": 1},
    "relax_towards_smoothed_particles": {"near": 1},
    "aggregate": {"matrix": 2},
    "repair_aggregates": {"matrix": 1},
    "_coarse_rows": {"matrix": 1},
    "_overflow_rows": {"matrix": 0},
    "_coarse_envelope": {"coarse": 1},
    "_coarse_matrix": {"coarse": 1},
    "pcg_deflated": {"matrix": None},
    "pcg_jacobi": {"matrix": None},
    "pin_isolated_groups": {"matrix": 2},
    "cell_sort": {"particles": 0},
    "free_surface": {"particles": 0},
    "space_potential_unknowns": {"particles": 0},
    "mps_source": {"particles": 0},
    "mixed_source_from_rate": {"particles": 0},
    "wall_surface": {"particles": 0},
    "max_displacement": {"particles": 0},
    "_members_unknown": {"particles": 0},
    "add_pressure_history": {"particles": 0},
    "reset_runaways": {"particles": 0},
    "limit_speed": {"particles": 0},
    "relax_towards_particles": {"particles": 0},
    "relax_mean_towards_particles": {"particles": 0},
}

#: matrix passes of one CG solve besides one product per iteration: the residual at the start
#: and at the end and the first search direction
SOLVE_EXTRA_PASSES = 3


def pass_record(records, solves_per_step, products_per_step, candidates, product):
    """The summary of a method's :func:`kernel_records` (``table: "passes"``): passes per step
    by what they scan (:data:`KERNEL_PASSES`; a CG solve makes one matrix pass per iteration
    and :data:`SOLVE_EXTRA_PASSES`), the pair kernels' nanoseconds per candidate they scan
    (``candidates``: entries of the full and the near list) and the product's nanoseconds per
    matrix entry (``product``, :func:`_product_timing` on the step's last system).  A kernel
    that :data:`KERNEL_PASSES` does not know is listed in ``unclassified``."""
    step = records[0]
    passes = {"full": 0.0, "near": 0.0, "search": 0.0, "matrix": 0.0, "coarse": 0.0}
    pair_ms = 0.0
    unclassified = []
    for record in records[1:]:
        scans = KERNEL_PASSES.get(record["kernel"])
        if scans is None:
            unclassified.append(record["kernel"])
            continue
        for rows, count in scans.items():
            if rows == "particles":
                continue
            if count is None:  # a solve: its iterations
                passes[rows] += products_per_step
            else:
                passes[rows] += count * record["calls_per_step"]
        if "full" in scans or "near" in scans:
            pair_ms += record["ms_per_step"]
    scanned = passes["full"] * candidates["full"] + passes["near"] * candidates["near"]
    return {
        **{key: step[key] for key in ("method", "l0", "t", "steps", "threads")},
        "table": "passes",
        "kernel": "passes",
        "step_ms": step["ms_per_step"],
        "full_list_passes": passes["full"],
        "near_list_passes": passes["near"],
        "search_passes": passes["search"],
        "matrix_passes": passes["matrix"],
        "coarse_passes": passes["coarse"],
        "pair_passes": passes["full"] + passes["near"] + passes["search"],
        "passes": sum(passes.values()),
        "solves_per_step": solves_per_step,
        "candidates_full": candidates["full"],
        "candidates_near": candidates["near"],
        "pair_ns_per_candidate": 1e6 * pair_ms / scanned if scanned else float("nan"),
        "product_ns_per_entry": product["deflated_ns_per_entry"],
        "product_ns_per_extended_entry": product["deflated_ns_per_extended_entry"],
        "entries_per_row": product["entries_per_row"],
        "unclassified": unclassified,
    }


def _compiled_kernel(filename, name):
    """Whether ``name`` in the solver module at ``filename`` is a numba-compiled kernel."""
    import importlib
    from pathlib import Path

    import numba

    path = Path(filename)
    if "solver" not in path.parts:
        return False
    parts = path.with_suffix("").parts
    module = ".".join(parts[len(parts) - parts[::-1].index("solver") - 1 :])
    try:
        obj = getattr(importlib.import_module(module), name, None)
    except ImportError:
        return False
    return isinstance(obj, numba.core.registry.CPUDispatcher)


def kernel_records(l0, method="original", steps=500, state=None):
    """Where a violent step's time goes, per compiled kernel (issue 38): the scene of
    :data:`PRODUCT_STATE` run to ``t`` with ``method`` at ``l0``, then ``steps`` steps under
    cProfile on the current numba thread count.  One record per kernel called from Python
    (``table: "kernel"``): its calls per step (a particle or pair loop called once per step is
    one pass), its time per step and its share of the step; kernels called inside other kernels
    (the CG iterations inside the solve) count with their caller.  The first record
    (``kernel: "step"``) holds the step's time and the pressure iterations per step; the last
    (``table: "passes"``, :func:`pass_record`) the passes per step and the nanoseconds per
    candidate and per matrix entry."""
    import cProfile
    import pstats

    import numba

    from solver import output

    sim, spec = _violent_state(l0, method, state)
    timers = dict.fromkeys(output.TIMERS, 0.0)
    t, vmax = sim.loop.t, sim.loop.vmax
    for _ in range(5):  # compiled
        t, vmax, _, _ = _advance(sim, t, vmax, timers)
    profile = cProfile.Profile()
    iterations = []
    products = 0
    solves = 0
    candidates = {"full": 0, "near": 0}
    started = time.perf_counter()
    profile.enable()
    for _ in range(steps):
        t, vmax, it, _ = _advance(sim, t, vmax, timers)
        iterations.append(it)
        for report in sim.method.solves():
            products += report.iterations + SOLVE_EXTRA_PASSES
            solves += 1
        candidates["full"] += sim.index.shape[0]
        candidates["near"] += sim.near_index.shape[0]
    profile.disable()
    elapsed = time.perf_counter() - started
    base = {"table": "kernel", "method": method, "l0": l0, "t": spec["t"], "steps": steps,
            "threads": numba.get_num_threads()}  # fmt: skip
    records = [
        {
            **base,
            "kernel": "step",
            "calls_per_step": 1.0,
            "ms_per_step": 1e3 * elapsed / steps,
            "share": 1.0,
            "pressure_iterations_per_step": float(np.mean(iterations)),
        }
    ]
    stats = pstats.Stats(profile).stats
    rows = []
    for (filename, _, name), (_, calls, tottime, _, _) in stats.items():
        if _compiled_kernel(filename, name):
            rows.append((tottime, name, calls))
    for tottime, name, calls in sorted(rows, reverse=True):
        records.append(
            {
                **base,
                "kernel": name,
                "calls_per_step": calls / steps,
                "ms_per_step": 1e3 * tottime / steps,
                "share": tottime / elapsed,
            }
        )
    candidates = {key: value / steps for key, value in candidates.items()}
    product = _product_timing(sim)
    records.append(pass_record(records, solves / steps, products / steps, candidates, product))
    return records


def _passes_line(record):
    return (
        f"{record['method']:10s} {record['l0'] * 1e3:5.2f} mm passes/step: "
        f"{record['full_list_passes']:.1f} full list + {record['near_list_passes']:.1f} near "
        f"list + {record['search_passes']:.1f} search + {record['matrix_passes']:.1f} matrix "
        f"({record['solves_per_step']:.0f} solves) + {record['coarse_passes']:.1f} A Z = "
        f"{record['passes']:.1f}; pairs {record['pair_ns_per_candidate']:.2f} ns/candidate "
        f"(lists of {record['candidates_full']:.0f} and {record['candidates_near']:.0f}); product "
        f"{record['product_ns_per_entry']:.2f} ns/entry; step {record['step_ms']:.2f} ms"
        + (f"; unclassified: {', '.join(record['unclassified'])}" if record["unclassified"] else "")
    )


def _kernel_line(record):
    extra = (
        f", {record['pressure_iterations_per_step']:.1f} iterations"
        if record["kernel"] == "step"
        else ""
    )
    return (
        f"{record['method']:10s} {record['l0'] * 1e3:5.2f} mm {record['kernel']:28s} "
        f"{record['calls_per_step']:5.2f} calls/step {record['ms_per_step']:7.3f} ms/step "
        f"{100 * record['share']:5.1f} %{extra}"
    )


def _product_line(record):
    return (
        f"{record['l0'] * 1e3:5.2f} mm t={record['t']:g} s {record['threads']} thread(s): "
        f"{record['rows']} rows, {record['entries_per_row']:.1f} entries/row + "
        f"{record['az_entries']} A Z; deflated {record['deflated_ns_per_entry']:.2f} ns/entry "
        f"({record['deflated_ns_per_extended_entry']:.2f} per extended entry), Jacobi "
        f"{record['jacobi_ns_per_entry']:.2f} ns/entry"
    )


def _solver_line(record):
    if record["table"] == "solver":
        return (
            f"{record['pressure_solver']:11s} l0={record['l0'] * 1000:g} mm t={record['t']:g} s "
            f"{record['particles']} particles {record['threads']} thr: set-up "
            f"{record['setup_ms']:7.2f} ms + solve {record['solve_ms']:7.2f} ms = "
            f"{record['pressure_ms']:7.2f} ms/step ({record['relative_cost']:.2f}x), "
            f"{record['iterations_per_step']:6.1f} it/step, "
            f"residual <= {record['max_residual']:.1e}"
        )
    return (
        f"tolerance {record['method']:8s} {record['run']:>9s} "
        f"({record['tolerance']:g}, {record['threads']} thr): "
        f"{record['probe']} change, same state: max {100 * record['same_state_max']:6.3f} % "
        f"RMS {100 * record['same_state_rms']:6.3f} % of peak; history: max "
        f"{100 * record['history_max']:6.2f} % RMS {100 * record['history_rms']:6.2f} %; "
        f"{record['iterations_per_step']:5.1f} it/step, {record['wall_time_s']:.1f} s"
    )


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
    if args.solvers:
        numba.set_num_threads(max(threads))
        records = compare_solvers()
        for method in METHODS:
            records += tolerance_effect({"method": method})
        for record in records:
            print(json.dumps(record) if args.json else _solver_line(record), flush=True)
        return 0
    if getattr(args, "kernels", False):
        numba.set_num_threads(max(threads))
        spacings = PRODUCT_STATE["spacings"][:1] if args.quick else PRODUCT_STATE["spacings"]
        for l0 in spacings:
            for method in METHODS:
                for record in kernel_records(l0, method):
                    line = _passes_line if record["table"] == "passes" else _kernel_line
                    print(json.dumps(record) if args.json else line(record), flush=True)
        return 0
    if getattr(args, "products", False):
        spacings = PRODUCT_STATE["spacings"][:1] if args.quick else PRODUCT_STATE["spacings"]
        for l0 in spacings:
            for record in product_records(l0, threads):
                print(json.dumps(record) if args.json else _product_line(record), flush=True)
        return 0
    repeats = args.repeats if args.repeats else (2 if args.quick else 3)
    for method in METHODS:  # warm-up: compile every kernel of every method
        measure(0.01, method, steps=5, repeats=1, solver=args.solver)
    for l0 in SPACINGS["quick" if args.quick else "full"]:
        if args.interleave:
            for n in threads:
                numba.set_num_threads(n)
                for record in measure_interleaved(l0, METHODS, repeats=repeats, solver=args.solver):
                    print(json.dumps(record) if args.json else _line(record), flush=True)
            continue
        for method in METHODS:
            for n in threads:
                numba.set_num_threads(n)
                record = measure(l0, method, repeats=repeats, solver=args.solver)
                print(json.dumps(record) if args.json else _line(record), flush=True)
    sys.stdout.flush()
    return 0
