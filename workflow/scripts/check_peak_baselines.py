"""Fail, with a readable table, when a sloshing peak moved beyond its tolerance."""

import pandas as pd

from solver.analysis import study

sm = snakemake  # noqa: F821
table = pd.read_csv(sm.input[0])
text = study.regression_report(table)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(text, file=log)
if len(table) and table["moved"].astype(bool).any():
    raise SystemExit(
        f"peak-timing regression: {int(table['moved'].astype(bool).sum())} quantities moved "
        f"beyond tolerance (run `snakemake update_baselines` if the change is intended):\n{text}"
    )
with open(sm.output[0], "w", encoding="utf-8") as stream:
    print(text, file=stream)
