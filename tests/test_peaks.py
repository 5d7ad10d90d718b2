"""Peak analysis of wall-pressure series on synthetic signals with known answers."""

import math

import numpy as np
import pytest

from solver.analysis.peaks import (
    PERIOD_COLUMNS,
    align_by_cross_correlation,
    analyse_periods,
    find_period_peaks,
    first_impact,
    period_windows,
    phase_average,
    pressure_noise,
    robust_noise_sigma,
)

PERIOD = 1.3  # s
DT = 1e-3  # s
BASELINE = 300.0  # Pa, a hydrostatic offset
PRIMARY = {"phase": 0.25, "height": 4000.0, "width": 0.010}  # Gaussian peak, Pa and s
SECONDARY = {"phase": 0.60, "height": 2000.0, "width": 0.012}


def gaussian_train(t, peaks, start=0.0, period=PERIOD):
    """Baseline plus one Gaussian per entry of ``peaks`` in every period."""
    p = np.full_like(t, BASELINE)
    for k in range(-1, int(t[-1] / period) + 2):
        for peak in peaks:
            centre = start + (k + peak["phase"]) * period
            p += peak["height"] * np.exp(-0.5 * ((t - centre) / peak["width"]) ** 2)
    return p


@pytest.fixture
def two_peak_signal():
    t = np.arange(0.0, 8 * PERIOD + DT / 2, DT)
    return t, gaussian_train(t, [PRIMARY, SECONDARY])


def test_period_windows_cover_complete_periods_only():
    t = np.arange(0.0, 5.0 + 1e-9, 0.01)
    windows = period_windows(t, 1.3, start_time=0.5)
    # 0.5 + 3 * 1.3 = 4.4 <= 5.0 < 5.7
    np.testing.assert_allclose(windows, [(0.5, 1.8), (1.8, 3.1), (3.1, 4.4)])
    # a record ending exactly on a period boundary keeps the last period
    t = np.arange(0.0, 2.6 + 1e-9, 1e-3)
    assert len(period_windows(t, 1.3)) == 2


def test_two_peaks_per_period_recovered_exactly(two_peak_signal):
    t, p = two_peak_signal
    table = analyse_periods(t, p, PERIOD, start_time=PERIOD)
    assert list(table.columns) == PERIOD_COLUMNS
    assert len(table) == 7
    assert (table["n_peaks"] == 2).all()
    np.testing.assert_allclose(table["t_start"], PERIOD * np.arange(1, 8))
    np.testing.assert_allclose(table["primary_phase"], PRIMARY["phase"], atol=0.01)
    np.testing.assert_allclose(table["secondary_phase"], SECONDARY["phase"], atol=0.01)
    # sampling at 1 ms of a 10 ms Gaussian: the sampled maximum is within 0.5 % of the height
    np.testing.assert_allclose(table["primary_pressure"], BASELINE + PRIMARY["height"], rtol=5e-3)
    np.testing.assert_allclose(
        table["secondary_pressure"], BASELINE + SECONDARY["height"], rtol=5e-3
    )
    expected_interval = (SECONDARY["phase"] - PRIMARY["phase"]) * PERIOD
    np.testing.assert_allclose(table["interval"], expected_interval, atol=0.01 * PERIOD)
    np.testing.assert_allclose(
        table["primary_time"], table["t_start"] + table["primary_phase"] * PERIOD, atol=1e-12
    )


def test_interval_wraps_when_the_secondary_comes_first():
    t = np.arange(0.0, 5 * PERIOD + DT / 2, DT)
    early_secondary = SECONDARY | {"phase": 0.30}
    late_primary = PRIMARY | {"phase": 0.70}
    table = analyse_periods(t, gaussian_train(t, [late_primary, early_secondary]), PERIOD)
    # from the primary at phase 0.70 forward to the next secondary at phase 1.30
    np.testing.assert_allclose(table["interval"], 0.60 * PERIOD, atol=0.01 * PERIOD)
    assert (table["secondary_phase"] < table["primary_phase"]).all()


def test_noisy_two_peak_signal_default_rule(two_peak_signal):
    t, p = two_peak_signal
    noise_std = 0.05 * PRIMARY["height"]
    noisy = p + np.random.default_rng(20240601).normal(0.0, noise_std, t.size)
    table = analyse_periods(t, noisy, PERIOD, start_time=PERIOD)
    np.testing.assert_allclose(table["primary_phase"], PRIMARY["phase"], atol=0.01)
    np.testing.assert_allclose(table["secondary_phase"], SECONDARY["phase"], atol=0.01)
    # without smoothing a peak sample carries its own noise: allow noise_factor (4) x std
    tolerance = 4 * noise_std
    np.testing.assert_allclose(
        table["primary_pressure"], BASELINE + PRIMARY["height"], atol=tolerance
    )
    np.testing.assert_allclose(
        table["secondary_pressure"], BASELINE + SECONDARY["height"], atol=tolerance
    )
    assert (table["n_peaks"] >= 2).all()
    # the robust noise scale recovers the added white noise
    assert table.attrs["noise_sigma"] == pytest.approx(noise_std, rel=0.1)


def test_noisy_two_peak_signal_with_smoothing_rejects_noise_peaks(two_peak_signal):
    t, p = two_peak_signal
    noise_std = 0.05 * PRIMARY["height"]
    noisy = p + np.random.default_rng(7).normal(0.0, noise_std, t.size)
    table = analyse_periods(t, noisy, PERIOD, start_time=PERIOD, smoothing=0.005)
    assert (table["n_peaks"] == 2).all()
    np.testing.assert_allclose(table["primary_phase"], PRIMARY["phase"], atol=0.01)
    np.testing.assert_allclose(table["secondary_phase"], SECONDARY["phase"], atol=0.01)
    # a 5 ms average of 5 % noise leaves about 1.5 % of the primary height
    tolerance = 2 * noise_std
    np.testing.assert_allclose(
        table["primary_pressure"], BASELINE + PRIMARY["height"], atol=tolerance
    )
    np.testing.assert_allclose(
        table["secondary_pressure"], BASELINE + SECONDARY["height"], atol=tolerance
    )


def test_single_peak_per_period_gives_nan_secondary():
    t = np.arange(0.0, 6 * PERIOD + DT / 2, DT)
    # a slow quasi-static oscillation is not a peak: its prominence (300 Pa) is below
    # 0.15 x (max - median) ~ 600 Pa
    p = gaussian_train(t, [PRIMARY]) + 150.0 * np.sin(2 * np.pi * t / PERIOD)
    table = analyse_periods(t, p, PERIOD)
    assert (table["n_peaks"] == 1).all()
    assert table["secondary_time"].isna().all()
    assert table["secondary_pressure"].isna().all()
    assert table["interval"].isna().all()
    np.testing.assert_allclose(table["primary_phase"], PRIMARY["phase"], atol=0.01)


def test_flat_period_has_no_peaks():
    t = np.arange(0.0, 3 * PERIOD, DT)
    table = analyse_periods(t, np.full_like(t, BASELINE), PERIOD)
    assert (table["n_peaks"] == 0).all()
    assert table["primary_time"].isna().all()


def test_impulse_of_known_gaussian_pulses(two_peak_signal):
    t, p = two_peak_signal
    table = analyse_periods(t, p, PERIOD)
    # integral over one period: baseline * T + sum of A w sqrt(2 pi)
    expected = BASELINE * PERIOD + math.sqrt(2 * math.pi) * (
        PRIMARY["height"] * PRIMARY["width"] + SECONDARY["height"] * SECONDARY["width"]
    )
    np.testing.assert_allclose(table["impulse"], expected, rtol=1e-9)
    np.testing.assert_allclose(table["mean_pressure"], expected / PERIOD, rtol=1e-9)


def test_impulse_with_window_edges_between_samples():
    # p = t on a coarse grid; window [0.35, 1.65] does not fall on samples; exact = (b^2 - a^2) / 2
    t = np.arange(0.0, 2.0 + 1e-9, 0.1)
    table = analyse_periods(t, t.copy(), 1.3, start_time=0.35)
    assert table["impulse"].iloc[0] == pytest.approx((1.65**2 - 0.35**2) / 2, rel=1e-12)


def test_minimum_separation_merges_close_peaks():
    t = np.arange(0.0, 3 * PERIOD + DT / 2, DT)
    close = SECONDARY | {"phase": PRIMARY["phase"] + 0.05}  # 0.05 T apart < 0.1 T default
    peaks = find_period_peaks(t, gaussian_train(t, [PRIMARY, close]), PERIOD)
    assert (peaks.groupby("period_index").size() == 1).all()
    peaks = find_period_peaks(
        t, gaussian_train(t, [PRIMARY, close]), PERIOD, min_separation=0.02 * PERIOD
    )
    assert (peaks.groupby("period_index").size() == 2).all()


def test_robust_noise_sigma_of_white_noise_on_a_smooth_signal():
    t = np.arange(0.0, 10.0, 1e-3)
    noise = np.random.default_rng(3).normal(0.0, 25.0, t.size)
    assert robust_noise_sigma(1000 * np.sin(t) + noise) == pytest.approx(25.0, rel=0.05)


def test_phase_average_of_a_pure_sinusoid():
    start = 0.4
    t = np.arange(0.0, 6 * PERIOD + DT / 2, DT)
    p = 500.0 + 200.0 * np.sin(2 * np.pi * (t - start) / PERIOD + 0.3)
    phase, mean, std = phase_average(t, p, PERIOD, start_time=start, n_bins=100)
    np.testing.assert_allclose(phase, (np.arange(100) + 0.5) / 100)
    np.testing.assert_allclose(mean, 500.0 + 200.0 * np.sin(2 * np.pi * phase + 0.3), atol=1e-2)
    assert np.max(std) < 1e-2


def test_phase_average_spread_between_periods():
    t = np.arange(0.0, 4 * PERIOD + DT / 2, DT)
    k = np.floor(t / PERIOD)
    amplitude = np.where(k % 2 == 0, 1.5, 0.5)  # alternate periods, continuous at sin = 0
    p = amplitude * np.sin(2 * np.pi * t / PERIOD)
    phase, mean, std = phase_average(t, p, PERIOD, periods=[0, 1, 2, 3])
    np.testing.assert_allclose(mean, np.sin(2 * np.pi * phase), atol=1e-4)
    np.testing.assert_allclose(std, 0.5 * np.abs(np.sin(2 * np.pi * phase)), atol=1e-4)
    _, even_mean, even_std = phase_average(t, p, PERIOD, periods=[0, 2])
    np.testing.assert_allclose(even_mean, 1.5 * np.sin(2 * np.pi * phase), atol=1e-4)
    assert np.max(even_std) < 1e-6
    with pytest.raises(ValueError):
        phase_average(t, p, PERIOD, periods=[7])


def irregular_signal(t):
    """A non-periodic test signal: pulses at irregular times on a chirp."""
    p = 50.0 * np.sin(2 * np.pi * (0.3 * t + 0.08 * t**2))
    for centre, height in [(1.1, 900.0), (2.35, 400.0), (3.0, 700.0), (4.6, 1200.0)]:
        p += height * np.exp(-0.5 * ((t - centre) / 0.02) ** 2)
    return p


def test_cross_correlation_recovers_a_known_shift():
    shift = 0.2374
    t_sim = np.arange(0.0, 6.0, 1e-3)
    t_meas = np.arange(0.0, 5.5, 2e-3) + 0.0007  # other rate and origin
    lag = align_by_cross_correlation(
        t_sim, irregular_signal(t_sim), t_meas, irregular_signal(t_meas + shift)
    )
    assert lag == pytest.approx(shift, abs=2e-4)
    lag = align_by_cross_correlation(
        t_sim, irregular_signal(t_sim), t_meas, irregular_signal(t_meas - shift)
    )
    assert lag == pytest.approx(-shift, abs=2e-4)


@pytest.mark.parametrize(
    ("shift", "wrapped"), [(0.4, 0.4), (0.9, 0.9 - PERIOD), (3 * PERIOD + 0.1, 0.1)]
)
def test_cross_correlation_wraps_into_half_a_period(shift, wrapped):
    t_sim = np.arange(0.0, 8 * PERIOD, DT)
    t_meas = np.arange(0.0, 6 * PERIOD, DT)
    train = [PRIMARY, SECONDARY]
    p_meas = gaussian_train(t_meas + shift, train)
    lag = align_by_cross_correlation(
        t_sim, gaussian_train(t_sim, train), t_meas, p_meas, period=PERIOD
    )
    assert -PERIOD / 2 <= lag < PERIOD / 2
    assert lag == pytest.approx(wrapped, abs=0.002)


def test_cross_correlation_max_lag_restricts_the_search():
    t = np.arange(0.0, 8 * PERIOD, DT)
    p_sim = gaussian_train(t, [PRIMARY, SECONDARY])
    p_meas = gaussian_train(t + 0.3, [PRIMARY, SECONDARY])
    assert align_by_cross_correlation(t, p_sim, t, p_meas, max_lag=0.5) == pytest.approx(
        0.3, abs=0.002
    )
    # excluding the true lag: the best remaining lag lies within the allowed range
    restricted = align_by_cross_correlation(t, p_sim, t, p_meas, max_lag=0.1)
    assert abs(restricted) <= 0.1 + DT


def test_pressure_noise_is_zero_for_smooth_and_grows_with_noise():
    dt = 2e-4
    t = np.arange(0.0, 2.0, dt)
    smooth = 1000.0 * np.sin(2 * np.pi * t)
    assert pressure_noise(t, smooth) < 1e-4
    rng = np.random.default_rng(11)
    white = rng.normal(0.0, 1.0, t.size)
    levels = [0.01, 0.05, 0.2]
    measured = [pressure_noise(t, smooth + 1000.0 * level * white) for level in levels]
    assert measured[0] < measured[1] < measured[2]
    # residual of white noise about a 25-sample mean: std sqrt(1 - 1/25); divided by max|p|
    for level, value in zip(levels, measured, strict=True):
        noisy = smooth + 1000.0 * level * white
        expected = 1000.0 * level * math.sqrt(1 - 1 / 25) / np.max(np.abs(noisy))
        assert value == pytest.approx(expected, rel=0.05)


def test_pressure_noise_on_a_sub_interval():
    t = np.arange(0.0, 2.0, 1e-4)
    p = 1000.0 * np.sin(np.pi * t)
    rng = np.random.default_rng(5)
    p[t > 1.0] += rng.normal(0.0, 50.0, np.count_nonzero(t > 1.0))
    assert pressure_noise(t, p, t0=0.1, t1=0.9) < 1e-4
    assert pressure_noise(t, p, t0=1.1, t1=1.9) > 0.03


def half_sine(t, start, duration, height):
    inside = (t >= start) & (t <= start + duration)
    return np.where(inside, height * np.sin(np.pi * (t - start) / duration), 0.0)


def test_first_impact_of_a_half_sine_pulse():
    t = np.arange(0.0, 0.5, 1e-4)
    start, duration, height, fraction = 0.1, 0.05, 3000.0, 0.05
    p = half_sine(t, start, duration, height) + half_sine(t, 0.3, 0.02, 1500.0)
    t_start, t_end, impulse = first_impact(t, p, threshold_fraction=fraction)
    delta = duration * math.asin(fraction) / math.pi  # sin(pi delta / D) = fraction
    assert t_start == pytest.approx(start + delta, abs=1e-5)
    assert t_end == pytest.approx(start + duration - delta, abs=1e-5)
    # integral of H sin(pi (t - a) / D) between the crossings = (2 H D / pi) cos(pi delta / D)
    expected = 2 * height * duration / math.pi * math.sqrt(1 - fraction**2)
    assert impulse == pytest.approx(expected, rel=1e-4)


def test_first_impact_merges_short_gaps_only():
    t = np.arange(0.0, 0.5, 1e-4)
    first = half_sine(t, 0.1, 0.05, 3000.0)
    # second pulse 2 ms after the first: the below-threshold gap (~3.6 ms) is merged
    merged = first + half_sine(t, 0.152, 0.05, 3000.0)
    _, t_end, _ = first_impact(t, merged)
    assert t_end == pytest.approx(0.152 + 0.05 - 0.05 * math.asin(0.05) / math.pi, abs=1e-5)
    # 20 ms later: a separate impact
    separate = first + half_sine(t, 0.17, 0.05, 3000.0)
    _, t_end, _ = first_impact(t, separate)
    assert t_end == pytest.approx(0.1 + 0.05 - 0.05 * math.asin(0.05) / math.pi, abs=1e-5)


def test_invalid_series_are_rejected():
    t = np.array([0.0, 0.1, 0.1, 0.2])
    with pytest.raises(ValueError):
        analyse_periods(t, np.zeros(4), 0.1)
    with pytest.raises(ValueError):
        first_impact(np.arange(5.0), -np.ones(5))
