"""Fig. 6 style: P1 of every method against the measured trace, scored over periods 13-18."""

from study import plots

sm = snakemake  # noqa: F821
plots.fig6_measured(
    sm.input.runs,
    sm.output.png.removesuffix(".png"),
    sm.params.title,
    measured_case=sm.params.measured_case,
)
