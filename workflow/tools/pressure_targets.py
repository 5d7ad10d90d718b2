"""The measurements behind docs/stabilised.md (issue 36): a method's pressure against the targets.

    python workflow/tools/pressure_targets.py still    [--members N] [--set KEY=VALUE ...]
    python workflow/tools/pressure_targets.py dambreak [--members N] [--set KEY=VALUE ...]
    python workflow/tools/pressure_targets.py impacts  --spacings 8 6 4 [--members N] [--face D]
    python workflow/tools/pressure_targets.py measured --spacings 6 5 [--members N]
    python workflow/tools/pressure_targets.py reanalyse --out DIR    # the impacts of stored runs
    python workflow/tools/pressure_targets.py guards --out DIR       # what the guards did in them

Every run is ``method: stabilised`` with the ``--set`` overrides (the ablation switches one key);
member 0 is the exact lattice, member k a 1e-6 l0 start perturbation with seed k, as in the
study.  ``--jobs`` runs that many members side by side, one numba thread each.  Each command
prints one JSON line per run and one summary line, and appends them to ``--log``.

- ``still``: the hydrostatic column (``hydrostatic``, H = 0.3 m, l0 = H/40) and the Hu tank at
  rest (60 mm fill, 6 mm, ``motion: {kind: none}``), 3 s: the largest fluid speed after 1 s
  against 0.02 sqrt(g H), each probe's mean against rho g d, its temporal standard deviation
  against rho g H (window t >= 1 s).
- ``dambreak``: ``dambreak`` at 5 mm to 0.6 s, P1 every 1 ms; over the first-impact window of
  the original method's run of the same member (:func:`solver.analysis.peaks.first_impact`):
  the noise measure (:func:`solver.analysis.peaks.pressure_noise`, 5 ms running mean) and the
  impulse, each against the original's.
- ``impacts``: SPHERIC 10 lateral water (``spheric10_lateral_water``, to 8 s, 20 kHz) with a
  sensor face of diameter ``--face`` at S1 (``outputs.sensor_faces``): impacts 1-4 of the point
  probe and of the sensor-face record by the study's rule (``study.metrics.impact_rule``), each
  given to its roll cycle (:func:`_impacts`), per member; then per spacing the ensemble medians
  and their change between the two finest.  ``reanalyse`` does the same for the runs stored in
  ``--out``.
- ``measured``: the Hu tank at T = 1.3 s (``sloshing_T1.3``, 18 periods), scored against the
  measured trace (:func:`solver.analysis.scoring.score_run`: whole period and wet phase).
"""

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT), str(ROOT / "workflow")]

RHO, G = 1000.0, 9.81
STILL = {
    "hydrostatic": dict(
        scene="hydrostatic",
        sets=["time.end=3", "time.output_interval=0.01"],
        depth=0.3,
        probes={"d250": 0.25, "d200": 0.20, "d150": 0.15, "d100": 0.10},
    ),
    "hu_rest": dict(
        scene="sloshing_T1.3",
        sets=[
            "time.end=3",
            "resolution.l0=0.006",
            "motion={kind: none}",
            "snapshots=[]",
            "outputs={}",
            "time.output_interval=0.01",
        ],
        depth=0.06,
        probes={"P1_left": 0.01, "P1_right": 0.01},
    ),
}
DAMBREAK = ["resolution.l0=0.005", "time.end=0.6", "snapshots=[]", "time.output_interval=0.001"]


def _member(k):
    return [] if k == 0 else ["fluid.perturbation=1e-6", f"fluid.seed={k}"]


def _run(scene, sets, out=None):
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    import solver
    from solver.scene import load_scene

    t0 = time.time()
    ds = solver.run(load_scene(scene, sets))
    if out is not None:
        ds.to_netcdf(out)
    return ds, time.time() - t0


def still_member(args):
    case, k, sets = args
    spec = STILL[case]
    ds, wall = _run(spec["scene"], ["method=stabilised", *spec["sets"], *_member(k), *sets])
    late = ds.sel(time=slice(1.0, None))
    row = dict(
        command="still",
        case=case,
        member=k,
        status=ds.attrs["status"],
        wall_s=round(wall, 1),
        max_speed=float(late.max_speed.max()) if late.time.size else float("nan"),
        target=0.02 * np.sqrt(G * spec["depth"]),
    )
    for probe, d in spec["probes"].items():
        p = late.pressure.sel(probe=probe)
        row[f"{probe}_error"] = float(p.mean()) / (RHO * G * d) - 1.0
        row[f"{probe}_std"] = float(p.std()) / (RHO * G * spec["depth"])
    return row


def dambreak_member(args):
    k, sets, cache = args
    from solver.analysis import peaks

    reference = Path(cache) / f"dambreak_original_member{k}.npz"
    if not reference.exists():
        ds, _ = _run("dambreak", ["method=original", *DAMBREAK, *_member(k)])
        np.savez(reference, t=ds.time.values, p=ds.pressure.sel(probe="P1").values)
    ref = np.load(reference)
    t0, t1, _ = peaks.first_impact(ref["t"], ref["p"])
    ds, wall = _run("dambreak", ["method=stabilised", *DAMBREAK, *_member(k), *sets])
    t, p = ds.time.values, ds.pressure.sel(probe="P1").values
    inside, ref_inside = (t >= t0) & (t <= t1), (ref["t"] >= t0) & (ref["t"] <= t1)
    complete = ds.attrs["status"] == "completed"
    noise = peaks.pressure_noise(t, p, t0=t0, t1=t1) if complete else float("nan")
    return dict(
        command="dambreak",
        member=k,
        status=ds.attrs["status"],
        wall_s=round(wall, 1),
        noise_ratio=noise / peaks.pressure_noise(ref["t"], ref["p"], t0=t0, t1=t1),
        impulse_ratio=float(np.trapezoid(p[inside], t[inside]))
        / float(np.trapezoid(ref["p"][ref_inside], ref["t"][ref_inside])),
        peak_pa=float(p.max()),
    )


def _impacts(ds, variable, rate=None):
    """Peak (Pa) and impulse (Pa s) of impacts 1-4 of S1, one per roll cycle.

    The study's rule (``study.metrics.impact_rule``) finds the impacts in time order; here each
    is given to the roll cycle it falls in, so that impact k is the k-th roll of the left wall
    down whether or not a weak one reached the threshold.  The left wall is lowest at
    ``t_k = phase_time + T / 4 + k T`` (``theta = A sin(2 pi (t - phase_time) / T)``, a positive
    angle lowering the left wall); cycle k is ``[t_k - T / 2, t_k + T / 2)`` (the impacts follow
    ``t_k`` by about 0.15 s).  Of the events in one cycle the peak is the largest and the
    impulse the sum (a wet spell split at the threshold); NaN where a cycle has none.
    """
    from solver.analysis import impacts
    from study.metrics import impact_rule

    motion = json.loads(ds.attrs["scene_json"])["motion"]
    period = float(motion["period"])
    low = float(motion["phase_time"]) + period / 4.0
    series = ds[variable].sel({"probe" if variable == "pressure" else "sensor": "S1"})
    rule = impact_rule(ds)
    if rate is not None:
        rule["rate"] = rate
    table = impacts.find_impacts(ds.time.values, series.values, None, **rule)
    cycle = np.floor((table["peak_time"].to_numpy() - low) / period + 0.5).astype(int)
    peak, impulse, when = [], [], []
    for k in range(1, 5):
        mine = table[cycle == k]
        if mine.empty:
            peak.append(float("nan"))
            impulse.append(float("nan"))
            when.append(float("nan"))
            continue
        top = mine["peak_pressure"].idxmax()
        peak.append(float(mine.loc[top, "peak_pressure"]))
        when.append(float(mine.loc[top, "peak_time"]))
        impulse.append(float(mine["impulse"].sum()))
    return peak, impulse, when


def _impact_row(ds, l0_mm, k, face, wall):
    peaks_raw, impulse, when = _impacts(ds, "pressure")
    row = dict(
        command="impacts",
        l0_mm=l0_mm,
        member=k,
        status=ds.attrs["status"],
        wall_s=round(wall, 1),
        steps=int(ds.attrs["steps"]),
        face_m=face,
        peak_pa=peaks_raw,
        impulse_pa_s=impulse,
        peak_time_s=when,
    )
    if "sensor_pressure" in ds:
        row["face_peak_pa"], row["face_impulse_pa_s"], _ = _impacts(ds, "sensor_pressure")
        # the same face sampled by a 1 kHz sensor (1 ms bin means): an alternative sensor model
        row["face_peak_1khz_pa"], _, _ = _impacts(ds, "sensor_pressure", rate=1e3)
    return row


def impacts_member(args):
    l0_mm, k, face, sets, out = args
    path = Path(out) / f"spheric10_l0_{l0_mm:g}mm_member{k}.nc"
    ds, wall = _run(
        "spheric10_lateral_water",
        [
            "method=stabilised",
            f"resolution.l0={l0_mm / 1000:g}",
            f"outputs={{sensor_faces: {{S1: {face:g}}}}}",
            *_member(k),
            *sets,
        ],
        path,
    )
    return _impact_row(ds, l0_mm, k, face, wall)


def reanalyse_file(path):
    """The impact row of a stored SPHERIC 10 run (``impacts`` writes them)."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        ds = ds.load()
    faces = json.loads(ds.attrs["scene_json"])["outputs"].get("sensor_faces", {})
    member = int(Path(path).stem.rsplit("member", 1)[1])
    row = _impact_row(ds, ds.attrs["l0"] * 1e3, member, faces.get("S1"), ds.attrs["wall_time_s"])
    row["file"] = str(path)
    return row


def measured_member(args):
    l0_mm, k, sets, out = args
    from solver.analysis.experiments import find_measured_series
    from solver.analysis.scoring import score_run

    path = Path(out) / f"hu_T1.3_l0_{l0_mm:g}mm_member{k}.nc"
    ds, wall = _run(
        "sloshing_T1.3",
        [
            "method=stabilised",
            f"resolution.l0={l0_mm / 1000:g}",
            "snapshots=[]",
            *_member(k),
            *sets,
        ],
        path,
    )
    rows = score_run(ds, find_measured_series("sloshing_T1.3", "P1"))
    scores = {
        r["probe"]: {
            key: float(r[key])
            for key in ("impulse_error", "rms_pa", "wet_impulse_error", "wet_rms_pa")
        }
        for r in rows
        if r["variable"] == "pressure"
    }
    return dict(
        command="measured",
        l0_mm=l0_mm,
        member=k,
        status=ds.attrs["status"],
        wall_s=round(wall, 1),
        steps=int(ds.attrs["steps"]),
        max_speed_p99=float(np.percentile(ds.max_speed, 99)),
        scores=scores,
    )


def guards_file(path):
    """What the guards did in a stored run: status, removed, speed-capped and wall-corrected
    particles, the deepest wall penetration, the time step and the largest speed."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return dict(
            command="guards",
            file=Path(path).name,
            status=ds.attrs["status"],
            steps=int(ds.attrs["steps"]),
            removed=int(ds.removed_particles.max()),
            speed_limited=int(ds.speed_limited_particles.max()),
            wall_corrected=int(ds.wall_corrected_particles.max()),
            wall_penetration_m=float(ds.wall_penetration.max()),
            dt_min_s=float(ds.dt.min()),
            dt_median_s=float(ds.dt.median()),
            max_speed=float(ds.max_speed.max()),
            max_speed_p99=float(np.percentile(ds.max_speed, 99)),
        )


def _median_change(rows, key, impacts=(2, 3, 4)):
    """Ensemble median of ``key`` per impact and spacing, and its change between the two
    finest spacings (relative to the finest)."""
    spacings = sorted({r["l0_mm"] for r in rows}, reverse=True)
    medians = {
        s: [float(np.nanmedian([r[key][i - 1] for r in rows if r["l0_mm"] == s])) for i in impacts]
        for s in spacings
    }
    change = None
    if len(spacings) >= 2:
        a, b = medians[spacings[-2]], medians[spacings[-1]]
        change = [abs(x - y) / abs(y) for x, y in zip(a, b, strict=True)]
    return medians, change


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "command", choices=["still", "dambreak", "impacts", "measured", "reanalyse", "guards"]
    )
    parser.add_argument("--members", type=int, default=3)
    parser.add_argument("--spacings", type=float, nargs="*", default=[6.0])
    parser.add_argument("--face", type=float, default=0.005, help="sensor-face diameter (m)")
    parser.add_argument("--set", action="append", default=[], dest="sets")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="/tmp/pressure_targets")
    parser.add_argument("--log", default=None)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    members = range(args.members)
    if args.command == "still":
        work, func = [(c, k, args.sets) for c in STILL for k in members], still_member
    elif args.command == "dambreak":
        work, func = [(k, args.sets, str(out)) for k in members], dambreak_member
    elif args.command == "impacts":
        work = [(s, k, args.face, args.sets, str(out)) for s in args.spacings for k in members]
        func = impacts_member
    elif args.command == "reanalyse":
        work, func = sorted(str(p) for p in out.glob("spheric10_*.nc")), reanalyse_file
    elif args.command == "guards":
        work, func = sorted(str(p) for p in out.glob("*.nc")), guards_file
    else:
        work = [(s, k, args.sets, str(out)) for s in args.spacings for k in members]
        func = measured_member
    log = open(args.log or out / f"{args.command}.jsonl", "a", encoding="utf-8")
    rows = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for row in pool.map(func, work):
            row["sets"] = args.sets
            rows.append(row)
            line = json.dumps(row)
            print(line, flush=True)
            print(line, file=log, flush=True)
    summary = {"command": args.command, "summary": True, "sets": args.sets}
    if args.command in ("impacts", "reanalyse"):
        ok = [r for r in rows if r["status"] == "completed" and "face_peak_pa" in r]
        for key in ("impulse_pa_s", "peak_pa", "face_peak_pa", "face_peak_1khz_pa"):
            summary[key] = _median_change(ok, key)
    line = json.dumps(summary)
    print(line)
    print(line, file=log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
