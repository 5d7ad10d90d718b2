"""Fail, with a readable table, when a regression statistic left its baseline band."""

import pandas as pd

from solver.analysis import statistics

sm = snakemake  # noqa: F821
table = pd.read_csv(sm.input[0])
text = statistics.band_report(table, sm.params.k, dict(sm.params.floors))
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(text, file=log)
if len(table) and table["moved"].astype(bool).any():
    raise SystemExit(
        f"statistical regression: {int(table['moved'].astype(bool).sum())} statistics left "
        f"their band (run `snakemake -j2 update_baselines` if the change is intended):\n{text}"
    )
with open(sm.output[0], "w", encoding="utf-8") as stream:
    print(text, file=stream)
