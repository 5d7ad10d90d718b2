"""Fig. 5 style sloshing snapshots from the particle files."""

from study import plots

sm = snakemake  # noqa: F821
plots.fig5_snapshots(sm.input.particles, sm.output.png.removesuffix(".png"), sm.params.title)
