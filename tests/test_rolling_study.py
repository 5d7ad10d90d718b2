"""The study's rolling-tank case (SPHERIC test 10, issue 21): the impact rule, the run metrics
and statistics of a ``rolling`` case, and the report's impact table and section, on a
synthetic S1 record with a known answer."""

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import study
from solver.scene import load_scene
from study import report

IMPACT_TIMES = (2.40, 4.03, 5.65, 7.28)
IMPACT_PEAKS = (2300.0, 5000.0, 12000.0, 9000.0)


def _run(step=1.0e-3):
    """A run-like dataset of the SPHERIC 10 scene: S1 dry, two gentle wettings of 400 Pa in
    the first second (below rho g h = 910 Pa), then four impacts: a sharp 5 ms peak on a
    0.3 s hump of 800 Pa; the solver's time step ``step``."""
    scene = load_scene("spheric10_lateral_water")
    t = np.arange(0.0, 8.0, 5.0e-5)
    p = np.zeros_like(t)
    for centre in (0.6, 0.9):
        p += 400.0 * np.exp(-0.5 * ((t - centre) / 0.05) ** 2)
    for centre, peak in zip(IMPACT_TIMES, IMPACT_PEAKS, strict=True):
        hump = (t > centre) & (t < centre + 0.3)
        p += np.where(hump, 1200.0 * np.sin(np.pi * (t - centre) / 0.3), 0.0)
        p += (peak - 1200.0 * np.sin(np.pi * 0.01 / 0.3)) * np.exp(
            -0.5 * ((t - centre - 0.01) / 0.0025) ** 2
        )
    level = 0.093 + 0.2 * np.sin(2 * np.pi * t / 1.6365) ** 2
    return xr.Dataset(
        {
            "pressure": (("time", "probe"), p[:, None]),
            "water_level": (("time", "gauge"), np.column_stack([level, 0.5 * level])),
            "dt": ("time", np.full(t.size, step)),
        },
        coords={"time": t, "probe": ["S1"], "gauge": ["left_wall", "right_wall"]},
        attrs={"scene_json": json.dumps(scene), "status": "completed", "method": "original"},
    )


CASE = {"kind": "rolling", "probe": "S1"}


def test_impact_rule_threshold_duration_and_gap():
    rule = study.metrics.impact_rule(_run(step=2.0e-3))
    assert rule["threshold"] == pytest.approx(998.0 * 9.81 * 0.093)
    assert rule["min_duration"] == pytest.approx(4.0e-3)  # twice the longest step
    assert rule["merge_gap"] == pytest.approx(1.6365 / 4)
    assert study.metrics.impact_rule(_run(step=1.0e-4))["min_duration"] == pytest.approx(2.0e-3)


def test_rolling_metrics_and_statistics_find_the_four_impacts():
    ds = _run()
    metrics = study.case_metrics(ds, CASE)
    assert metrics["impacts_found"] == 4.0
    assert metrics["run_up_max"] == pytest.approx(0.293, abs=1e-3)
    assert metrics["roof_clearance"] == pytest.approx(0.508 - 0.293, abs=1e-3)
    stats = study.run_statistics(ds, CASE).set_index("statistic")["value"]
    for k, (centre, peak) in enumerate(zip(IMPACT_TIMES, IMPACT_PEAKS, strict=True), start=1):
        # the gentle wettings of the start are not impacts: impact 1 is the first above rho g h
        assert stats[f"impact{k}_time"] == pytest.approx(centre + 0.01, abs=1e-4)
        assert stats[f"impact{k}_pressure"] == pytest.approx(peak, rel=0.01)
        # the hump above 910 Pa carries most of the impulse: between 2/pi x 1200 x 0.3 x
        # (fraction above threshold) and the whole hump plus the peak
        assert 150.0 < stats[f"impact{k}_impulse"] < 1200.0 * 0.3 * 2 / np.pi + peak * 0.0063


def test_impact_view_one_row_per_impact_with_nan_spread_for_one_member():
    rows = []
    for member, shift in ((0, 0.0), (1, 100.0)):
        for k in (1, 2, 3, 4):
            for quantity, value in (
                ("pressure", 1000.0 * k + shift),
                ("time", 1.6 * k),
                ("impulse", 50.0),
            ):
                rows.append(("spheric10", "original", 10.0, member, f"impact{k}_{quantity}", value))
                if member == 0:
                    rows.append(("spheric10", "subflow", 10.0, 0, f"impact{k}_{quantity}", value))
    members = pd.DataFrame(
        rows, columns=["case", "method", "l0_mm", "member", "statistic", "value"]
    )
    from solver.analysis import impacts

    view = report.impact_view(impacts.impact_ensemble_table(members))
    assert len(view) == 8
    original = view[view["method"] == "original"].set_index("impact")
    assert original.loc[2, "peak_pa_mean"] == pytest.approx(2050.0)
    assert original.loc[2, "peak_pa_std"] == pytest.approx(np.std([2000.0, 2100.0], ddof=1))
    assert original.loc[2, "members"] == 2
    subflow = view[view["method"] == "subflow"]
    assert subflow["peak_pa_std"].isna().all() and (subflow["members"] == 1).all()


def test_rolling_section_says_measured_air_and_run_up():
    runs = pd.DataFrame(
        {
            "case": ["spheric10"],
            "ensemble": ["spheric10"],
            "method": ["original"],
            "l0_mm": [10.0],
            "status": ["completed"],
            "metric.run_up_max": [0.3],
            "metric.roof_clearance": [0.208],
            "metric.impacts_found": [4.0],
        }
    )
    cases = {"spheric10": {"kind": "rolling"}, "dambreak": {"kind": "dambreak"}}
    comparison = pd.DataFrame({"method": ["original"], "impact": [1], "median_ratio": [0.6]})
    section = report.rolling_section(runs, pd.DataFrame(), {}, cases, comparison)
    text = " ".join(section.paragraphs)
    assert "102 repetitions" in text and "blind" not in text
    assert "entraps air" in text and "No measured impulse exists" in text
    assert ("Impact peaks at S1 against the 102 measured repetitions", comparison) in [
        (name, table) for name, table in section.tables
    ]
    assert "208 mm below the roof" in text
    assert report.rolling_section(runs, None, {}, {"dambreak": {"kind": "dambreak"}}) is None
