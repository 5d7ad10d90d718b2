"""Error against run time from reports/data/work_precision.csv."""

import pandas as pd

from study import plots

sm = snakemake  # noqa: F821
plots.work_precision_figure(pd.read_csv(sm.input.points), sm.output.png.removesuffix(".png"))
