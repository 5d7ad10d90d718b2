# The study workflow (README.md, "The study"): `snakemake -j2` runs the default study,
# `snakemake -j2 --config study=quick` the CI smoke study. Rules live in workflow/rules/.
from pathlib import Path


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


for rules in sorted(Path(workflow.basedir, "workflow", "rules").glob("*.smk")):
    if rules.name != "common.smk":

        include: str(rules)


rule all:
    # every run, figure, table and report of the chosen study variant, and the statistical
    # regression check against the committed baselines
    default_target: True
    input:
        "reports/study.html",
        "reports/study.pdf",
        "reports/data/regression_check.txt",
        # the report checked as a reader meets it (workflow/rules/report.smk)
        "reports/data/report_check.txt",
        # ParaView files of the snapshot runs (workflow/rules/export.smk)
        VTK,
