"""Fig. 1 style dam-break figure from the run files."""

from study import plots

sm = snakemake  # noqa: F821
plots.fig1_dambreak(sm.input.runs, sm.input.particles, sm.output.png.removesuffix(".png"))
