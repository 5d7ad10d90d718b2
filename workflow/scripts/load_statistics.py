"""The load statistics of the study (study.loads): the fits to the pooled impacts of the
irregular-sea case per method and spacing, with their return levels (reports/data/load_fits.csv),
the exceedance curves and the empirical points the exceedance figure draws, and the SPHERIC 10
member peaks against the measured repetitions (reports/data/spheric10_measured_tests.csv)."""

from pathlib import Path

import numpy as np
import pandas as pd

from solver.analysis import experiments, impacts
from study import loads

sm = snakemake  # noqa: F821
settings = dict(sm.params.settings)
index = pd.read_csv(sm.input.index)
folder = Path(sm.input.tables)
fits, curves, empirical = [], [], []
log_lines = []
if sm.params.case:
    mine = index[index["ensemble"] == sm.params.case]
    for (method, l0), runs in mine.groupby(["method", "l0_mm"]):
        label = f"{l0:g}"
        table = pd.read_csv(folder / sm.params.case / method / f"l0_{label}_ensemble.csv")
        peaks = loads.pooled_peaks(table)
        seconds = float(
            ((runs["end_time_s"] - runs["ramp_end_s"]).clip(lower=0) * runs["probes"]).sum()
        )
        identity = {
            "case": sm.params.case,
            "method": method,
            "l0_mm": float(l0),
            "members": int(len(runs)),
            "impacts": int(peaks.size),
            "exposure_s": seconds,
            "impact_rate_per_s": peaks.size / seconds if seconds > 0 else np.nan,
        }
        log_lines.append(f"{method} {label} mm: {peaks.size} impacts in {seconds:.0f} s")
        if peaks.size < 20 or seconds <= 0:
            fits.append(pd.DataFrame([identity]))
            continue
        rate = identity["impact_rate_per_s"]
        fitted = loads.family_fits(peaks, settings)
        fits.append(loads.fit_rows(peaks, rate, settings, fitted).assign(**identity))
        longest = max(settings.get("return_periods_h", [1, 3])) * loads.SECONDS_PER_HOUR
        points, lines = loads.exceedance_curves(peaks, fitted, 1.0 / (rate * longest))
        empirical.append(points.assign(method=method, l0_mm=float(l0)))
        curves.append(lines.assign(method=method, l0_mm=float(l0)))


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
