"""Regression tier: the statistical regression check on a realization that no baseline was made
from. The quick study's T = 1.3 s sloshing run (original method, l0 = 10 mm, 12 forcing
periods) is run on 2 numba threads (the study and its baselines use 1) with a start
perturbation of seed 4242 (the study's members use seeds 1, 2, ..., the baseline ensembles
1001-1008), and its period statistics must stay inside the committed baseline bands
(data/baselines/statistics.csv) with the study's own k and floors.

The slow tier (tests/test_regression_sensitivity.py) shows the other direction: changes of the
physics leave the bands.

After an intended change: ``snakemake -j2 update_baselines --config study=quick`` and commit
data/baselines/statistics.csv.
"""

from pathlib import Path

import numba
import pandas as pd
import yaml

import study
from solver.analysis import statistics
from solver.simulation import run

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
QUICK = CONFIG["variants"]["quick"]
BASELINE = ROOT / "data" / "baselines" / "statistics.csv"
CASE_NAME, METHOD, L0_MM = "sloshing_T1.3", "original", 10
#: a member seed outside the study's members and the baseline ensembles
OUTSIDE_SEED = 4242


def ensemble_of(cases, method, l0_mm, threads):
    """:func:`statistics.ensemble_table` of runs of ``cases`` (case specs with ``member``)."""
    before = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        summaries, stats = [], []
        for name, case in cases.items():
            ds = run(study.build_scene(case, method, l0_mm))
            summaries.append(study.summarise(ds, name, case, l0_mm))
            stats.append(study.run_statistics(ds, case))
    finally:
        numba.set_num_threads(before)
    return statistics.ensemble_table(study.member_table(summaries, stats))


def compare(ensemble):
    rule = QUICK["regression"]
    baseline = pd.read_csv(BASELINE, dtype={"fingerprint": str})
    return statistics.compare_bands(
        ensemble, baseline, rule["k"], rule["floors"], rule["statistics"]
    )


def test_an_outside_seed_on_two_threads_stays_inside_the_bands():
    case = {**QUICK["cases"][CASE_NAME], "member": OUTSIDE_SEED, "ensemble": CASE_NAME}
    assert QUICK["regression"]["cases"][CASE_NAME] == L0_MM
    table = compare(ensemble_of({f"{CASE_NAME}_member{OUTSIDE_SEED}": case}, METHOD, L0_MM, 2))
    rule = QUICK["regression"]
    assert len(table) == 4, table  # the four sloshing statistics of the config were compared
    assert not table["moved"].any(), statistics.band_report(table, rule["k"], rule["floors"])
