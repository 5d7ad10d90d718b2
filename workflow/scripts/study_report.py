"""Render reports/study.html and reports/study.pdf from the study tables and figures."""

from pathlib import Path

import pandas as pd

from solver.analysis import statistics
from solver.output import git_revision
from study import report

sm = snakemake  # noqa: F821
names = (
    "runs",
    "members",
    "ensemble",
    "impacts",
    "convergence",
    "work_precision",
    "stability",
    "peaks",
    "regression",
    "load_fits",
    "spheric10_measured_tests",
    "spheric10_measured_fits",
    "impact_index",
)
tables = {name: pd.read_csv(getattr(sm.input, name), dtype={"fingerprint": str}) for name in names}
figures = {Path(png).stem: png for png in sm.input.figures}
bench = report.read_bench(sm.input.bench) if sm.input.bench else None
rule = sm.params.variant["regression"]
regression_text = statistics.band_report(tables["regression"], rule["k"], rule["floors"])
animations = {Path(sm.input.animation).stem: sm.input.animation}
sections = report.build_sections(
    tables,
    figures,
    sm.params.variant,
    sm.params.study,
    git_revision(),
    regression_text,
    bench,
    animations,
)
title = f"Sloshing MPS study ({sm.params.study})"
written = report.write_tables(sections, Path(sm.output.html).parent)
report.write_html(sections, title, sm.output.html)
report.write_pdf(sections, title, sm.output.pdf)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(sections)} sections -> {sm.output.html}, {sm.output.pdf}", file=log)
    print(f"{len(written)} long tables -> {sm.output.tables}", file=log)
