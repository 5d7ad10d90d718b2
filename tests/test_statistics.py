"""Fast tier: period and ensemble statistics and the band check (solver.analysis.statistics),
against synthetic series and tables whose answers are known."""

import math

import numpy as np
import pandas as pd
import pytest

from solver.analysis import statistics
from solver.scene import load_scene

PERIOD = 1.3


def _impacts(periods=10, dt=0.001, jitter=None, primary=3000.0, secondary=1200.0, rng=None):
    """A sloshing-like record: per period a 20 ms primary impact at phase 0.8 and a secondary
    at phase 0.1, on a 300 Pa hydrostatic base, optionally with white noise."""
    t = np.arange(0.0, periods * PERIOD + dt / 2, dt)
    p = np.full_like(t, 300.0)
    for k in range(periods):
        for phase, height in ((0.8, primary), (0.1, secondary)):
            shift = 0.0 if jitter is None else jitter[k]
            centre = (k + phase + shift) * PERIOD
            p += height * np.exp(-0.5 * ((t - centre) / 0.01) ** 2)
    if rng is not None:
        p += rng.normal(0.0, 20.0, t.size)
    return t, p


def test_circular_median_wraps_and_ignores_nan():
    assert statistics.circular_median([0.95, 0.02, 0.05, np.nan]) == pytest.approx(0.02)
    assert statistics.circular_median([0.2, 0.3, 0.25]) == pytest.approx(0.25)
    assert np.isnan(statistics.circular_median([np.nan]))
    # the wrap does not pull the median to 0.5 as an arithmetic median would
    assert abs(statistics.wrap_phase(statistics.circular_median([0.98, 0.99, 0.01]))) < 0.03


def test_spread_is_a_standard_deviation_about_the_median():
    rng = np.random.default_rng(1)
    x = rng.normal(5.0, 2.0, 20000)
    assert statistics.spread(x) == pytest.approx(2.0, rel=0.02)
    assert statistics.spread([1.0, 2.0, 3.0]) == pytest.approx(1.0)  # sqrt((1 + 0 + 1) / 2)
    # two modes give a wide spread: a band must not be narrower than the split
    assert statistics.spread([0.0] * 5 + [1.0] * 3) > 0.5
    phases = np.mod(rng.normal(0.99, 0.01, 2000), 1.0)  # circular_median is O(n^2)
    assert statistics.spread(phases, phase=True) == pytest.approx(0.01, rel=0.05)
    assert np.isnan(statistics.spread([1.0]))


def test_period_statistics_of_a_known_record():
    t, p = _impacts(rng=np.random.default_rng(2))
    table = statistics.period_table(t, p, PERIOD, 3 * PERIOD)
    assert len(table) == 7
    stats = statistics.period_statistics(table).set_index("statistic")["value"]
    assert stats["periods_analysed"] == 7
    assert stats["primary_phase_median"] == pytest.approx(0.8, abs=0.002)
    assert stats["secondary_phase_median"] == pytest.approx(0.1, abs=0.002)
    # a 5 ms moving average of a Gaussian of sigma 10 ms lowers its peak by 1 - ~0.99
    assert stats["primary_pressure_median"] == pytest.approx(3300.0 * 0.99, rel=0.01)
    assert stats["secondary_pressure_median"] == pytest.approx(1500.0 * 0.99, rel=0.01)
    # impulse: base 300 Pa x T plus each Gaussian's sqrt(2 pi) sigma height
    expected = 300.0 * PERIOD + (3000.0 + 1200.0) * np.sqrt(2 * np.pi) * 0.01
    assert stats["impulse_median"] == pytest.approx(expected, rel=0.005)
    assert stats["impulse_p10"] <= stats["impulse_median"] <= stats["impulse_p90"]
    assert stats["impulse_mean"] == pytest.approx(expected, rel=0.005)


def test_period_median_resists_one_wild_period():
    jitter = np.zeros(12)
    jitter[5] = 0.3  # one period's primary impact arrives 0.3 periods late
    t, p = _impacts(periods=12, jitter=jitter)
    table = statistics.period_table(t, p, PERIOD, 3 * PERIOD)
    stats = statistics.period_statistics(table).set_index("statistic")["value"]
    assert stats["primary_phase_median"] == pytest.approx(0.8, abs=0.002)


def test_impact_statistics_of_a_known_impact():
    t = np.arange(0.0, 1.0, 0.001)
    p = 5000.0 * np.exp(-0.5 * ((t - 0.4) / 0.02) ** 2)
    stats = statistics.impact_statistics(t, p).set_index("statistic")["value"]
    # the 5 % threshold of a Gaussian is crossed at 0.4 - sigma sqrt(2 ln 20)
    assert stats["impact_time"] == pytest.approx(0.4 - 0.02 * np.sqrt(2 * np.log(20)), abs=1e-4)
    assert stats["impact_pressure"] == pytest.approx(5000.0, rel=0.01)
    # ... and the impulse is the Gaussian's integral between the two crossings
    inside = math.erf(np.sqrt(np.log(20.0)))
    expected = 5000.0 * np.sqrt(2 * np.pi) * 0.02 * inside
    assert stats["impact_impulse"] == pytest.approx(expected, rel=1e-3)
    dry = statistics.impact_statistics(t, np.zeros_like(t))
    assert dry["value"].isna().all()


def test_fingerprint_ignores_the_member_and_what_is_recorded_only():
    scene = load_scene("sloshing_T1.3")
    member = load_scene("sloshing_T1.3", ["fluid.perturbation=1e-6", "fluid.seed=7"])
    recording = load_scene("sloshing_T1.3", ["snapshots=[]", "outputs.wall_forces=true"])
    fingerprint = statistics.scene_fingerprint(scene)
    assert fingerprint == statistics.scene_fingerprint(member)
    assert fingerprint == statistics.scene_fingerprint(recording)
    for change in ("gravity=10.1", "probes.P1_left.y=0.051", "time.output_interval=0.002"):
        other = load_scene("sloshing_T1.3", [change])
        assert fingerprint != statistics.scene_fingerprint(other), change


def _members(values, statistic="primary_pressure_median", completed=None, fingerprint="abc"):
    n = len(values)
    return pd.DataFrame(
        {
            "case": "sloshing_T1.3",
            "method": "original",
            "l0_mm": 10.0,
            "fingerprint": fingerprint,
            "member": np.arange(n),
            "completed": [True] * n if completed is None else completed,
            "statistic": statistic,
            "value": values,
        }
    )


FLOORS = {"phase": 0.02, "pressure": 0.05, "impulse": 0.02, "time": 0.005}


def test_ensemble_table_median_percentiles_and_spread():
    table = statistics.ensemble_table(_members([1.0, 2.0, 3.0, 4.0, 100.0]))
    row = table.iloc[0]
    assert row["median"] == 3.0 and row["members"] == 5 and row["completed"] == 5
    assert row["spread"] == pytest.approx(np.sqrt((4 + 1 + 0 + 1 + 97**2) / 4))
    assert row["p10"] == pytest.approx(1.4) and row["p90"] == pytest.approx(61.6)
    stopped = statistics.ensemble_table(_members([1.0, 2.0, 50.0], completed=[1, 1, 0]))
    assert stopped.iloc[0]["median"] == 1.5 and stopped.iloc[0]["completed"] == 2
    phases = statistics.ensemble_table(_members([0.98, 0.99, 0.02], "primary_phase_median"))
    assert phases.iloc[0]["median"] == pytest.approx(0.99)


def _check(current_values, baseline_values, statistic="primary_pressure_median", **kw):
    baseline = statistics.ensemble_table(_members(baseline_values, statistic))
    current = statistics.ensemble_table(_members(current_values, statistic, **kw))
    return statistics.compare_bands(current, baseline, 4.0, FLOORS)


def test_band_passes_inside_and_flags_outside():
    rng = np.random.default_rng(3)
    base = list(rng.normal(3000.0, 300.0, 8))
    spread = statistics.spread(base)
    centre = float(np.median(base))
    assert not _check([centre + 3.5 * spread], base)["moved"].any()
    moved = _check([centre + 4.5 * spread], base)
    assert moved["moved"].all() and moved.iloc[0]["band"] == pytest.approx(4 * spread)


def test_band_floor_applies_when_the_spread_is_tiny():
    base = [1000.0, 1000.1, 999.9, 1000.0]  # spread 0.07 Pa: the 5 % floor (50 Pa) rules
    assert not _check([1040.0], base)["moved"].any()
    assert _check([1060.0], base)["moved"].all()


def test_band_wraps_phases():
    base = [0.99, 0.995, 0.985, 0.99]
    assert not _check([0.005], base, "primary_phase_median")["moved"].any()
    assert _check([0.05], base, "primary_phase_median")["moved"].all()


def test_band_flags_a_missing_baseline_and_stopped_members():
    baseline = statistics.ensemble_table(_members([1.0, 1.1, 0.9]))
    other_scene = statistics.ensemble_table(_members([1.0], fingerprint="def"))
    table = statistics.compare_bands(other_scene, baseline, 4.0, FLOORS)
    assert table["moved"].all() and "no baseline" in table.iloc[0]["note"]
    stopped = statistics.ensemble_table(_members([1.0, 1.0], completed=[True, False]))
    table = statistics.compare_bands(stopped, baseline, 4.0, FLOORS)
    assert table["moved"].all() and "stopped" in table.iloc[0]["note"]
    text = statistics.band_report(table, 4.0, FLOORS)
    assert "1 moved" in text and "stopped" in text


def test_floor_families_cover_the_compared_statistics():
    for name in ("primary_phase_median", "impact_time", "impact_pressure", "impulse_median"):
        statistics.floor_family(name)
    with pytest.raises(ValueError, match="no floor family"):
        statistics.floor_family("surge_front_rms")
