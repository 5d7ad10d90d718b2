"""The rolling tank (SPHERIC test 10) against the benchmark's measured impact peaks: the sensor
record, the peaks of the first four impacts beside the 102 measured repetitions, the impulse."""

import pandas as pd

from study import plots

sm = snakemake  # noqa: F821
# the member table (every member's impacts); a rule without it (a workflow parsed before the
# input was added) draws the members of the run files instead
members = getattr(sm.input, "members", None)
plots.rolling_impacts(
    sm.input.runs,
    pd.read_csv(sm.input.impacts),
    sm.params.probe,
    sm.output.png.removesuffix(".png"),
    sm.params.title,
    members=pd.read_csv(members) if members else None,
)
