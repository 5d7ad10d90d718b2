"""Peak-timing regression on a coarse run: the quick study's T = 1.3 s sloshing run (original
method, l0 = 10 mm) against its committed baseline rows in data/baselines/peaks_quick.csv, with
the workflow's own functions and tolerances, so CI catches a drift in peak timing.

After an intended change: ``snakemake -j2 --config study=quick`` then
``snakemake update_baselines --config study=quick`` and commit the baseline file.
"""

from pathlib import Path

import numba
import pandas as pd
import yaml

from solver.analysis import study
from solver.simulation import run

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
QUICK = CONFIG["variants"]["quick"]
CASE_NAME, METHOD, L0_MM = "sloshing_T1.3", "original", 10


def test_coarse_sloshing_peaks_match_baseline():
    case = QUICK["cases"][CASE_NAME]
    assert L0_MM in case["spacings_mm"]
    baseline = pd.read_csv(ROOT / "data" / "baselines" / "peaks_quick.csv")
    baseline = baseline[
        (baseline["case"] == CASE_NAME)
        & (baseline["method"] == METHOD)
        & (baseline["l0_mm"] == L0_MM)
    ]
    assert len(baseline) >= 1 and baseline["period_index"].notna().all()
    threads = numba.get_num_threads()
    numba.set_num_threads(QUICK["threads"])  # as in the study: results depend on it slightly
    try:
        ds = run(study.build_scene(case, METHOD, L0_MM))
    finally:
        numba.set_num_threads(threads)
    summary = study.summarise(ds, CASE_NAME, case, L0_MM)
    current = study.peak_baseline_rows(summary, study.period_table_of_case(ds, case))
    table = study.compare_peaks(
        current,
        baseline,
        QUICK["regression"]["phase_tolerance"],
        QUICK["regression"]["pressure_tolerance"],
    )
    assert len(table) and not table["moved"].any(), study.regression_report(table)
