# Peak-timing regression: the per-period peaks of the sloshing runs against the committed
# baselines data/baselines/peaks_<study>.csv. `peak_regression` writes the comparison (never
# fails); `check_peak_baselines` fails with a table of what moved; `update_baselines` (run it
# explicitly: `snakemake update_baselines`) rewrites the baseline file from the current runs.

BASELINE = f"data/baselines/peaks_{STUDY}.csv"
SLOSHING = {name: spec for name, spec in CASES.items() if spec["kind"] == "sloshing"}


rule peak_table:
    input:
        summaries=run_files("summary.json", SLOSHING),
        periods=run_files("periods.csv", SLOSHING),
    output:
        "reports/data/peaks.csv",
    log:
        "reports/logs/peak_table.log",
    script:
        "../scripts/peak_table.py"


rule peak_regression:
    input:
        peaks="reports/data/peaks.csv",
    output:
        report(
            "reports/data/peak_regression.csv",
            caption="../report/peak_regression.rst",
            category="Regression",
        ),
    params:
        # read as a parameter, not an input: a new run must never rewrite the baselines
        baseline=BASELINE,
        phase_tolerance=VARIANT["regression"]["phase_tolerance"],
        pressure_tolerance=VARIANT["regression"]["pressure_tolerance"],
    log:
        "reports/logs/peak_regression.log",
    script:
        "../scripts/peak_regression.py"


rule check_peak_baselines:
    input:
        "reports/data/peak_regression.csv",
    output:
        "reports/data/peak_check.txt",
    log:
        "reports/logs/check_peak_baselines.log",
    script:
        "../scripts/check_peak_baselines.py"


rule update_baselines:
    input:
        "reports/data/peaks.csv",
    params:
        baseline=BASELINE,
    log:
        "reports/logs/update_baselines.log",
    shell:
        "cp {input} {params.baseline} && echo 'baselines written to {params.baseline}' > {log}"
