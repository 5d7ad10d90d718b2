"""Metrics against spacing from reports/data/metrics.csv."""

import pandas as pd

from solver.analysis import plots

sm = snakemake  # noqa: F821
metrics = pd.read_csv(sm.input.metrics)
plots.convergence_figure(
    metrics[metrics["metric"] != "periods_analysed"], sm.output.png.removesuffix(".png")
)
