"""Ensemble medians against spacing from reports/data/ensemble.csv; a case run at one spacing
shows its members from reports/data/members.csv (when the rule has it as input)."""

import pandas as pd

from study import plots

sm = snakemake  # noqa: F821
ensemble = pd.read_csv(sm.input.ensemble, dtype={"fingerprint": str})
members_csv = getattr(sm.input, "members", None)
members = pd.read_csv(members_csv, dtype={"fingerprint": str}) if members_csv else None
panels = plots.convergence_figure(ensemble, sm.output.png.removesuffix(".png"), members)
with open(sm.log[0], "w", encoding="utf-8") as log:
    for case, statistic, kind in panels:
        print(f"{case} {statistic}: {kind}", file=log)
