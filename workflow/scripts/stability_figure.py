"""Stability study figure from reports/data/stability.csv and the stability runs."""

import pandas as pd

from study import plots

sm = snakemake  # noqa: F821
plots.stability_figure(
    pd.read_csv(sm.input.table), sm.input.runs, sm.output.png.removesuffix(".png")
)
