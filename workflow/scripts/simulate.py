"""Run one (case, method, spacing) of the study: set the threads, run the solver, write netCDF,
then summarise the run (status, cost, case and stability metrics, per-period peaks, load
statistics and the phase-averaged pressure).

An unstable run (the solver's guards stopped it) is written like any other and the job
succeeds; its ``status`` attribute says why and when. Any exception fails the job.

Kill safety: the run checkpoints itself every ``checkpoint_interval`` seconds of wall time
(study config, default 60; 0 = never) to ``run.nc.checkpoint`` beside its outputs (not a
declared output, so Snakemake leaves it alone when it reruns an incomplete job).  A rerun after
``kill -9`` resumes from it when it holds the same scene, losing at most one interval; it is
removed once the outputs are written.
"""

import numba

numba.set_num_threads(min(snakemake.threads, numba.config.NUMBA_NUM_THREADS))  # noqa: F821

import json  # noqa: E402
from pathlib import Path  # noqa: E402

import xarray as xr  # noqa: E402

import study  # noqa: E402
from solver.output import (  # noqa: E402
    read_checkpoint,
    split_snapshots,
    write_checkpoint,
    write_netcdf,
)
from solver.scene import load_scene, scene_json  # noqa: E402
from solver.simulation import Simulation  # noqa: E402

sm = snakemake  # noqa: F821
case, method, l0 = sm.params.case, sm.wildcards.method, float(sm.wildcards.l0)
with open(sm.log[0], "w", encoding="utf-8") as log:
    overrides = study.run_overrides(case, method, l0)
    print(f"scene {case['scene']} overrides {overrides}", file=log, flush=True)
    print(f"numba threads {numba.get_num_threads()}", file=log, flush=True)
    scene = load_scene(case["scene"], overrides)
    checkpoint = Path(f"{sm.output.run}.checkpoint")
    sim = None
    if checkpoint.exists():
        try:
            sim = read_checkpoint(checkpoint)
        except Exception as error:  # a checkpoint of another version: start afresh
            print(f"checkpoint {checkpoint} unreadable ({error}); starting afresh", file=log)
        if sim is not None and scene_json(sim.scene) != scene_json(scene):
            print(f"checkpoint {checkpoint} holds another scene; starting afresh", file=log)
            sim = None
        if sim is not None:
            print(f"resuming from {checkpoint} at t = {sim.loop.t:.4f} s", file=log, flush=True)
    if sim is None:
        sim = Simulation(scene)
    interval = float(sm.params.checkpoint_interval)
    recorder = sim.run(
        checkpoint=(lambda state: write_checkpoint(state, checkpoint)) if interval > 0 else None,
        checkpoint_interval=interval,
    )
    ds = recorder.to_dataset()
    series, snapshots = split_snapshots(ds)
    if snapshots is None:  # no snapshot asked for (or reached): an empty file with the attrs
        snapshots = xr.Dataset(attrs=dict(series.attrs))
    write_netcdf(snapshots, sm.output.particles)
    write_netcdf(series, sm.output.run)
    checkpoint.unlink(missing_ok=True)
    print(f"status: {ds.attrs['status']}; {ds.attrs['steps']} steps", file=log, flush=True)
    summary = study.summarise(series, sm.wildcards.case, case, l0)
    study.period_table_of_case(series, case).to_csv(sm.output.periods, index=False)
    study.run_statistics(series, case).to_csv(sm.output.statistics, index=False)
    study.phase_average_of_case(series, case).to_csv(sm.output.phase_average, index=False)
    print(json.dumps(summary, indent=1), file=log)
with open(sm.output.summary, "w", encoding="utf-8") as stream:
    json.dump(summary, stream, indent=1)
