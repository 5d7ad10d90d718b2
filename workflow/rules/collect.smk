# Study tables from the per-run summaries: runs, metrics, convergence, error against run time,
# stability, performance.


rule study_tables:
    input:
        summaries=run_files("summary.json"),
        benchmarks=run_files("benchmark.tsv"),
    output:
        runs="reports/data/runs.csv",
        metrics="reports/data/metrics.csv",
        convergence=report(
            "reports/data/convergence.csv",
            caption="../report/convergence_table.rst",
            category="Convergence",
        ),
        work_precision="reports/data/work_precision.csv",
        stability=report(
            "reports/data/stability.csv",
            caption="../report/stability_table.rst",
            category="Stability",
        ),
    params:
        convergence_cases=list(CASES),
    log:
        "reports/logs/study_tables.log",
    script:
        "../scripts/study_tables.py"
