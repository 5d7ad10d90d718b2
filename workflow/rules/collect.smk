# Study tables from the per-run summaries and statistics: runs, members, ensemble statistics,
# convergence, error against run time, stability, performance.


rule study_tables:
    input:
        summaries=run_files("summary.json"),
        benchmarks=run_files("benchmark.tsv"),
        statistics=run_files("statistics.csv"),
    output:
        runs="reports/data/runs.csv",
        members="reports/data/members.csv",
        ensemble="reports/data/ensemble.csv",
        impacts="reports/data/impacts.csv",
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
    # members.csv feeds the load statistics: on the chain that ends the study (common.smk)
    priority: TAIL_PRIORITY
    log:
        "reports/logs/study_tables.log",
    script:
        "../scripts/study_tables.py"
