"""Slow tier: the statistical regression check fails for real changes of the physics.

Each change below is run as member 0 of the quick study's T = 1.3 s sloshing case (original
method, l0 = 10 mm, 12 forcing periods, 1 thread) and compared with the committed baseline
bands (data/baselines/statistics.csv) with the study's k and floors. A changed scene has
another fingerprint, and the check would refuse it for that alone ("no baseline"); here the
fingerprint is set to the baseline's, so that only the statistics decide, as they must for a
change in the code that leaves the scene as it is. What each change moved is in
docs/statistics.md.
"""

import pandas as pd
import pytest
from test_regression_bands import BASELINE, CASE_NAME, L0_MM, METHOD, QUICK, compare, ensemble_of

from solver.analysis import statistics

#: scene changes of a few per cent (the issue's list); each must leave a band
CHANGES = {
    "sway period +3 %": ["motion.period=1.339"],
    "probe 10 mm higher (one l0)": ["probes.P1_left.y=0.06"],
    # +5 % (0.063 m) is the same 6 particle rows at l0 = 10 mm: the lattice cannot represent
    # it, so the smallest fill change the run resolves, one row more, stands in for it
    "fill depth +1 particle row (+17 %)": ["fluid.blocks=[{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.07}]"],
}

#: changes the statistics do not resolve (measured, docs/statistics.md): the check passes them
NOT_RESOLVED = {
    # half a spacing: impulse -22.3 Pa s against a 30.3 Pa s band since the baselines were remade
    # after the wall fix (it moved, -38.6 against 26.5, under the first baselines)
    "probe 5 mm higher (half l0)": ["probes.P1_left.y=0.055"],
    "fill depth +5 %": ["fluid.blocks=[{x0: 0.0, y0: 0.0, x1: 0.6, y1: 0.063}]"],
    "gravity +3 %": ["gravity=10.1043"],
}


@pytest.mark.slow
@pytest.mark.parametrize("change", list(CHANGES))
def test_a_change_of_the_physics_leaves_a_band(change):
    base = QUICK["cases"][CASE_NAME]
    case = {**base, "set": list(base.get("set", [])) + CHANGES[change]}
    ensemble = ensemble_of({CASE_NAME: case}, METHOD, L0_MM, QUICK["threads"])
    table = compare(ensemble.assign(fingerprint=baseline_fingerprint(CASE_NAME, METHOD, L0_MM)))
    rule = QUICK["regression"]
    assert table["moved"].any(), statistics.band_report(table, rule["k"], rule["floors"])


def baseline_fingerprint(case, method, l0_mm):
    """The scene fingerprint of the baseline ensemble of (case, method, l0_mm)."""
    baseline = pd.read_csv(BASELINE, dtype={"fingerprint": str})
    rows = baseline[
        (baseline["case"] == case)
        & (baseline["method"] == method)
        & (baseline["l0_mm"] == float(l0_mm))
    ]
    assert rows["fingerprint"].nunique() == 1
    return rows["fingerprint"].iloc[0]
