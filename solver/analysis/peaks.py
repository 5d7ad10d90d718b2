"""Peak, impulse, phase-average, alignment and noise analysis of wall-pressure series.

All functions take plain 1D numpy arrays: time in s (strictly increasing) and gauge pressure
in Pa; periods in s. The same code is used by the workflow, the regression checks and the
tests, so the peak rule below is fixed and documented rather than tuned per case.

Peak rule (:func:`find_period_peaks`, :func:`analyse_periods`)
-------------------------------------------------------------
1. No pre-smoothing by default (``smoothing=None``); optionally a centred moving average of
   ``smoothing`` seconds is applied before detection and the reported pressures are then those
   of the smoothed signal (sigma in step 2 is still estimated from the raw signal, which makes
   the noise floor conservative). With white noise of 5 % of the peak and 1 ms sampling the
   unsmoothed rule keeps the primary and secondary peaks right but also passes a few noise
   maxima per period (their prominence, a range of ~1000 noise samples, reaches ~6-7 sigma);
   ``n_peaks`` is then only reliable with ``smoothing`` (e.g. 0.005 s) or a larger
   ``noise_factor`` (~8).
2. Robust noise scale ``sigma = 1.4826 MAD(diff p) / sqrt(2)`` over the analysed part of the
   series (t >= ``start_time``), :func:`robust_noise_sigma`. For white noise of standard
   deviation s on a smooth signal, ``diff p`` has standard deviation ``sqrt(2) s`` and
   1.4826 MAD is a consistent estimator of a Gaussian standard deviation (Rousseeuw & Croux,
   J. Am. Stat. Assoc. 88, 1993), so ``sigma ~ s``; impulsive peaks occupy few samples and
   barely move the median.
3. Candidate peaks are the local maxima of scipy.signal.find_peaks with
   ``distance = round(min_separation / median dt)`` samples (``min_separation`` defaults to
   0.1 x period) and topographic prominence evaluated within a window of one period
   (``wlen``).
4. A peak in the period window [t0, t1) is kept when its prominence is
   ``>= rel_prominence x (max - median)`` of p in that window (default 0.15) and
   ``>= noise_factor x sigma`` (default 4).
5. Primary = highest kept peak of the window; secondary = second-highest kept peak.

Prominence is the height of a peak above the higher of the two lowest points separating it
from higher peaks (scipy.signal.peak_prominences).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from scipy import signal

MAD_TO_SIGMA = 1.4826
"""Consistency factor turning a median absolute deviation into a Gaussian standard deviation."""

DEFAULT_REL_PROMINENCE = 0.15
DEFAULT_NOISE_FACTOR = 4.0
DEFAULT_MIN_SEPARATION_FRACTION = 0.1

PERIOD_COLUMNS = [
    "period_index",
    "t_start",
    "primary_time",
    "primary_phase",
    "primary_pressure",
    "secondary_time",
    "secondary_phase",
    "secondary_pressure",
    "interval",
    "n_peaks",
    "impulse",
    "mean_pressure",
]
"""Columns of the table returned by :func:`analyse_periods`."""


def _series(time: ArrayLike, pressure: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(time, dtype=float)
    p = np.asarray(pressure, dtype=float)
    if t.ndim != 1 or t.shape != p.shape:
        raise ValueError("time and pressure must be 1D arrays of equal length")
    if t.size < 3:
        raise ValueError("need at least 3 samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
        raise ValueError("time and pressure must be finite")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("time must be strictly increasing")
    return t, p


def _check_period(period: float) -> float:
    period = float(period)
    if not np.isfinite(period) or period <= 0.0:
        raise ValueError(f"period must be finite and > 0, got {period}")
    return period


def _median_dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t)))


def _trapezoid_between(t: np.ndarray, p: np.ndarray, t0: float, t1: float) -> float:
    """Trapezoidal integral of the piecewise-linear p(t) over [t0, t1] (ends interpolated)."""
    inner = (t > t0) & (t < t1)
    tt = np.concatenate(([t0], t[inner], [t1]))
    pp = np.concatenate(([np.interp(t0, t, p)], p[inner], [np.interp(t1, t, p)]))
    return float(np.trapezoid(pp, tt))


def moving_average(time: ArrayLike, pressure: ArrayLike, window: float) -> np.ndarray:
    """Centred moving average of p over ``window`` seconds.

    ``pbar_i = mean{p_j : |t_j - t_i| <= window / 2}`` (sample mean, valid for non-uniform
    sampling). Near the ends the average is over the samples available; see
    :func:`pressure_noise` for how the ends are excluded there.
    """
    t, p = _series(time, pressure)
    if not window > 0.0:
        raise ValueError("window must be > 0")
    cumulative = np.concatenate(([0.0], np.cumsum(p)))
    lo = np.searchsorted(t, t - 0.5 * window, side="left")
    hi = np.searchsorted(t, t + 0.5 * window, side="right")
    return (cumulative[hi] - cumulative[lo]) / (hi - lo)


def robust_noise_sigma(pressure: ArrayLike) -> float:
    """Robust estimate of the white-noise level of a sampled signal (same unit as p).

    ``sigma = 1.4826 median(|d - median(d)|) / sqrt(2)`` with ``d = diff(p)``: the median
    absolute deviation (MAD) of the first difference, scaled to a Gaussian standard deviation
    (factor 1.4826, Rousseeuw & Croux 1993) and divided by sqrt(2) because differencing white
    noise doubles its variance. A smooth, well-resolved signal contributes little to ``d``.
    """
    p = np.asarray(pressure, dtype=float)
    if p.ndim != 1 or p.size < 3:
        raise ValueError("pressure must be a 1D array with at least 3 samples")
    d = np.diff(p)
    mad = np.median(np.abs(d - np.median(d)))
    return float(MAD_TO_SIGMA * mad / np.sqrt(2.0))


def period_windows(time: ArrayLike, period: float, start_time: float = 0.0) -> list[tuple]:
    """Complete forcing-period windows ``(t0, t1)`` covered by the series.

    ``t0 = start_time + k period``, ``t1 = t0 + period`` for k = 0, 1, ...; a window is kept
    when the samples cover it, i.e. ``t0 >= time[0]`` and ``t1 <= time[-1]`` up to half a
    sampling interval (so a record that ends at 13.0 s keeps the period ending at 13.0 s).
    """
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("time must be a 1D array with at least 2 samples")
    period = _check_period(period)
    tolerance = 0.5 * _median_dt(t)
    start_time = float(start_time)
    if start_time < t[0] - tolerance:
        first = int(np.ceil((t[0] - tolerance - start_time) / period))
    else:
        first = 0
    windows = []
    k = first
    while start_time + (k + 1) * period <= t[-1] + tolerance:
        windows.append((start_time + k * period, start_time + (k + 1) * period))
        k += 1
    return windows


def _indexed_windows(
    t: np.ndarray, period: float, start_time: float
) -> list[tuple[int, float, float]]:
    """``(k, t0, t1)`` for each window of :func:`period_windows`, k = (t0 - start_time) / period."""
    return [
        (int(round((t0 - start_time) / period)), t0, t1)
        for t0, t1 in period_windows(t, period, start_time)
    ]


def find_period_peaks(
    time: ArrayLike,
    pressure: ArrayLike,
    period: float,
    start_time: float = 0.0,
    *,
    rel_prominence: float = DEFAULT_REL_PROMINENCE,
    noise_factor: float = DEFAULT_NOISE_FACTOR,
    min_separation: float | None = None,
    smoothing: float | None = None,
) -> pd.DataFrame:
    """All peaks passing the module's peak rule, with the complete period they fall in.

    Returns a DataFrame with columns ``period_index`` (k of the window
    ``[start_time + k period, start_time + (k+1) period)``), ``time`` (s), ``phase``
    (``(time - t_start) / period`` in [0, 1)), ``pressure`` (Pa), ``prominence`` (Pa),
    ``rank`` (1 = highest in its period), sorted by period and descending pressure. The rule
    (module docstring): prominence ``>= rel_prominence (max - median)`` of the window and
    ``>= noise_factor sigma`` with ``sigma = 1.4826 MAD(diff p) / sqrt(2)``; separation
    ``>= min_separation`` (default 0.1 period). ``df.attrs`` records the rule and sigma.
    """
    t, p = _series(time, pressure)
    period = _check_period(period)
    start_time = float(start_time)
    if min_separation is None:
        min_separation = DEFAULT_MIN_SEPARATION_FRACTION * period
    dt = _median_dt(t)
    analysed = t >= start_time - 0.5 * dt
    sigma = robust_noise_sigma(p[analysed]) if np.count_nonzero(analysed) >= 3 else 0.0
    if smoothing:
        p = moving_average(t, p, smoothing)
    distance = max(1, int(round(min_separation / dt)))
    window_length = max(3, int(round(period / dt)) | 1)

    index, properties = signal.find_peaks(p, distance=distance, prominence=0.0, wlen=window_length)
    prominences = properties["prominences"]

    rows = []
    peak_times = t[index]
    for k, t0, t1 in _indexed_windows(t, period, start_time):
        in_window = (t >= t0) & (t < t1)
        window_p = p[in_window]
        relative_floor = rel_prominence * (window_p.max() - np.median(window_p))
        floor = max(relative_floor, noise_factor * sigma)
        in_this_window = (peak_times >= t0) & (peak_times < t1)
        chosen = in_this_window & (prominences >= floor) & (prominences > 0.0)
        for i, prominence in zip(index[chosen], prominences[chosen], strict=True):
            rows.append((k, t[i], (t[i] - t0) / period, p[i], prominence))

    peaks = pd.DataFrame(rows, columns=["period_index", "time", "phase", "pressure", "prominence"])
    peaks = peaks.sort_values(["period_index", "pressure"], ascending=[True, False])
    peaks["rank"] = peaks.groupby("period_index").cumcount() + 1
    peaks = peaks.reset_index(drop=True)
    peaks.attrs.update(
        rel_prominence=rel_prominence,
        noise_factor=noise_factor,
        min_separation=float(min_separation),
        smoothing=smoothing,
        noise_sigma=sigma,
    )
    return peaks


def analyse_periods(
    time: ArrayLike,
    pressure: ArrayLike,
    period: float,
    start_time: float = 0.0,
    **rule,
) -> pd.DataFrame:
    """Per-period peak and impulse table of a wall-pressure series.

    One row per complete period window ``[t_start, t_start + period)`` with
    ``t_start = start_time + k period`` (see :func:`period_windows`); columns
    (:data:`PERIOD_COLUMNS`):

    * ``period_index`` k; ``t_start`` (s);
    * ``primary_time`` (s), ``primary_phase`` = (primary_time - t_start) / period in [0, 1),
      ``primary_pressure`` (Pa): highest peak passing the rule (``rule`` keywords are those of
      :func:`find_period_peaks`: ``rel_prominence``, ``noise_factor``, ``min_separation``,
      ``smoothing``);
    * ``secondary_time``, ``secondary_phase``, ``secondary_pressure``: second-highest passing
      peak (NaN when fewer than two peaks pass);
    * ``interval`` (s) = ``(secondary_time - primary_time) mod period``: the time from the
      primary peak forward to the secondary peak, wrapped into the next period when the
      secondary comes first in the window (it then stands for the next period's secondary,
      assuming a periodic response); always in [0, period); NaN without a secondary;
    * ``n_peaks``: number of peaks passing the rule in the window;
    * ``impulse`` = integral of p dt over the window (trapezoidal rule, window ends
      linearly interpolated), Pa s; ``mean_pressure`` = impulse / period, Pa.
    """
    t, p = _series(time, pressure)
    period = _check_period(period)
    peaks = find_period_peaks(t, p, period, start_time, **rule)
    rows = []
    for k, t0, t1 in _indexed_windows(t, period, float(start_time)):
        mine = peaks[peaks["period_index"] == k]
        impulse = _trapezoid_between(t, p, t0, t1)
        row = {
            "period_index": k,
            "t_start": t0,
            "primary_time": np.nan,
            "primary_phase": np.nan,
            "primary_pressure": np.nan,
            "secondary_time": np.nan,
            "secondary_phase": np.nan,
            "secondary_pressure": np.nan,
            "interval": np.nan,
            "n_peaks": len(mine),
            "impulse": impulse,
            "mean_pressure": impulse / period,
        }
        if len(mine) >= 1:
            first = mine.iloc[0]
            row.update(
                primary_time=first["time"],
                primary_phase=first["phase"],
                primary_pressure=first["pressure"],
            )
        if len(mine) >= 2:
            second = mine.iloc[1]
            row.update(
                secondary_time=second["time"],
                secondary_phase=second["phase"],
                secondary_pressure=second["pressure"],
                interval=float(np.mod(second["time"] - first["time"], period)),
            )
        rows.append(row)
    table = pd.DataFrame(rows, columns=PERIOD_COLUMNS)
    table = table.astype({"period_index": int, "n_peaks": int})
    table.attrs.update(peaks.attrs)
    table.attrs["period"] = period
    table.attrs["start_time"] = float(start_time)
    return table


def phase_average(
    time: ArrayLike,
    pressure: ArrayLike,
    period: float,
    start_time: float = 0.0,
    periods: ArrayLike | None = None,
    n_bins: int = 200,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Phase-averaged pressure over complete forcing periods.

    Phase grid ``phi_j = (j + 1/2) / n_bins``, j = 0 .. n_bins-1. For each chosen period k
    (``periods``: indices as in :func:`analyse_periods`; default all complete periods) p is
    linearly interpolated at ``t = start_time + (k + phi_j) period``; returns
    ``(phi, mean_k p, std_k p)`` (population standard deviation, ddof = 0), pressure in Pa.
    """
    t, p = _series(time, pressure)
    period = _check_period(period)
    if int(n_bins) < 1:
        raise ValueError("n_bins must be >= 1")
    phase = (np.arange(int(n_bins)) + 0.5) / int(n_bins)
    start_time = float(start_time)
    available = {k for k, _, _ in _indexed_windows(t, period, start_time)}
    chosen = sorted(available) if periods is None else [int(k) for k in np.atleast_1d(periods)]
    if not chosen:
        raise ValueError("no complete period to average")
    missing = [k for k in chosen if k not in available]
    if missing:
        raise ValueError(f"periods {missing} are not complete periods of the series")
    samples = np.array([np.interp(start_time + (k + phase) * period, t, p) for k in chosen])
    return phase, samples.mean(axis=0), samples.std(axis=0)


def _normalised_cross_correlation(
    x: np.ndarray, y: np.ndarray, min_overlap: int
) -> tuple[np.ndarray, np.ndarray]:
    """Pearson correlation of x[n + l] with y[n] over their overlap, for every lag l."""
    x = x - x.mean()
    y = y - y.mean()
    ones_x, ones_y = np.ones_like(x), np.ones_like(y)
    count = np.rint(signal.correlate(ones_x, ones_y, method="fft"))
    sum_xy = signal.correlate(x, y, method="fft")
    sum_x = signal.correlate(x, ones_y, method="fft")
    sum_y = signal.correlate(ones_x, y, method="fft")
    sum_xx = signal.correlate(x * x, ones_y, method="fft")
    sum_yy = signal.correlate(ones_x, y * y, method="fft")
    lags = signal.correlation_lags(x.size, y.size)
    with np.errstate(invalid="ignore", divide="ignore"):
        covariance = sum_xy - sum_x * sum_y / count
        variance_x = sum_xx - sum_x**2 / count
        variance_y = sum_yy - sum_y**2 / count
        tiny = 1e-12 * max(float(np.dot(x, x)), float(np.dot(y, y)), 1e-300)
        valid = (count >= min_overlap) & (variance_x > tiny) & (variance_y > tiny)
        correlation = np.where(valid, covariance / np.sqrt(variance_x * variance_y), -np.inf)
    return lags, correlation


def align_by_cross_correlation(
    t_sim: ArrayLike,
    p_sim: ArrayLike,
    t_meas: ArrayLike,
    p_meas: ArrayLike,
    period: float | None = None,
    max_lag: float | None = None,
) -> float:
    """Time shift (s) to add to the measured times so the series best matches the simulation.

    Both series are linearly interpolated onto uniform grids with the finer of their median
    sampling intervals, dt. For every lag ``L = l dt`` the normalised (Pearson) cross-
    correlation ``r(L) = cov(p_sim(t), p_meas(t - L)) / (std std)`` is evaluated over the
    overlap of the two records (at least half the shorter one) and the lag of the maximum,
    refined by a parabola through the three best samples, is returned: ``p_meas(t - lag)``
    best matches ``p_sim(t)``. ``max_lag`` restricts the search to ``|L| <= max_lag``. With
    ``period`` given the lag is wrapped into [-period/2, period/2).
    """
    ts, ps = _series(t_sim, p_sim)
    tm, pm = _series(t_meas, p_meas)
    dt = min(_median_dt(ts), _median_dt(tm))
    grid_sim = ts[0] + dt * np.arange(int(np.floor((ts[-1] - ts[0]) / dt)) + 1)
    grid_meas = tm[0] + dt * np.arange(int(np.floor((tm[-1] - tm[0]) / dt)) + 1)
    x = np.interp(grid_sim, ts, ps)
    y = np.interp(grid_meas, tm, pm)
    min_overlap = max(3, min(x.size, y.size) // 2)
    lags, correlation = _normalised_cross_correlation(x, y, min_overlap)
    lag_times = ts[0] - tm[0] + lags * dt
    if max_lag is not None:
        correlation = np.where(np.abs(lag_times) <= float(max_lag), correlation, -np.inf)
    best = int(np.argmax(correlation))
    if not np.isfinite(correlation[best]):
        raise ValueError("the series do not overlap enough (or are constant) for any lag")
    lag = float(lag_times[best])
    if 0 < best < correlation.size - 1 and np.all(np.isfinite(correlation[best - 1 : best + 2])):
        left, centre, right = correlation[best - 1 : best + 2]
        curvature = left - 2.0 * centre + right
        if curvature < 0.0:
            lag += 0.5 * (left - right) / curvature * dt
    if period is not None:
        period = _check_period(period)
        lag = float(np.mod(lag + 0.5 * period, period) - 0.5 * period)
    return lag


def pressure_noise(
    time: ArrayLike,
    pressure: ArrayLike,
    window: float = 0.005,
    t0: float | None = None,
    t1: float | None = None,
) -> float:
    """Relative high-frequency noise of a pressure series (dimensionless).

    ``noise = sqrt(mean_i (p_i - pbar_i)^2) / max_i |p_i|`` over samples with
    ``t0 <= t_i <= t1`` (defaults: the whole record), where ``pbar`` is the centred moving
    average over ``window`` seconds (:func:`moving_average`, default 5 ms). Only samples whose
    whole averaging window lies inside the record are used in the RMS, so the ends do not bias
    it. This is the project's measure for comparing the spiky pressure of the original MPS
    method with the smoother sub-flow pressure (Sueyoshi, Kisev & Kashiwagi, Figure 3): about
    0 for a signal that is smooth on the scale of ``window``, and about ``s / max|p|`` for
    added white noise of standard deviation s.
    """
    t, p = _series(time, pressure)
    if not window > 0.0:
        raise ValueError("window must be > 0")
    lower = t[0] if t0 is None else float(t0)
    upper = t[-1] if t1 is None else float(t1)
    selected = (t >= lower) & (t <= upper)
    if not np.any(selected):
        raise ValueError("no samples in [t0, t1]")
    peak = float(np.max(np.abs(p[selected])))
    if peak == 0.0:
        raise ValueError("pressure is identically zero in [t0, t1]")
    interior = selected & (t - 0.5 * window >= t[0]) & (t + 0.5 * window <= t[-1])
    if np.count_nonzero(interior) < 2:
        raise ValueError("interval too short for the moving-average window")
    residual = p[interior] - moving_average(t, p, window)[interior]
    return float(np.sqrt(np.mean(residual**2)) / peak)


def first_impact(
    time: ArrayLike,
    pressure: ArrayLike,
    threshold_fraction: float = 0.05,
    merge_gap: float = 0.005,
) -> tuple[float, float, float]:
    """First impact of a wall-pressure record: ``(t_start, t_end, impulse)``.

    Threshold ``p_th = threshold_fraction x max(p)``. The samples above p_th form runs; runs
    separated by gaps shorter than ``merge_gap`` (default 5 ms, a hysteresis against noise
    dropping briefly below the threshold) are merged, and the first merged run is the first
    impact. ``t_start`` and ``t_end`` are the threshold crossings, linearly interpolated between
    samples (the record ends if the pressure is above p_th there); ``impulse`` is the
    trapezoidal integral of p over [t_start, t_end], Pa s. Intended for records that start
    below the threshold, e.g. a dam-break sensor that is dry at release.
    """
    t, p = _series(time, pressure)
    if not 0.0 < threshold_fraction < 1.0:
        raise ValueError("threshold_fraction must be in (0, 1)")
    p_max = float(np.max(p))
    if p_max <= 0.0:
        raise ValueError("pressure never becomes positive")
    threshold = threshold_fraction * p_max
    above = p > threshold
    edges = np.diff(np.concatenate(([0], above.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1  # index of the last sample of each run
    last = 0
    while last + 1 < starts.size and t[starts[last + 1]] - t[ends[last]] < merge_gap:
        last += 1
    first_sample, last_sample = starts[0], ends[last]

    def crossing(i: int, j: int) -> float:
        return float(t[i] + (threshold - p[i]) * (t[j] - t[i]) / (p[j] - p[i]))

    t_start = t[first_sample] if first_sample == 0 else crossing(first_sample - 1, first_sample)
    t_end = t[last_sample] if last_sample == t.size - 1 else crossing(last_sample, last_sample + 1)
    return float(t_start), float(t_end), _trapezoid_between(t, p, t_start, t_end)
