# Impact tables and load statistics (study.loads, issue 37): every impact of every run as a CSV
# per run and per ensemble, the distributions fitted to the pooled impacts of the irregular-sea
# case with their return levels, and the SPHERIC 10 peaks against the measured repetitions.

rule impact_tables:
    input:
        runs=run_files("run.nc", ENSEMBLES, IMPACT_KINDS),
    output:
        tables=directory("reports/data/impact_tables"),
        index="reports/data/impact_index.csv",
    params:
        identities=impact_identities(),
        declustering_periods=LOADS.get("declustering_periods", 0.25),
    # the tables, the fits and their figures are the chain that ends the study once the last
    # run is in: ahead of the other figures (a 2-thread job waits until both cores are free)
    priority: TAIL_PRIORITY
    log:
        "reports/logs/impact_tables.log",
    script:
        "../scripts/impact_tables.py"


rule load_statistics:
    input:
        index="reports/data/impact_index.csv",
        tables="reports/data/impact_tables",
        members="reports/data/members.csv",
    output:
        fits="reports/data/load_fits.csv",
        curves="reports/data/load_exceedance.csv",
        empirical="reports/data/load_empirical.csv",
        measured="reports/data/spheric10_measured_tests.csv",
    params:
        case=LOAD_CASE,
        rolling=ROLLING_CASES[0] if ROLLING_CASES else None,
        settings=LOADS,
    # one thread: the groups take 3-4 s each since the compiled objectives, and a 2-thread job
    # waited 27 s for both cores while the other figures took turns on the free one (fresh
    # clone, 2026-12-24); with `threads: 2` the groups run on two processes
    threads: 1
    priority: TAIL_PRIORITY
    log:
        "reports/logs/load_statistics.log",
    script:
        "../scripts/load_statistics.py"


rule impact_exceedance_figure:
    input:
        fits="reports/data/load_fits.csv",
        curves="reports/data/load_exceedance.csv",
        empirical="reports/data/load_empirical.csv",
    output:
        **figure_outputs("impact_exceedance", "../report/impact_exceedance.rst", "Loads"),
    params:
        case=LOAD_CASE,
        settings=LOADS,
    priority: TAIL_PRIORITY
    log:
        "reports/logs/impact_exceedance_figure.log",
    script:
        "../scripts/impact_exceedance_figure.py"


rule spheric10_qq_figure:
    input:
        members="reports/data/members.csv",
        measured="reports/data/spheric10_measured_tests.csv",
    output:
        **figure_outputs("spheric10_qq", "../report/spheric10_qq.rst", "Loads"),
    params:
        case=ROLLING_CASES[0] if ROLLING_CASES else None,
    priority: TAIL_PRIORITY
    log:
        "reports/logs/spheric10_qq_figure.log",
    script:
        "../scripts/spheric10_qq_figure.py"


rule spheric10_measured_fits:
    # the measured repetitions' own fits, as `python -m solver.analysis.loads --measured
    # spheric10` prints them (no run needed: first, beside the longest solver job, not at the
    # end where the jobs that wait for every run queue behind it)
    priority: FIRST_PRIORITY
    output:
        "reports/data/spheric10_measured_fits.csv",
    params:
        settings=LOADS,
    log:
        "reports/logs/spheric10_measured_fits.log",
    script:
        "../scripts/spheric10_measured_fits.py"
