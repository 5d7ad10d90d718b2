"""The ensemble statistics of the baseline members (reports/data/baseline_ensemble.csv)."""

import json

import pandas as pd

import study
from solver.analysis import statistics

sm = snakemake  # noqa: F821
summaries, run_stats = [], []
for path, stats in zip(sm.input.summaries, sm.input.statistics, strict=True):
    with open(path, encoding="utf-8") as stream:
        summaries.append(json.load(stream))
    run_stats.append(pd.read_csv(stats))
ensemble = statistics.ensemble_table(study.member_table(summaries, run_stats))
ensemble.to_csv(sm.output[0], index=False, float_format="%.6g")
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(ensemble)} statistics of {len(summaries)} baseline members", file=log)
