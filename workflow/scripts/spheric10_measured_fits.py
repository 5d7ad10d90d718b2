"""The fits of the 102 measured repetitions of each SPHERIC 10 impact
(solver.analysis.loads.grouped_fit_table, every family but the GPD, the study's bootstrap), as
``python -m solver.analysis.loads --measured spheric10`` prints them."""

from solver.analysis import experiments
from solver.analysis import loads as distributions
from study import loads

sm = snakemake  # noqa: F821
table = distributions.grouped_fit_table(
    experiments.spheric10_measured_peaks(), **loads.fit_options(dict(sm.params.settings))
)
table.to_csv(sm.output[0], index=False)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(table)} fits of the measured SPHERIC 10 peaks", file=log)
