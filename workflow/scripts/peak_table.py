"""Per-period peaks of every sloshing run and member (reports/data/peaks.csv)."""

import json

import pandas as pd

import study

sm = snakemake  # noqa: F821
tables = []
for summary_path, periods_path in zip(sm.input.summaries, sm.input.periods, strict=True):
    with open(summary_path, encoding="utf-8") as stream:
        summary = json.load(stream)
    tables.append(study.period_rows(summary, pd.read_csv(periods_path)))
table = pd.concat(tables, ignore_index=True)
table.to_csv(sm.output[0], index=False, float_format="%.6g")
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(table)} rows from {len(tables)} runs", file=log)
