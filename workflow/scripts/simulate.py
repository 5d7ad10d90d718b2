"""Run one (case, method, spacing) of the study: set the threads, run the solver, write netCDF,
then summarise the run (status, cost, case and stability metrics, per-period peaks).

An unstable run (the solver's guards stopped it) is written like any other and the job
succeeds; its ``status`` attribute says why and when. Any exception fails the job.
"""

import numba

numba.set_num_threads(min(snakemake.threads, numba.config.NUMBA_NUM_THREADS))  # noqa: F821

import json  # noqa: E402

import xarray as xr  # noqa: E402

from solver.analysis import study  # noqa: E402
from solver.output import split_snapshots, write_netcdf  # noqa: E402
from solver.scene import load_scene  # noqa: E402
from solver.simulation import run  # noqa: E402

sm = snakemake  # noqa: F821
case, method, l0 = sm.params.case, sm.wildcards.method, float(sm.wildcards.l0)
with open(sm.log[0], "w", encoding="utf-8") as log:
    overrides = study.run_overrides(case, method, l0)
    print(f"scene {case['scene']} overrides {overrides}", file=log, flush=True)
    print(f"numba threads {numba.get_num_threads()}", file=log, flush=True)
    ds = run(load_scene(case["scene"], overrides))
    series, snapshots = split_snapshots(ds)
    if snapshots is None:  # no snapshot asked for (or reached): an empty file with the attrs
        snapshots = xr.Dataset(attrs=dict(series.attrs))
    write_netcdf(snapshots, sm.output.particles)
    write_netcdf(series, sm.output.run)
    print(f"status: {ds.attrs['status']}; {ds.attrs['steps']} steps", file=log, flush=True)
    summary = study.summarise(series, sm.wildcards.case, case, l0)
    study.period_table_of_case(series, case).to_csv(sm.output.periods, index=False)
    print(json.dumps(summary, indent=1), file=log)
with open(sm.output.summary, "w", encoding="utf-8") as stream:
    json.dump(summary, stream, indent=1)
