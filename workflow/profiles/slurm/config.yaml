# SLURM profile for snakemake-executor-plugin-slurm (README.md, "Running the study on a SLURM
# cluster"):  snakemake --profile workflow/profiles/slurm --config study=full
# Per-rule resources: solver jobs take `runtime` and `mem_mb` from the workflow's cost model
# (workflow/rules/common.smk) and the study variant's `threads`; the light post-processing
# rules get the defaults below. Set your account and partition here or with
# --default-resources slurm_account=... slurm_partition=...
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  # slurm_account: my_account
  # slurm_partition: compute
  runtime: 30
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  simulate:
    cpus_per_task: 4
  bench:
    cpus_per_task: 2
    runtime: 60
set-threads:
  simulate: 4
