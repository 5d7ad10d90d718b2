# Figures: PNG and PDF, each with the CSV it was drawn from, under reports/figures/.


FIGURES = [
    "fig1_dambreak",
    "fig3_dambreak_pressure",
    "fig5_sloshing_T1.3_snapshots",
    "fig6_sloshing_T1.3_pressure",
    "fig7_sloshing_T1.7_pressure",
    "spheric10_impacts",
    "convergence",
    "work_precision",
    "stability",
    # workflow/rules/loads.smk
    "impact_exceedance",
    "spheric10_qq",
]


rule fig1_dambreak:
    input:
        runs=case_runs("dambreak", "run.nc"),
        particles=case_runs("dambreak", "particles.nc", finest("dambreak")),
    output:
        **figure_outputs("fig1_dambreak", "../report/fig1.rst", "Dam break"),
    log:
        "reports/logs/fig1_dambreak.log",
    script:
        "../scripts/fig1_dambreak.py"


rule fig3_dambreak_pressure:
    input:
        runs=case_runs("dambreak", "run.nc", finest("dambreak"), members=True),
    output:
        **figure_outputs("fig3_dambreak_pressure", "../report/fig3.rst", "Dam break"),
    params:
        probe=CASES["dambreak"]["probe"],
        title="Dam break: P1 pressure, original, present and stabilised (Fig. 3 style)",
        window=None,
        measured_case=None,
    log:
        "reports/logs/fig3_dambreak_pressure.log",
    script:
        "../scripts/pressure_history.py"


rule fig5_snapshots:
    input:
        particles=case_runs("sloshing_T1.3", "particles.nc", finest("sloshing_T1.3")),
    output:
        **figure_outputs("fig5_sloshing_T1.3_snapshots", "../report/fig5.rst", "Sloshing"),
    params:
        title="Sloshing T = 1.3 s: particles over one period after the ramp (Fig. 5 style)",
    log:
        "reports/logs/fig5_snapshots.log",
    script:
        "../scripts/fig5_snapshots.py"


rule fig6_sloshing_T13:
    input:
        runs=case_runs(MEASURED_CASE, "run.nc", finest(MEASURED_CASE)),
    output:
        **figure_outputs("fig6_sloshing_T1.3_pressure", "../report/fig6.rst", "Sloshing"),
    params:
        title=(
            f"Sloshing T = 1.3 s: P1 against the measured trace, original, present and stabilised "
            f"(Fig. 6 style; case {MEASURED_CASE})"
        ),
        measured_case=CASES[MEASURED_CASE]["scene"],
    log:
        "reports/logs/fig6_sloshing_T13.log",
    script:
        "../scripts/fig6_measured.py"


rule fig7_sloshing_T17:
    input:
        runs=case_runs("sloshing_T1.7", "run.nc", finest("sloshing_T1.7"), members=True),
    output:
        **figure_outputs("fig7_sloshing_T1.7_pressure", "../report/fig7.rst", "Sloshing"),
    params:
        probe=CASES["sloshing_T1.7"]["probe"],
        title="Sloshing T = 1.7 s: P1 pressure, original, present and stabilised (Fig. 7 style)",
        window=None,
        measured_case="sloshing_T1.7",
    log:
        "reports/logs/fig7_sloshing_T17.log",
    script:
        "../scripts/pressure_history.py"


rule spheric10_figure:
    input:
        runs=case_runs("spheric10", "run.nc", finest("spheric10")),
        impacts="reports/data/impacts.csv",
        members="reports/data/members.csv",
    output:
        **figure_outputs("spheric10_impacts", "../report/spheric10.rst", "Rolling tank"),
    params:
        probe=CASES["spheric10"]["probe"],
        title=(
            "SPHERIC test 10, lateral impact (measured: 102 repetitions): S1, original, "
            "present and stabilised"
        ),
    log:
        "reports/logs/spheric10_figure.log",
    script:
        "../scripts/rolling_figure.py"


rule convergence_figure:
    input:
        ensemble="reports/data/ensemble.csv",
        members="reports/data/members.csv",
    output:
        **figure_outputs("convergence", "../report/convergence.rst", "Convergence"),
    log:
        "reports/logs/convergence_figure.log",
    script:
        "../scripts/convergence_figure.py"


rule work_precision_figure:
    input:
        points="reports/data/work_precision.csv",
    output:
        **figure_outputs("work_precision", "../report/work_precision.rst", "Convergence"),
    log:
        "reports/logs/work_precision_figure.log",
    script:
        "../scripts/work_precision_figure.py"


rule stability_figure:
    input:
        table="reports/data/stability.csv",
        runs=run_files("run.nc", STABILITY),
    output:
        **figure_outputs("stability", "../report/stability.rst", "Stability"),
    log:
        "reports/logs/stability_figure.log",
    script:
        "../scripts/stability_figure.py"
