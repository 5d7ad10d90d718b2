"""Q-Q plot of the simulated SPHERIC 10 impact peaks against the measured repetitions
(study.plots.spheric10_qq)."""

import pandas as pd

from solver.analysis import experiments, impacts
from study import plots

sm = snakemake  # noqa: F821
members = pd.read_csv(sm.input.members)
simulated = (
    impacts.member_impacts(members, sm.params.case)
    if sm.params.case
    else pd.DataFrame(columns=impacts.MEMBER_IMPACT_COLUMNS)
)
plots.spheric10_qq(
    simulated, experiments.spheric10_measured_peaks(), sm.output.png.removesuffix(".png")
)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(simulated)} member impacts of {sm.params.case}", file=log)
