"""The report's headline (study.headline, issue 35): findings as sentences carrying the
study's numbers, and every check with a tolerance given PASS or FAIL, on synthetic study
tables with known values."""

import math
import re

import numpy as np
import pandas as pd
import pytest

from study import headline

VARIANT = {
    "methods": ["original", "subflow", "stabilised"],
    "measured_case": "measured",
    "cases": {
        "hydrostatic": {
            "scene": "hydrostatic",
            "kind": "hydrostatic",
            "probe": "d250",
            "spacings_mm": [20, 10],
            "end": 1.0,
        },
        "dambreak": {"scene": "dambreak", "kind": "dambreak", "probe": "P1", "spacings_mm": [5]},
        "measured": {
            "scene": "sloshing_T1.3",
            "kind": "sloshing",
            "probe": "P1_left",
            "spacings_mm": [6],
            "periods": 18,
        },
    },
}


def _row(case, method, l0, statistic, median, completed=1, spread=math.nan):
    return {
        "case": case,
        "method": method,
        "l0_mm": float(l0),
        "statistic": statistic,
        "members": completed,
        "completed": completed,
        "median": median,
        "p10": median,
        "p90": median,
        "spread": spread,
    }


def _tables():
    rows = []
    for method, error, speed in (
        ("original", 0.023, 0.02),
        ("subflow", 0.015, 0.01),
        ("stabilised", 0.099, 0.2),
    ):
        rows.append(_row("hydrostatic", method, 10, "hydrostatic_error", error))
        rows.append(_row("hydrostatic", method, 10, "final_max_speed", speed))
    for method, front, noise, impulse in (
        ("original", 0.30, 90.0, 400.0),
        ("subflow", 0.31, 20.0, 380.0),
        ("stabilised", 0.50, 60.0, 410.0),
    ):
        rows.append(_row("dambreak", method, 5, "surge_front_rms", front))
        rows.append(_row("dambreak", method, 5, "impact_noise", noise))
        rows.append(_row("dambreak", method, 5, "impact_impulse", impulse))
    scores = {  # (impulse error, rms, wet impulse error, wet rms) per method and wall
        "original": ((-0.127, 123.0, -0.043, 170.0), (-0.12, 128.0, -0.036, 173.0)),
        "subflow": ((-0.298, 206.0, -0.21, 280.0), (-0.32, 208.0, -0.236, 291.0)),
        "stabilised": ((-0.099, 100.0, -0.011, 116.0), (-0.099, 119.0, -0.014, 128.0)),
    }
    for method, walls in scores.items():
        for wall, (ie, rms, wie, wrms) in zip(("left", "right"), walls, strict=True):
            rows.append(_row("measured", method, 6, f"measured_impulse_error_{wall}", ie, 3, 0.01))
            rows.append(_row("measured", method, 6, f"measured_rms_pressure_{wall}", rms, 3, 5.0))
            rows.append(_row("measured", method, 6, f"measured_wet_impulse_error_{wall}", wie, 3))
            rows.append(_row("measured", method, 6, f"measured_wet_rms_pressure_{wall}", wrms, 3))
    runs = pd.DataFrame(
        {
            "case": ["hydrostatic"] * 3 + ["dambreak"] * 3,
            "ensemble": ["hydrostatic"] * 3 + ["dambreak"] * 3,
            "method": ["original", "subflow", "stabilised"] * 2,
            "stable": [True, True, True, True, True, False],
        }
    )
    regression = pd.DataFrame({"case": ["dambreak", "dambreak"], "moved": [False, True]})
    return {"ensemble": pd.DataFrame(rows), "runs": runs, "regression": regression}


@pytest.fixture(scope="module")
def checks():
    return headline.checks_table(_tables(), VARIANT)


def _verdict(checks, check, method):
    rows = checks[checks["check"].str.startswith(check) & (checks["method"] == method)]
    assert len(rows) == 1, rows
    return rows.iloc[0]


def test_still_water_fails_above_two_per_cent(checks):
    assert _verdict(checks, "still water: time-mean", "stabilised")["verdict"] == "FAIL"
    assert _verdict(checks, "still water: time-mean", "original")["verdict"] == "FAIL"
    assert _verdict(checks, "still water: time-mean", "subflow")["verdict"] == "PASS"
    # 0.02 sqrt(g H) with the scene's H = 0.3 m: 0.0343 m/s
    speed = _verdict(checks, "still water: largest fluid speed", "original")
    assert speed["tolerance"] == "<= 0.0343" and speed["verdict"] == "PASS"
    assert _verdict(checks, "still water: largest fluid speed", "stabilised")["verdict"] == "FAIL"


def test_dam_break_ratios_against_the_original(checks):
    noise = _verdict(checks, "dam break: impact noise", "subflow")
    assert noise["value"] == pytest.approx(20 / 90) and noise["verdict"] == "PASS"
    assert _verdict(checks, "dam break: impact noise", "stabilised")["verdict"] == "FAIL"
    impulse = _verdict(checks, "dam break: first-impact impulse", "stabilised")
    assert impulse["value"] == pytest.approx(0.025) and impulse["tolerance"] == "within +-0.05"
    assert impulse["verdict"] == "PASS"
    sub = _verdict(checks, "dam break: first-impact impulse", "subflow")
    assert sub["value"] == pytest.approx(-0.05) and sub["verdict"] == "PASS"  # within 10 %
    assert _verdict(checks, "dam break: surge-front", "stabilised")["verdict"] == "FAIL"
    assert not (checks["method"].eq("original") & checks["check"].str.contains("noise")).any()


def test_runs_and_regression(checks):
    assert _verdict(checks, "runs of the study cases", "stabilised")["verdict"] == "FAIL"
    assert _verdict(checks, "runs of the study cases", "original")["verdict"] == "PASS"
    moved = _verdict(checks, "statistics that moved", "all")
    assert moved["value"] == 1 and moved["verdict"] == "FAIL"


def test_the_measured_trace_favours_the_smallest_rms():
    scores = headline.measured_trace_scores(_tables()["ensemble"], "measured", 6)
    assert len(scores) == 6 and set(scores["members"]) == {3}
    method, why = headline.favoured(scores)
    assert method == "stabilised"
    assert "110 Pa averaged over the two walls" in why  # (100 + 119) / 2
    assert "smallest wet-phase impulse error (1.2% in magnitude)" in why
    # when the impulse disagrees with the RMS, both are said
    scores.loc[scores["method"] == "original", "wet_impulse_error"] = 0.001
    method, why = headline.favoured(scores)
    assert method == "stabilised" and "by the wet-phase impulse error alone original" in why


def test_findings_are_sentences_with_the_study_numbers():
    from study.report_check import is_sentence_with_numbers

    sentences = headline.findings(_tables(), VARIANT)
    assert all(is_sentence_with_numbers(s) for s in sentences), sentences
    text = " ".join(sentences)
    assert "the stabilised method -9.9% / 100 Pa left (+- 1.0%)" in text
    assert "(wet phase -1.1% / 116 Pa and -1.4% / 128 Pa)" in text
    assert "3 members each" in text
    assert "The measurements favour the stabilised method for loads" in text
    # the dry-phase offset of the real trace (data/experiments/hu_kashiwagi_kishev_2004)
    assert re.search(r"\b(9|10|11)% of the measured period mean is a dry-phase offset", text)
    assert "impulse at P1: 400 Pa s (one realization) for the original MPS method" in text
    assert "0.22 for the paper's present method (P_ALE)" in text
    assert "0.099 (stabilised)" in text and "0.02 sqrt(g H) = 0.034 m/s" in text


def test_value_text_names_one_realization():
    assert headline.Value(365.0, math.nan, 1).text("{:.0f}", "Pa s") == "365 Pa s (one realization)"
    assert headline.Value(1018.0, 40.0, 4).text("{:.0f}", "Pa s") == "1018 +- 40 Pa s (4 members)"
    assert headline.Value(np.nan, np.nan, 0).text() == "not computed"


def test_peak_factors_are_geometric_means_of_the_ratio_or_its_inverse():
    comparison = pd.DataFrame(
        {
            "method": ["a", "a", "b", "b", "a"],
            "l0_mm": [10.0, 10.0, 10.0, 10.0, 20.0],
            "impact": [1, 2, 1, 2, 1],
            "median_ratio": [2.0, 0.5, 1.0, 4.0, 100.0],
        }
    )
    factors = headline.peak_factors(comparison)  # the coarser spacing left out
    assert factors["a"] == pytest.approx(2.0) and factors["b"] == pytest.approx(2.0)
    assert headline.peak_factors(pd.DataFrame()).empty


def test_throughput_checks_at_the_target_spacing():
    bench = {
        "throughput": pd.DataFrame(
            {
                "method": ["original", "subflow", "original"],
                "l0": [0.0025, 0.0025, 0.005],
                "threads": [2, 2, 2],
                "particle_steps_per_s": [1.2e6, 5.0e5, 9.0e5],
            }
        )
    }
    targets = {"original": 1.0e6, "subflow": 6.0e5}
    checks = headline.checks_table(_tables(), VARIANT, bench, targets)
    rows = checks[checks["check"].str.startswith("throughput")].set_index("method")
    assert len(rows) == 2  # the 5 mm row has no target
    assert rows.loc["original", "verdict"] == "PASS" and rows.loc["subflow", "verdict"] == "FAIL"
    assert rows.loc["subflow", "tolerance"] == ">= 6e+05"
    assert (
        headline.checks_table(_tables(), VARIANT, None, targets)["check"]
        .str.startswith("throughput")
        .sum()
        == 0
    )


def _rolling(peaks_by_method):
    """Tables and a variant with one rolling case: two members per method with the given
    impact peaks (impact 1, 2, ...)."""
    rows = [
        {
            "case": "spheric10",
            "method": method,
            "l0_mm": 10.0,
            "fingerprint": "x",
            "member": member,
            "completed": True,
            "statistic": f"impact{impact}_pressure",
            "value": peak,
        }
        for method, peaks in peaks_by_method.items()
        for member in (0, 1)
        for impact, peak in enumerate(peaks, start=1)
    ]
    tables = {**_tables(), "members": pd.DataFrame(rows)}
    variant = {
        **VARIANT,
        "cases": {"spheric10": {"scene": "spheric10_lateral_water", "kind": "rolling"}},
    }
    return tables, variant


def test_rolling_impacts_against_the_measured_repetitions():
    tables, variant = _rolling({"original": (2000.0, 8000.0), "stabilised": (3632.75, 4604.05)})
    comparison = headline.rolling_comparison(tables, variant)
    stabilised = comparison[comparison["method"] == "stabilised"].sort_values("impact")
    # the measured medians of impacts 1 and 2 themselves: ratio 1
    assert stabilised["median_ratio"].to_numpy() == pytest.approx([1.0, 1.0])
    (sentence,) = headline._rolling_sentences(tables, variant)
    assert "3.6 / 4.6 kPa for the stabilised method (ratio 1.00 / 1.00)" in sentence
    assert "medians of 2 members" in sentence and "102 measured repetitions" in sentence
    factors = headline.peak_factors(comparison)
    assert factors["stabilised"] == pytest.approx(1.0) and factors["original"] > 1.0


def test_rolling_sentence_with_an_impact_no_member_has():
    """An impact without a finite peak (no wet spell above the threshold in that roll) reads
    'none' and does not count as a member of zero: the sentence keeps 'medians of 2 members'."""
    tables, variant = _rolling({"stabilised": (3632.75, math.nan)})
    (sentence,) = headline._rolling_sentences(tables, variant)
    assert "3.6 / none kPa for the stabilised method (ratio 1.00 / -)" in sentence
    assert "medians of 2 members" in sentence and "0 members" not in sentence
