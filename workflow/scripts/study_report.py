"""Render reports/study.html and reports/study.pdf from the study tables and figures."""

from pathlib import Path

import pandas as pd

from solver.analysis import report, study
from solver.output import git_revision

sm = snakemake  # noqa: F821
tables = {
    name: pd.read_csv(getattr(sm.input, name))
    for name in ("runs", "convergence", "work_precision", "stability", "peaks", "regression")
}
figures = {Path(png).stem: png for png in sm.input.figures}
bench = report.read_bench(sm.input.bench) if sm.input.bench else None
regression_text = study.regression_report(tables["regression"])
sections = report.build_sections(
    tables, figures, sm.params.variant, sm.params.study, git_revision(), regression_text, bench
)
title = f"Sloshing MPS study ({sm.params.study})"
report.write_html(sections, title, sm.output.html)
report.write_pdf(sections, title, sm.output.pdf)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(sections)} sections -> {sm.output.html}, {sm.output.pdf}", file=log)
