"""Run one (case, method, spacing) of the study: run the solver to its netCDF files
(solver.runner.run_to_files), then summarise the run (status, cost, case and stability metrics,
per-period peaks, load statistics and the phase-averaged pressure).

An unstable run (the solver's guards stopped it) is written like any other and the job
succeeds; its ``status`` attribute says why and when. Any exception fails the job.

Kill safety: the run checkpoints itself every ``checkpoint_interval`` seconds of wall time
(study config, default 60; 0 = never) to ``run.nc.checkpoint`` beside its outputs (not a
declared output, so Snakemake leaves it alone when it reruns an incomplete job).  A rerun after
``kill -9`` resumes from it, losing at most one interval; a checkpoint that cannot be read or
holds another scene (the case changed since) is stale and the run starts afresh
(``stale_checkpoint="restart"``).  It is removed once the outputs are written.
"""

import json

import study
from solver.runner import run_to_files
from solver.scene import load_scene

sm = snakemake  # noqa: F821
case, method, l0 = sm.params.case, sm.wildcards.method, float(sm.wildcards.l0)
with open(sm.log[0], "w", encoding="utf-8") as log:
    overrides = study.run_overrides(case, method, l0)
    print(f"scene {case['scene']} overrides {overrides}", file=log, flush=True)
    result = run_to_files(
        load_scene(case["scene"], overrides),
        sm.output.run,
        sm.output.particles,
        checkpoint_interval=float(sm.params.checkpoint_interval),
        stale_checkpoint="restart",
        threads=sm.threads,
        log=lambda line: print(line, file=log, flush=True),
    )
    series = result.series
    summary = study.summarise(series, sm.wildcards.case, case, l0)
    study.period_table_of_case(series, case).to_csv(sm.output.periods, index=False)
    study.run_statistics(series, case).to_csv(sm.output.statistics, index=False)
    study.phase_average_of_case(series, case).to_csv(sm.output.phase_average, index=False)
    print(json.dumps(summary, indent=1), file=log)
with open(sm.output.summary, "w", encoding="utf-8") as stream:
    json.dump(summary, stream, indent=1)
