# Reports: reports/study.html (self-contained) and reports/study.pdf with the same content.


rule study_report:
    input:
        runs="reports/data/runs.csv",
        members="reports/data/members.csv",
        convergence="reports/data/convergence.csv",
        work_precision="reports/data/work_precision.csv",
        stability="reports/data/stability.csv",
        peaks="reports/data/peaks.csv",
        ensemble="reports/data/ensemble.csv",
        impacts="reports/data/impacts.csv",
        regression="reports/data/regression.csv",
        # the load statistics (workflow/rules/loads.smk)
        load_fits="reports/data/load_fits.csv",
        spheric10_measured_tests="reports/data/spheric10_measured_tests.csv",
        spheric10_measured_fits="reports/data/spheric10_measured_fits.csv",
        impact_index="reports/data/impact_index.csv",
        figures=expand("reports/figures/{stem}.png", stem=FIGURES),
        animation="reports/figures/sloshing_T1.3_animation.gif",
        # the benchmark tables, in the variants that run it (config key `benchmark`)
        bench=(
            ["results/bench/bench.jsonl", "results/bench/solvers.jsonl"]
            if VARIANT.get("benchmark", False)
            else []
        ),
    output:
        html=report("reports/study.html", caption="../report/study.rst", category="Report"),
        pdf="reports/study.pdf",
        # the long tables, left out of the PDF (the HTML folds them): one CSV each
        tables=directory("reports/data/tables"),
    params:
        variant=VARIANT,
        study=STUDY,
    log:
        "reports/logs/study_report.log",
    script:
        "../scripts/study_report.py"


rule check_report:
    # the report as a reader meets it (study.report_check): the PDF's page count and text,
    # the headline's findings, every figure and linked file, the HTML in headless Chromium
    input:
        html="reports/study.html",
        pdf="reports/study.pdf",
        tables="reports/data/tables",
    output:
        "reports/data/report_check.txt",
    log:
        "reports/logs/check_report.log",
    shell:
        "python -m study.report_check {input.html} {input.pdf} > {output}.tmp 2> {log}"
        " && mv {output}.tmp {output} || (cat {output}.tmp >&2; rm -f {output}.tmp; exit 1)"
