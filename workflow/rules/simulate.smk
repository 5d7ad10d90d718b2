# Solver runs: one job per (case, method, spacing), which also writes the run's summary (status,
# cost, metrics: the study package), its load statistics (solver.analysis.statistics) and,
# for sloshing, its per-period peaks and phase-averaged pressure. An unstable run
# is data: the job succeeds and the netCDF's `status` says why and when the run stopped; only a
# crash fails the job.


rule simulate:
    output:
        run="results/{case}/{method}/l0_{l0}/run.nc",
        particles="results/{case}/{method}/l0_{l0}/particles.nc",
        summary="results/{case}/{method}/l0_{l0}/summary.json",
        periods="results/{case}/{method}/l0_{l0}/periods.csv",
        statistics="results/{case}/{method}/l0_{l0}/statistics.csv",
        phase_average="results/{case}/{method}/l0_{l0}/phase_average.csv",
    params:
        case=lambda wildcards: case_of(wildcards),
        checkpoint_interval=config["checkpoint_interval"],
    threads: THREADS
    priority: cost_priority
    resources:
        runtime=runtime_minutes,
        mem_mb=mem_mb,
    benchmark:
        "results/{case}/{method}/l0_{l0}/benchmark.tsv"
    log:
        "results/{case}/{method}/l0_{l0}/solver.log",
    script:
        "../scripts/simulate.py"


rule bench:
    output:
        "results/bench/bench.jsonl",
    threads: 2
    resources:
        runtime=30,
        mem_mb=4000,
    log:
        "results/bench/bench.log",
    shell:
        "python -m solver bench --quick --json > {output} 2> {log}"


rule bench_solvers:
    # the pressure-solver comparison and the tolerance study (solver.bench.compare_solvers,
    # solver.bench.tolerance_effect)
    output:
        "results/bench/solvers.jsonl",
    threads: 2
    resources:
        runtime=30,
        mem_mb=4000,
    log:
        "results/bench/solvers.log",
    shell:
        "python -m solver bench --solvers --threads {threads} --json > {output} 2> {log}"
