"""Error against run time from reports/data/work_precision.csv; the cases left out (no
positive error) are in the log, the figure's note and its CSV's ``left_out`` column."""

import pandas as pd

from study import plots

sm = snakemake  # noqa: F821
points = pd.read_csv(sm.input.points)
left_out = plots.work_precision_figure(points, sm.output.png.removesuffix(".png"))
with open(sm.log[0], "w", encoding="utf-8") as log:
    for case, reason in left_out:
        print(f"left out {case}: {reason}", file=log)
