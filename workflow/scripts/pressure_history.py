"""Probe pressure history of every method (Fig. 3, 6, 7 style) from the run files."""

from study import plots

sm = snakemake  # noqa: F821
plots.pressure_history(
    sm.input.runs,
    sm.params.probe,
    sm.output.png.removesuffix(".png"),
    sm.params.title,
    t_window=sm.params.window,
    measured_case=sm.params.measured_case,
)
