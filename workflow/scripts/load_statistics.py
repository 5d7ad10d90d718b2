"""The load statistics of the study (study.loads): the fits to the pooled impacts of the
irregular-sea case per method and spacing, with their return levels (reports/data/load_fits.csv),
the exceedance curves and the empirical points the exceedance figure draws, and the SPHERIC 10
member peaks against the measured repetitions (reports/data/spheric10_measured_tests.csv)."""

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from solver.analysis import experiments, impacts
from study import loads

sm = snakemake  # noqa: F821
settings = dict(sm.params.settings)
index = pd.read_csv(sm.input.index)
folder = Path(sm.input.tables)
jobs = []
if sm.params.case:
    mine = index[index["ensemble"] == sm.params.case]
    for (method, l0), runs in mine.groupby(["method", "l0_mm"]):
        table = pd.read_csv(folder / sm.params.case / method / f"l0_{l0:g}_ensemble.csv")
        jobs.append((sm.params.case, method, float(l0), runs, table, settings))
# the groups are independent (their bootstraps take 3-4 s each): one process per thread
if sm.threads > 1 and len(jobs) > 1:
    with ProcessPoolExecutor(max_workers=min(sm.threads, len(jobs))) as pool:
        futures = [pool.submit(loads.group_statistics, *job) for job in jobs]
        results = [future.result() for future in futures]
else:
    results = [loads.group_statistics(*job) for job in jobs]
fits = [r["fits"] for r in results]
curves = [r["lines"] for r in results if r["lines"] is not None]
empirical = [r["points"] for r in results if r["points"] is not None]
log_lines = [r["log"] for r in results]


def _frame(parts, columns):
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=columns)


_frame(fits, ["case", "method", "l0_mm", "family"]).to_csv(sm.output.fits, index=False)
_frame(curves, ["method", "l0_mm", "family", "exceedance_probability", "level_pa"]).to_csv(
    sm.output.curves, index=False
)
_frame(empirical, ["method", "l0_mm", "peak_pa", "exceedance_probability"]).to_csv(
    sm.output.empirical, index=False
)
measured_peaks = experiments.spheric10_measured_peaks()
measured_rows = pd.DataFrame(columns=["method", "l0_mm", "impact"])
if sm.params.rolling:
    members = pd.read_csv(sm.input.members)
    simulated = impacts.member_impacts(members, sm.params.rolling)
    if len(simulated):
        measured_rows = loads.measured_comparison_rows(simulated, measured_peaks)
measured_rows.to_csv(sm.output.measured, index=False)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print("\n".join(log_lines), file=log)
    print(f"{len(measured_rows)} SPHERIC 10 comparisons", file=log)
