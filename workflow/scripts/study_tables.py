"""Collect the per-run summaries into the study tables (reports/data/*.csv)."""

import json

from solver.analysis import study

sm = snakemake  # noqa: F821
summaries = []
for path, benchmark in zip(sm.input.summaries, sm.input.benchmarks, strict=True):
    with open(path, encoding="utf-8") as stream:
        summaries.append(study.add_benchmark(json.load(stream), benchmark))
convergence_runs = [s for s in summaries if s["case"] in sm.params.convergence_cases]
stability_runs = [s for s in summaries if s["case"] not in sm.params.convergence_cases]
# the finest spacing of every convergence case joins the stability table
finest = {}
for s in convergence_runs:
    key = (s["case"], s["method"])
    if key not in finest or s["l0_mm"] < finest[key]["l0_mm"]:
        finest[key] = s
with open(sm.log[0], "w", encoding="utf-8") as log:
    study.runs_table(summaries).to_csv(sm.output.runs, index=False)
    metrics = study.metrics_long(convergence_runs)
    metrics.to_csv(sm.output.metrics, index=False)
    convergence = study.convergence_table(metrics)
    convergence.to_csv(sm.output.convergence, index=False)
    study.work_precision_table(convergence_runs, convergence).to_csv(
        sm.output.work_precision, index=False
    )
    study.stability_table(stability_runs + list(finest.values())).to_csv(
        sm.output.stability, index=False
    )
    print(f"{len(summaries)} runs collected", file=log)
