"""Impact peaks of a pressure sensor that is dry between wave impacts (SPHERIC benchmark 10).

SPHERIC benchmark test 10 (Souto-Iglesias & Botia-Vera 2011, "Sloshing in a rolling rectangular
tank: impact pressure"; lateral impact, water 93 mm deep in a 900 x 508 mm tank rolling with
period 1.6365 s and amplitude ~4 deg) publishes, over ~100 repetitions, the first four impact
peaks at sensor S1 (peak pressure and its time). S1 is on the left wall with its centre at the
still-water level, so it is dry between impacts: the record is ~0 there, and each roll to the
left gives one *impact* (a rise, a sharp peak, a decay, sometimes a second hump). All functions
take plain arrays or tables: time in s (strictly increasing), gauge pressure in Pa.

Terms
-----
*Sensor record* (:func:`sensor_record`): what a transducer sampled at :data:`SENSOR_RATE`
(20 kHz, the sensor rate of the benchmark's pressure records) records: the mean of the
pressure over each sample period of 1 / rate (box filter plus down-sampling). It is the *only*
smoothing applied to the impact peaks, unlike the project's 5 ms moving average before the
sloshing period peaks (:data:`solver.analysis.statistics.SMOOTHING`): an impact peak lasts
milliseconds, and a 5 ms average would lower it by a factor that depends on the peak's width,
not on the flow. The MPS probe pressure is noisy at particle scale, so the peak of an
unsmoothed record finer than the sensor depends on the output interval; the sensor model makes
the peak that of the instrument the benchmark used, whatever the output interval. A record at
the sensor rate or coarser (the scene ``spheric10_lateral_water`` writes 20 kHz) is its own
sensor record. This is the sensor's mean over time; its mean over space, the pressure averaged
over a sensor face of stated diameter, is the run's ``sensor_pressure`` (scene key
``outputs.sensor_faces``, :func:`solver.probes.sensor_pressure`), a record that these functions
take like any probe record.

*Impact* (:func:`find_impacts`): a group of samples of the sensor record above the threshold
``p_th``; ``start`` and ``end`` are its threshold crossings (linear interpolation between
samples, as in :func:`solver.analysis.peaks.first_impact`), ``peak_pressure`` and ``peak_time``
the largest sensor-record sample in [start, end] and its time, ``impulse`` the trapezoidal
integral of the *raw* record over [start, end] (Pa s). The k-th impact is the k-th in time.

*Ensemble* (:func:`impact_ensemble_table`): realizations of one run that differ only by the
start perturbation of the particles (docs/statistics.md), summarised by the mean, the sample
standard deviation and the 5 and 95 percentiles over the members, to set beside the scatter of
the benchmark's repetitions.

*Measured comparison* (:func:`measured_comparison`): the members' peaks (:func:`member_impacts`
of the study's member table) against the benchmark's 102 measured repetitions
(:func:`solver.analysis.experiments.spheric10_measured_peaks`): the ratio of the medians and
the percentile rank of the simulated median among the repetitions.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from solver.analysis import peaks
from solver.analysis.statistics import RUN_STATISTIC_COLUMNS

#: sampling rate of the benchmark's pressure sensors (Hz)
SENSOR_RATE = 20e3

#: default threshold as a fraction of the reference level (see :func:`find_impacts`)
THRESHOLD_FRACTION = 0.1

#: runs of the sensor record above threshold closer than this (s) are one impact
MERGE_GAP = 0.02

#: an impact must stay above the threshold without a break for at least this long (s)
MIN_DURATION = 0.002

#: columns of :func:`find_impacts`
IMPACT_COLUMNS = ["impact", "start", "end", "peak_time", "peak_pressure", "impulse"]

#: per-impact quantities of :func:`impact_statistics` and their units, in row order
IMPACT_QUANTITIES = {"pressure": "Pa", "time": "s", "impulse": "Pa s"}

#: columns of :func:`impact_ensemble_table`
IMPACT_ENSEMBLE_COLUMNS = [
    "case",
    "method",
    "l0_mm",
    "statistic",
    "members",
    "mean",
    "std",
    "p5",
    "p95",
]

_MEMBER_COLUMNS = ["case", "method", "l0_mm", "member", "statistic", "value"]
#: the name of an impact statistic, ``impact<k>_<quantity>``: groups (k, quantity); the study
#: selects and splits the rows of the impact statistics by it
IMPACT_STATISTIC = re.compile(r"impact(\d+)_(pressure|time|impulse)")
#: relative tolerance below which a record interval counts as equal to the sensor period
_SAME_INTERVAL = 1e-9


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    value = float(value)
    if not np.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {bound}, got {value}")
    return value


def sensor_record(
    time: ArrayLike, pressure: ArrayLike, rate: float = SENSOR_RATE
) -> tuple[np.ndarray, np.ndarray]:
    """What a pressure transducer sampled at ``rate`` (Hz) records of a pressure record.

    A sensor integrates the pressure over its sample period ``w = 1 / rate``, so its k-th
    sample is the time mean ``p_k = (1 / w) int_{b_k}^{b_k + w} p(t) dt`` over the bin
    ``[b_k, b_k + w)``, reported at the bin centre ``b_k + w / 2``: a box filter of width w
    followed by down-sampling to the rate. This is the only smoothing applied to the impact
    peaks (module docstring: the sloshing period peaks use a 5 ms moving average, an impact
    peak lasts milliseconds).

    The record is taken as piecewise constant, each sample holding over its cell, which
    reaches half way to each neighbour (the end cells as wide as the neighbouring interval);
    bins start at the left edge of the first cell, ``b_k = t_0 - (t_1 - t_0) / 2 + k w``, and
    only complete bins are returned. So for uniform input whose interval divides w, a sensor
    sample is the plain mean of the w / dt samples in its bin; otherwise each sample is
    weighted by the time its cell overlaps the bin (the time mean of the step function).

    When the record's median interval is at least w (up to a relative 1e-9) the record is
    returned unchanged (as float copies): a sensor faster than the record cannot see more
    than the record has, and the samples are already the sensor's.

    Raises ValueError for time and pressure of unequal length or not 1D, fewer than 3
    samples, non-finite values, time that is not strictly increasing, a rate that is not
    finite and > 0, or a record shorter than one sensor period.
    """
    t, p = peaks._series(time, pressure)
    width = 1.0 / _positive("rate", rate)
    if np.median(np.diff(t)) >= width * (1.0 - _SAME_INTERVAL):
        return t.copy(), p.copy()
    edges = np.concatenate(
        ([1.5 * t[0] - 0.5 * t[1]], 0.5 * (t[1:] + t[:-1]), [1.5 * t[-1] - 0.5 * t[-2]])
    )
    cumulative = np.concatenate(([0.0], np.cumsum(p * np.diff(edges))))
    bins = int(np.floor((edges[-1] - edges[0]) / width * (1.0 + _SAME_INTERVAL)))
    if bins < 1:
        raise ValueError(f"the record is shorter than one sensor period ({width:g} s)")
    bounds = edges[0] + width * np.arange(bins + 1)
    bounds[-1] = min(bounds[-1], edges[-1])
    integral = np.diff(np.interp(bounds, edges, cumulative))
    return bounds[:-1] + 0.5 * width, integral / width


def _runs(above: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last index of each run of True in a boolean array."""
    padded = np.concatenate(([False], above, [False]))
    change = np.flatnonzero(padded[1:] != padded[:-1])
    return change[::2], change[1::2] - 1


def _crossings(t: np.ndarray, p: np.ndarray, level: float, i: np.ndarray) -> np.ndarray:
    """Time where the line from sample i to i + 1 crosses ``level`` (linear interpolation)."""
    return t[i] + (level - p[i]) * (t[i + 1] - t[i]) / (p[i + 1] - p[i])


def _held_level(t: np.ndarray, p: np.ndarray, duration: float) -> float:
    """The highest level that the record stays at or above for ``duration``: the maximum over
    the record of the minimum of each window of consecutive samples spanning ``duration``
    (windows of ``ceil(duration / median dt) + 1`` samples); -inf if the record is shorter."""
    size = int(np.ceil(duration / peaks._median_dt(t) * (1.0 - _SAME_INTERVAL))) + 1
    if size > p.size:
        return -math.inf
    return float(np.max(np.lib.stride_tricks.sliding_window_view(p, size).min(axis=1)))


def _events(
    t: np.ndarray, p: np.ndarray, level: float, merge_gap: float, min_duration: float
) -> list[tuple[float, float]]:
    """``(start, end)`` of each impact of the record ``(t, p)`` at threshold ``level``."""
    first, last = _runs(p > level)
    if first.size == 0:
        return []
    start, end = t[first], t[last]
    rises, falls = first > 0, last < t.size - 1
    start[rises] = _crossings(t, p, level, first[rises] - 1)
    end[falls] = _crossings(t, p, level, last[falls])
    long_enough = (end - start) >= min_duration * (1.0 - _SAME_INTERVAL)
    events = []
    group = [0]
    for j in range(1, first.size + 1):
        if j < first.size and start[j] - end[group[-1]] < merge_gap:
            group.append(j)
            continue
        if np.any(long_enough[group]):
            events.append((float(start[group[0]]), float(end[group[-1]])))
        group = [j]
    return events


def find_impacts(
    time: ArrayLike,
    pressure: ArrayLike,
    count: int | None = 4,
    threshold: float | None = None,
    merge_gap: float = MERGE_GAP,
    min_duration: float = MIN_DURATION,
    *,
    threshold_fraction: float = THRESHOLD_FRACTION,
    rate: float = SENSOR_RATE,
) -> pd.DataFrame:
    """The first ``count`` impacts of a pressure record (:data:`IMPACT_COLUMNS`).

    One row per impact k = 1 .. count (column ``impact``), NaN where the record holds fewer
    impacts; ``count=None``: one row per impact the record has. The rule, on the sensor
    record ``(ts, ps)`` = :func:`sensor_record` at ``rate``:

    1. Threshold ``p_th``: ``threshold`` (Pa) when given; otherwise
       ``max(threshold_fraction x P_ref, 4 sigma)`` with the reference
       ``P_ref = max_t min{ps(t') : t <= t' <= t + min_duration}``, the highest level that the
       sensor record holds for ``min_duration`` (a window of samples spanning it), and
       ``sigma`` the noise scale :func:`solver.analysis.peaks.robust_noise_sigma` of ``ps``
       (4 = :data:`solver.analysis.peaks.DEFAULT_NOISE_FACTOR`). A spike shorter than
       ``min_duration`` cannot raise ``P_ref``, where it would raise a fraction of the record's
       maximum above the real impacts (tested); the noise floor keeps a record without an
       impact from having one. With ``P_ref <= 0`` there is no impact.
    2. Runs of samples with ``ps > p_th``; each run starts and ends at its threshold crossings,
       linearly interpolated (a run at an end of the record starts or ends there).
    3. Runs separated by gaps shorter than ``merge_gap`` form one impact (one impact can dip
       briefly below the threshold between its peak and a second hump).
    4. An impact counts when at least one of its runs lasts ``min_duration`` or longer; the
       others are spikes of the noise.
    5. ``start``, ``end``: the first and last crossing of the impact (s); ``peak_time``,
       ``peak_pressure``: the largest sensor sample in [start, end] and its time (s, Pa);
       ``impulse``: trapezoidal integral of the raw record over [start, end] (Pa s,
       :func:`solver.analysis.peaks._trapezoid_between`).

    Defaults, for the probe S1 of SPHERIC test 10:

    * ``threshold_fraction`` 0.1 (:data:`THRESHOLD_FRACTION`): the impulse in [start, end] is
      96.7 % of that of a Gaussian impact (``erf(sqrt(ln 10))``; above 0.146 it falls below
      95 %), and it stays above the shallow-water load that a sensor at the still-water level
      can carry between impacts (a few per cent of the impact level; at 4 % a film at 5 % of
      the reference joins two impacts into one, tested).
    * ``merge_gap`` 0.02 s (:data:`MERGE_GAP`): long enough for a dip between a peak and its
      second hump, 1.2 % of the 1.6365 s roll period between two impacts. A spike within
      ``merge_gap`` of an impact becomes part of it: it cannot be told from the impact's own
      short leading peak, which step 4 must keep (tested).
    * ``min_duration`` 2 ms (:data:`MIN_DURATION`): the probe pressure is evaluated at the
      solver's steps and interpolated linearly onto the output times, so a spike of one step
      dt is above any threshold for less than 2 dt, and one of two steps for less than 3 dt;
      with ``dt_max = cfl l0 / sqrt(2 g H)`` = 0.59 ms at l0 = 4 mm (cfl 0.2, H = 93 mm)
      that is 1.2 and 1.8 ms (tested). An impact stays above 10 % of its level much longer,
      while the wave runs up the wall past the sensor and back (a hump of sigma 4 ms, as in
      the tests: 17 ms). At coarser spacings pass
      ``min_duration > 2 dt_max`` (dt_max grows with l0: 2 ms covers one-step spikes up to
      l0 = 6.75 mm).

    ``df.attrs`` records ``threshold`` (Pa), ``reference`` (P_ref, Pa; NaN when ``threshold``
    is given), ``noise_sigma`` (Pa), ``threshold_fraction``, ``merge_gap``, ``min_duration``,
    ``rate`` and ``impacts_in_record`` (all impacts the record has, which may exceed count).
    Raises ValueError for bad input (:func:`sensor_record`) or bad parameters.
    """
    t, p = peaks._series(time, pressure)
    if count is not None and (isinstance(count, bool) or int(count) != count or count < 1):
        raise ValueError(f"count must be an integer >= 1 or None, got {count!r}")
    merge_gap = _positive("merge_gap", merge_gap, allow_zero=True)
    min_duration = _positive("min_duration", min_duration, allow_zero=True)
    ts, ps = sensor_record(t, p, rate)
    sigma = peaks.robust_noise_sigma(ps)
    if threshold is None:
        if not 0.0 < float(threshold_fraction) < 1.0:
            raise ValueError(f"threshold_fraction must be in (0, 1), got {threshold_fraction}")
        reference = _held_level(ts, ps, min_duration)
        level = max(threshold_fraction * reference, peaks.DEFAULT_NOISE_FACTOR * sigma)
        events = _events(ts, ps, level, merge_gap, min_duration) if reference > 0.0 else []
    else:
        reference, level = math.nan, _positive("threshold", threshold)
        events = _events(ts, ps, level, merge_gap, min_duration)

    count = len(events) if count is None else int(count)
    table = pd.DataFrame(np.nan, index=range(count), columns=IMPACT_COLUMNS)
    table["impact"] = np.arange(1, count + 1)
    for row, (start, end) in enumerate(events[:count]):
        inside = np.flatnonzero((ts >= start) & (ts <= end))
        top = inside[np.argmax(ps[inside])]
        impulse = peaks._trapezoid_between(t, p, start, end)
        table.loc[row, IMPACT_COLUMNS[1:]] = [start, end, ts[top], ps[top], impulse]
    table.attrs.update(
        threshold=float(level),
        reference=float(reference),
        noise_sigma=sigma,
        threshold_fraction=None if threshold is not None else float(threshold_fraction),
        merge_gap=merge_gap,
        min_duration=min_duration,
        rate=float(rate),
        impacts_in_record=len(events),
    )
    return table


#: columns of :func:`impact_table`
IMPACT_TABLE_COLUMNS = [
    "impact",
    "start",
    "end",
    "peak_time",
    "peak_pressure",
    "rise_time",
    "duration",
    "impulse",
]


def rise_time(time: ArrayLike, pressure: ArrayLike, start: float, peak_time: float) -> float:
    """10-90 % rise time (s) of one impact of a sensor record: from the last upward crossing of
    10 % of the peak before ``peak_time`` (searched back to ``start``) to the first crossing of
    90 % after it, both linearly interpolated between samples.  NaN when the record does not
    rise through both levels in [start, peak_time]."""
    t, p = np.asarray(time, float), np.asarray(pressure, float)
    inside = np.flatnonzero((t >= start) & (t <= peak_time))
    if inside.size < 2:
        return math.nan
    peak = p[inside[-1]]
    lo_level, hi_level = 0.1 * peak, 0.9 * peak
    seg_t, seg_p = t[inside[0] : inside[-1] + 1], p[inside[0] : inside[-1] + 1]
    below = np.flatnonzero(seg_p <= lo_level)
    if below.size == 0:
        return math.nan
    i = below[-1]  # the last sample at or below 10 %: the rise starts after it
    if i + 1 >= seg_p.size:
        return math.nan
    t10 = float(_crossings(seg_t, seg_p, lo_level, np.array([i]))[0])
    above = np.flatnonzero(seg_p[i + 1 :] >= hi_level)
    j = i + 1 + above[0]
    t90 = float(_crossings(seg_t, seg_p, hi_level, np.array([j - 1]))[0])
    return t90 - t10


def impact_table(
    time: ArrayLike,
    pressure: ArrayLike,
    threshold: float | None = None,
    merge_gap: float = MERGE_GAP,
    min_duration: float = MIN_DURATION,
    *,
    threshold_fraction: float = THRESHOLD_FRACTION,
    rate: float = SENSOR_RATE,
) -> pd.DataFrame:
    """Every impact of a probe record (:data:`IMPACT_TABLE_COLUMNS`), one row each in time
    order: the rule of :func:`find_impacts` (its keywords; ``merge_gap`` is the declustering
    gap: impacts closer than it are one), plus the 10-90 % ``rise_time`` of the sensor record
    before the peak (:func:`rise_time`, searched back to the end of the previous impact) and the
    ``duration`` end - start (s).  ``attrs`` as
    :func:`find_impacts`'s."""
    t, p = peaks._series(time, pressure)
    table = find_impacts(
        t,
        p,
        count=None,
        threshold=threshold,
        merge_gap=merge_gap,
        min_duration=min_duration,
        threshold_fraction=threshold_fraction,
        rate=rate,
    )
    ts, ps = sensor_record(t, p, rate)
    # the 10 % level may lie below the threshold: the rise is looked for back to the end of the
    # previous impact (the record's start for the first)
    since = np.concatenate(([ts[0]], table["end"].to_numpy()))[: len(table)]
    table["rise_time"] = [
        rise_time(ts, ps, s0, row.peak_time)
        for s0, row in zip(since, table.itertuples(index=False), strict=True)
    ]
    table["duration"] = table["end"] - table["start"]
    out = table[IMPACT_TABLE_COLUMNS].reset_index(drop=True)
    out.attrs.update(table.attrs)
    return out


def impact_statistics(time: ArrayLike, pressure: ArrayLike, count: int = 4, **rule) -> pd.DataFrame:
    """Run statistics (:data:`solver.analysis.statistics.RUN_STATISTIC_COLUMNS`) of the first
    ``count`` impacts of a probe record (:func:`find_impacts`; ``rule``: its keywords).

    Rows ``impact<k>_pressure`` (Pa, peak of the sensor record in impact k),
    ``impact<k>_time`` (s, time of that peak, the benchmark's impact time) and
    ``impact<k>_impulse`` (Pa s) for k = 1 .. count, in that order; NaN values for impacts
    the record does not have. The names keep the regression floor families
    (:func:`solver.analysis.statistics.floor_family`: pressure, time, impulse).
    """
    table = find_impacts(time, pressure, count, **rule)
    sensor = f"{table.attrs['rate'] / 1e3:g} kHz sensor record"
    rows = []
    for impact in table.itertuples(index=False):
        k = impact.impact
        rows += [
            (f"impact{k}_pressure", impact.peak_pressure, IMPACT_QUANTITIES["pressure"])
            + (f"peak of the {sensor} in impact {k} at the probe",),
            (f"impact{k}_time", impact.peak_time, IMPACT_QUANTITIES["time"])
            + (f"time of the peak of the {sensor} in impact {k} at the probe",),
            (f"impact{k}_impulse", impact.impulse, IMPACT_QUANTITIES["impulse"])
            + (f"pressure impulse of impact {k} at the probe (raw record, start to end)",),
        ]
    return pd.DataFrame(rows, columns=RUN_STATISTIC_COLUMNS)


def ensemble_summary(values: ArrayLike) -> dict[str, float]:
    """Summary of the finite values of one statistic over the members of an ensemble.

    ``members``: how many values are finite; over those, ``mean``, ``std`` (sample standard
    deviation, ``sqrt(sum (x - mean)^2 / (n - 1))``, ddof = 1; NaN for fewer than two),
    ``p5`` and ``p95`` (numpy.percentile with linear interpolation between order statistics,
    numpy's default "linear" method, Hyndman & Fan 1996 type 7). All NaN without members.
    """
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"members": 0, "mean": math.nan, "std": math.nan, "p5": math.nan, "p95": math.nan}
    p5, p95 = np.percentile(x, [5.0, 95.0], method="linear")
    return {
        "members": int(x.size),
        "mean": float(np.mean(x)),
        "std": float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
        "p5": float(p5),
        "p95": float(p95),
    }


def _statistic_order(statistic: str) -> tuple[int, int]:
    """Sort key of an impact statistic: impact number, then pressure, time, impulse."""
    match = IMPACT_STATISTIC.fullmatch(statistic)
    if match is None:
        raise ValueError(f"{statistic!r} is not an impact statistic (impact<k>_<quantity>)")
    return int(match.group(1)), list(IMPACT_QUANTITIES).index(match.group(2))


def impact_ensemble_table(members: pd.DataFrame) -> pd.DataFrame:
    """Ensemble summary (:data:`IMPACT_ENSEMBLE_COLUMNS`) of per-member impact statistics.

    ``members``: long form with the columns ``case, method, l0_mm, member, statistic, value``
    and only impact statistics (:func:`impact_statistics` rows). One output row per
    (case, method, l0_mm, statistic) with :func:`ensemble_summary` of the values over the
    members. Rows are sorted by case and method (alphabetically), then by l0_mm from coarse
    to fine (descending: the order of a convergence study), then by impact number and
    quantity (pressure, time, impulse). Raises ValueError for a missing column, a statistic
    that is not an impact statistic or a member listed twice for one statistic.
    """
    missing = [column for column in _MEMBER_COLUMNS if column not in members.columns]
    if missing:
        raise ValueError(f"members lacks the columns {missing}")
    keys = ["case", "method", "l0_mm", "statistic"]
    frame = members.assign(l0_mm=members["l0_mm"].astype(float))
    repeated = frame.duplicated(keys + ["member"])
    if repeated.any():
        first = frame[repeated].iloc[0]
        raise ValueError(f"member {first['member']!r} appears twice for {tuple(first[keys])}")
    rows = [
        (*key, *ensemble_summary(group["value"]).values()) for key, group in frame.groupby(keys)
    ]
    table = pd.DataFrame(rows, columns=IMPACT_ENSEMBLE_COLUMNS)
    order = table["statistic"].map(_statistic_order)
    table = table.assign(_impact=order.str[0], _quantity=order.str[1])
    table = table.sort_values(
        ["case", "method", "l0_mm", "_impact", "_quantity"],
        ascending=[True, True, False, True, True],
        kind="stable",
    )
    return table.drop(columns=["_impact", "_quantity"]).reset_index(drop=True)


#: columns of :func:`member_impacts`
MEMBER_IMPACT_COLUMNS = [
    "case",
    "method",
    "l0_mm",
    "member",
    "impact",
    "peak_pa",
    "time_s",
    "impulse_pa_s",
]

#: columns of :func:`measured_comparison`
MEASURED_COMPARISON_COLUMNS = [
    "method",
    "l0_mm",
    "impact",
    "members",
    "sim_peak_median_pa",
    "sim_peak_mean_pa",
    "sim_impulse_median_pa_s",
    "sim_impulse_mean_pa_s",
    "repetitions",
    "measured_median_pa",
    "measured_mean_pa",
    "measured_std_pa",
    "measured_p5_pa",
    "measured_p95_pa",
    "median_ratio",
    "measured_fraction_below",
]


def member_impacts(members: pd.DataFrame, case: str | None = None) -> pd.DataFrame:
    """Per-member impact values (:data:`MEMBER_IMPACT_COLUMNS`) from the study's member table.

    ``members``: long form with the columns ``case, method, l0_mm, member, statistic, value``
    (``reports/data/members.csv``; an optional ``completed`` column keeps the completed runs
    only, as the impacts table does). The rows of the impact statistics
    (:data:`IMPACT_STATISTIC`, written by :func:`impact_statistics`) of ``case`` (all cases
    when None) become one row per (case, method, l0_mm, member, impact) with ``peak_pa``,
    ``time_s`` and ``impulse_pa_s`` (NaN where a quantity is absent), sorted by case, method,
    spacing (coarse to fine), member and impact. Empty (with the columns) when none match.
    Raises ValueError for a missing column.
    """
    missing = [column for column in _MEMBER_COLUMNS if column not in members.columns]
    if missing:
        raise ValueError(f"members lacks the columns {missing}")
    keep = members["statistic"].astype(str).str.fullmatch(IMPACT_STATISTIC.pattern)
    if case is not None:
        keep &= members["case"] == case
    if "completed" in members.columns:
        keep &= members["completed"].astype(bool)
    frame = members[keep]
    if not len(frame):
        return pd.DataFrame(columns=MEMBER_IMPACT_COLUMNS)
    parts = frame["statistic"].str.extract(IMPACT_STATISTIC.pattern)
    frame = frame.assign(
        l0_mm=frame["l0_mm"].astype(float),
        member=frame["member"].astype(int),
        impact=parts[0].astype(int).to_numpy(),
        quantity=parts[1].to_numpy(),
        value=frame["value"].astype(float),
    )
    index = ["case", "method", "l0_mm", "member", "impact", "quantity"]
    wide = frame.groupby(index)["value"].first().unstack("quantity")
    names = {"pressure": "peak_pa", "time": "time_s", "impulse": "impulse_pa_s"}
    wide = wide.rename(columns=names).reindex(columns=list(names.values())).reset_index()
    wide.columns.name = None
    wide = wide.sort_values(
        ["case", "method", "l0_mm", "member", "impact"],
        ascending=[True, True, False, True, True],
        kind="stable",
    )
    return wide[MEMBER_IMPACT_COLUMNS].reset_index(drop=True)


def measured_comparison(simulated: pd.DataFrame, measured: pd.DataFrame) -> pd.DataFrame:
    """Simulated impact peaks against the measured repetitions, one row per (method, l0_mm,
    impact) of ``simulated`` (:data:`MEASURED_COMPARISON_COLUMNS`).

    ``simulated``: columns ``method, l0_mm, member, impact, peak_pa`` and optionally
    ``impulse_pa_s`` (e.g. :func:`member_impacts`); ``measured``: columns ``impact, peak_pa``
    (:func:`solver.analysis.experiments.spheric10_measured_peaks`, the 102 repetitions of
    SPHERIC test 10). Non-finite values are left out. Per row:

    * ``members``: simulated members with a finite peak; ``sim_peak_median_pa`` and
      ``sim_peak_mean_pa`` over them (with one member both are that realization's value);
      ``sim_impulse_median_pa_s`` and ``sim_impulse_mean_pa_s`` likewise (NaN without an
      impulse column: the benchmark publishes no impulse, so it has no measured counterpart);
    * ``repetitions``: measured repetitions of that impact; ``measured_median_pa``,
      ``measured_mean_pa``, ``measured_std_pa`` (ddof = 1), ``measured_p5_pa`` and
      ``measured_p95_pa`` (numpy.percentile, "linear"); all NaN when the impact has no
      measured repetition;
    * ``median_ratio``: ``sim_peak_median_pa / measured_median_pa``;
    * ``measured_fraction_below``: the fraction of the measured repetitions strictly below the
      simulated median (its percentile rank among the repetitions, 0 .. 1; 0.5 is the measured
      median, below 0.05 or above 0.95 outside the measured 5-95 % range).

    Rows sorted by method, spacing from coarse to fine, impact. Raises ValueError for a missing
    column or a member listed twice for one (method, l0_mm, impact).
    """
    need = {"simulated": (simulated, ["method", "l0_mm", "member", "impact", "peak_pa"])}
    need["measured"] = (measured, ["impact", "peak_pa"])
    for name, (table, columns) in need.items():
        missing = [column for column in columns if column not in table.columns]
        if missing:
            raise ValueError(f"{name} lacks the columns {missing}")
    keys = ["method", "l0_mm", "impact"]
    sim = simulated.assign(
        l0_mm=simulated["l0_mm"].astype(float), impact=simulated["impact"].astype(int)
    )
    repeated = sim.duplicated(keys + ["member"])
    if repeated.any():
        first = sim[repeated].iloc[0]
        raise ValueError(f"member {first['member']!r} appears twice for {tuple(first[keys])}")
    observed = {
        int(k): _finite(group["peak_pa"])
        for k, group in measured.groupby(measured["impact"].astype(int))
    }
    rows = []
    for (method, l0_mm, impact), group in sim.groupby(keys):
        peak = _finite(group["peak_pa"])
        impulse = _finite(group["impulse_pa_s"]) if "impulse_pa_s" in group else np.zeros(0)
        x = observed.get(int(impact), np.zeros(0))
        sim_median = float(np.median(peak)) if peak.size else math.nan
        if x.size:
            p5, p95 = np.percentile(x, [5.0, 95.0], method="linear")
            median = float(np.median(x))
            summary = [
                median,
                float(np.mean(x)),
                float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
                float(p5),
                float(p95),
                sim_median / median if median != 0.0 else math.nan,
                float(np.mean(x < sim_median)) if peak.size else math.nan,
            ]
        else:
            summary = [math.nan] * 7
        rows.append(
            [
                method,
                float(l0_mm),
                int(impact),
                int(peak.size),
                sim_median,
                float(np.mean(peak)) if peak.size else math.nan,
                float(np.median(impulse)) if impulse.size else math.nan,
                float(np.mean(impulse)) if impulse.size else math.nan,
                int(x.size),
                *summary,
            ]
        )
    table = pd.DataFrame(rows, columns=MEASURED_COMPARISON_COLUMNS)
    table = table.sort_values(keys, ascending=[True, False, True], kind="stable")
    return table.reset_index(drop=True)


def _finite(values) -> np.ndarray:
    """The finite values of a column as a float array."""
    x = np.asarray(values, dtype=float).ravel()
    return x[np.isfinite(x)]
