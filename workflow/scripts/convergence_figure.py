"""Ensemble medians against spacing from reports/data/ensemble.csv."""

import pandas as pd

from study import plots

sm = snakemake  # noqa: F821
ensemble = pd.read_csv(sm.input.ensemble, dtype={"fingerprint": str})
plots.convergence_figure(ensemble, sm.output.png.removesuffix(".png"))
