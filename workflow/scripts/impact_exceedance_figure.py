"""The exceedance figure of the irregular-sea case from reports/data/load_*.csv
(study.plots.impact_exceedance)."""

import pandas as pd

from study import plots

sm = snakemake  # noqa: F821
plots.impact_exceedance(
    pd.read_csv(sm.input.fits),
    pd.read_csv(sm.input.curves),
    pd.read_csv(sm.input.empirical),
    sm.output.png.removesuffix(".png"),
    sm.params.case,
    dict(sm.params.settings),
)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"exceedance figure of {sm.params.case}", file=log)
