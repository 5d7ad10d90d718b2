# Statistical regression (solver.analysis.statistics.compare_bands): the ensemble statistics of
# the regression cases (config `regression.cases`: case -> spacing) against the baseline
# ensembles in data/baselines/statistics.csv. `regression` writes the comparison (never fails);
# `check_baselines` fails with a table of what moved; `update_baselines` (run it explicitly:
# `snakemake -j2 update_baselines`) runs the baseline ensembles (`baseline_realizations`
# members, seeds from 1001) and writes their statistics into the baseline file.

BASELINE = "data/baselines/statistics.csv"
SLOSHING = {name: spec for name, spec in ENSEMBLES.items() if spec["kind"] == "sloshing"}


rule peak_table:
    # the per-period peaks of every sloshing run and member (the report's period tables)
    input:
        summaries=run_files("summary.json", SLOSHING),
        periods=run_files("periods.csv", SLOSHING),
    output:
        "reports/data/peaks.csv",
    log:
        "reports/logs/peak_table.log",
    script:
        "../scripts/peak_table.py"


rule regression:
    input:
        ensemble="reports/data/ensemble.csv",
    output:
        report(
            "reports/data/regression.csv",
            caption="../report/regression.rst",
            category="Regression",
        ),
    params:
        # read as a parameter, not an input: a new run must never rewrite the baselines
        baseline=BASELINE,
        cases=REGRESSION["cases"],
        k=REGRESSION["k"],
        floors=REGRESSION["floors"],
        statistics=REGRESSION["statistics"],
    log:
        "reports/logs/regression.log",
    script:
        "../scripts/regression.py"


rule check_baselines:
    input:
        "reports/data/regression.csv",
    output:
        "reports/data/regression_check.txt",
    params:
        k=REGRESSION["k"],
        floors=REGRESSION["floors"],
    log:
        "reports/logs/check_baselines.log",
    script:
        "../scripts/check_baselines.py"


rule baseline_ensemble:
    input:
        summaries=run_files("summary.json", BASELINE_MEMBERS),
        statistics=run_files("statistics.csv", BASELINE_MEMBERS),
    output:
        "reports/data/baseline_ensemble.csv",
    log:
        "reports/logs/baseline_ensemble.log",
    script:
        "../scripts/baseline_ensemble.py"


rule update_baselines:
    input:
        "reports/data/baseline_ensemble.csv",
    params:
        baseline=BASELINE,
    log:
        "reports/logs/update_baselines.log",
    script:
        "../scripts/update_baselines.py"
