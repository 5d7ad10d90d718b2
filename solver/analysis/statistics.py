"""Period and ensemble statistics of wall-pressure loads, and the regression check on them.

Violent free-surface flow is chaotic: a change of round-off (another thread count, a start
perturbation of 1e-6 l0) moves a single impact peak by tens of per cent. So the project's
answers are statistics, as in experiments that repeat an impact ~100 times and publish
percentiles (Lobovsky et al. 2014, J. Fluids Struct. 48; SPHERIC benchmark 10, Souto-Iglesias
& Botia-Vera 2011). All functions take plain arrays or tables; the workflow, the regression
check and the tests use the same code.

Period statistics (:func:`period_statistics`)
---------------------------------------------
Per analysed forcing period (windows after the ramp, :func:`peaks.analyse_periods`): the
primary and secondary peak of the pressure smoothed by a centred 5 ms moving average
(:data:`SMOOTHING`; phase in [0, 1) of the period and smoothed pressure, Pa) and the impulse
(integral of the raw pressure over the period, Pa s). Over the periods: the circular median of
each phase (:func:`circular_median`) and the median and 10 / 90 percentiles of each pressure
and of the impulse. The phase-averaged pressure curve is :func:`peaks.phase_average`.

Impact statistics (:func:`impact_statistics`)
---------------------------------------------
For a dam break: the first impact at the probe (:func:`peaks.first_impact`): its start time
(s), the peak of the 5 ms-smoothed pressure inside it (Pa) and its impulse (Pa s).

Ensemble statistics (:func:`ensemble_table`)
--------------------------------------------
Members of an ensemble differ only by a start perturbation of the fluid particles
(``fluid.perturbation`` 1e-6 l0, ``fluid.seed``; member 0 is the exact lattice). For each
run statistic the ensemble gives the median (circular for phases), the 10 / 90 percentiles and
the *spread*, the root-mean-square deviation of the members from their median (circular
distances for phases, :func:`spread`).

Regression against bands (:func:`compare_bands`)
-----------------------------------------------
A statistic has *moved* when the median of the current members differs from the baseline
ensemble median by more than ``max(k x spread, floor)``; ``spread`` is the baseline
ensemble's, ``floor`` an absolute floor per statistic family (:data:`FLOOR_FAMILIES`: phases
in periods, times in s; pressures and impulses relative to the baseline median). ``k`` and
the floors are study-config values; workflow/config/config.yaml says why they are what they
are.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from solver.analysis import peaks

#: centred moving-average window (s) applied before the peaks are picked
SMOOTHING = 0.005

#: per-period quantities summarised over the periods of a sloshing run
PERIOD_QUANTITIES = (
    "primary_phase",
    "primary_pressure",
    "secondary_phase",
    "secondary_pressure",
    "impulse",
)

#: families of the regression floors: a statistic belongs to the first whose name it contains
FLOOR_FAMILIES = ("phase", "pressure", "impulse", "time")

#: columns of the per-run statistics table (long form)
RUN_STATISTIC_COLUMNS = ["statistic", "value", "units", "long_name"]

#: columns of :func:`ensemble_table`
ENSEMBLE_COLUMNS = [
    "case",
    "method",
    "l0_mm",
    "fingerprint",
    "statistic",
    "members",
    "completed",
    "median",
    "p10",
    "p90",
    "spread",
]


def is_phase(statistic: str) -> bool:
    """Phases are fractions of a period and live on a circle."""
    return "phase" in statistic


def floor_family(statistic: str) -> str:
    """The floor family (:data:`FLOOR_FAMILIES`) of a statistic name."""
    for family in FLOOR_FAMILIES:
        if family in statistic:
            return family
    raise ValueError(f"statistic {statistic!r} belongs to no floor family")


def wrap_phase(difference: ArrayLike) -> np.ndarray:
    """A phase difference wrapped into [-0.5, 0.5) of a period."""
    return np.mod(np.asarray(difference, float) + 0.5, 1.0) - 0.5


def circular_median(phases: ArrayLike) -> float:
    """Circular median of phases in periods: the sample phase that minimises the sum of the
    circular distances to all others (Fisher 1993, *Statistical analysis of circular data*,
    sec. 2.3.2); of two such samples the one first in sorted order. NaNs are ignored; NaN if
    none is left."""
    phi = np.asarray(phases, float)
    phi = np.sort(np.mod(phi[np.isfinite(phi)], 1.0))
    if phi.size == 0:
        return math.nan
    distance = np.abs(wrap_phase(phi[:, None] - phi[None, :])).sum(axis=1)
    return float(phi[int(np.argmin(distance))])


def _quantiles(values: np.ndarray, phase: bool) -> tuple[float, float, float]:
    """(median, p10, p90); for phases taken on the circle cut opposite the circular median."""
    if values.size == 0:
        return math.nan, math.nan, math.nan
    if not phase:
        p10, median, p90 = np.percentile(values, [10, 50, 90])
        return float(median), float(p10), float(p90)
    centre = circular_median(values)
    offsets = wrap_phase(values - centre)
    p10, p90 = np.percentile(offsets, [10, 90])
    return centre, float(np.mod(centre + p10, 1.0)), float(np.mod(centre + p90, 1.0))


def spread(values: ArrayLike, phase: bool = False) -> float:
    """The ensemble spread: the root-mean-square deviation of the finite values from their
    median, ``sqrt(sum (x - median)^2 / (n - 1))`` (circular distances from the circular
    median for phases); NaN for fewer than two finite values. A standard deviation, not a
    robust scale: a statistic whose members split between two modes (a primary and a
    secondary peak of similar height trading places) must get a wide band."""
    x = np.asarray(values, float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return math.nan
    if phase:
        deviation = wrap_phase(x - circular_median(x))
    else:
        deviation = x - np.median(x)
    return float(np.sqrt(np.sum(deviation**2) / (x.size - 1)))


def summarise_values(values: ArrayLike, phase: bool = False) -> dict[str, float]:
    """``{"median", "p10", "p90", "spread", "count"}`` of the finite values."""
    x = np.asarray(values, float)
    x = x[np.isfinite(x)]
    median, p10, p90 = _quantiles(x, phase)
    return {
        "median": median,
        "p10": p10,
        "p90": p90,
        "spread": spread(x, phase),
        "count": int(x.size),
    }


def period_table(
    time: ArrayLike, pressure: ArrayLike, period: float, start_time: float
) -> pd.DataFrame:
    """Per-period peaks of the 5 ms-smoothed pressure and the raw impulse
    (:func:`peaks.analyse_periods` with ``smoothing`` = :data:`SMOOTHING`)."""
    return peaks.analyse_periods(time, pressure, period, start_time, smoothing=SMOOTHING)


_UNITS = {"phase": "1", "pressure": "Pa", "impulse": "Pa s", "time": "s"}
_NAMES = {
    "primary_phase": "primary peak phase (fraction of the forcing period)",
    "secondary_phase": "secondary peak phase (fraction of the forcing period)",
    "primary_pressure": "primary peak of the 5 ms-smoothed pressure",
    "secondary_pressure": "secondary peak of the 5 ms-smoothed pressure",
    "impulse": "pressure impulse over one forcing period",
}


def period_statistics(table: pd.DataFrame) -> pd.DataFrame:
    """The run statistics (:data:`RUN_STATISTIC_COLUMNS`) of a :func:`period_table`.

    Phases: ``<quantity>_median`` (circular median over the periods). Pressures and the
    impulse: ``_median``, ``_p10``, ``_p90``. Plus ``impulse_mean`` (the impulse is close to
    Gaussian over the periods, and its mean resolves a shift with fewer periods than its
    median) and ``periods_analysed``.
    """
    rows = []
    for quantity in PERIOD_QUANTITIES:
        values = table[quantity].to_numpy(float) if len(table) else np.array([])
        summary = summarise_values(values, phase=is_phase(quantity))
        units = _UNITS[floor_family(quantity)]
        keys = ("median",) if is_phase(quantity) else ("median", "p10", "p90")
        for key in keys:
            name = f"{key} over the analysed periods of the {_NAMES[quantity]}"
            rows.append((f"{quantity}_{key}", summary[key], units, name))
    mean = float(np.mean(table["impulse"])) if len(table) else math.nan
    rows.append(
        ("impulse_mean", mean, "Pa s", f"mean over the analysed periods of the {_NAMES['impulse']}")
    )
    rows.append(("periods_analysed", float(len(table)), "1", "number of analysed periods"))
    return pd.DataFrame(rows, columns=RUN_STATISTIC_COLUMNS)


def impact_statistics(time: ArrayLike, pressure: ArrayLike) -> pd.DataFrame:
    """The first-impact statistics of a dam-break probe (:data:`RUN_STATISTIC_COLUMNS`):
    ``impact_time`` (s, start of the first impact, :func:`peaks.first_impact`),
    ``impact_pressure`` (Pa, peak of the 5 ms-smoothed pressure inside it) and
    ``impact_impulse`` (Pa s); NaN where the record has no impact."""
    values = dict.fromkeys(("impact_time", "impact_pressure", "impact_impulse"), math.nan)
    t = np.asarray(time, float)
    p = np.asarray(pressure, float)
    if t.size >= 10 and np.max(p) > 0.0:
        try:
            t0, t1, impulse = peaks.first_impact(t, p)
        except ValueError:
            t0 = math.nan
        if np.isfinite(t0):
            smooth = peaks.moving_average(t, p, SMOOTHING)
            window = (t >= t0) & (t <= t1)
            values.update(
                impact_time=t0,
                impact_pressure=float(np.max(smooth[window])) if window.any() else math.nan,
                impact_impulse=impulse,
            )
    names = {
        "impact_time": ("s", "start of the first impact at the probe"),
        "impact_pressure": ("Pa", "peak of the 5 ms-smoothed pressure in the first impact"),
        "impact_impulse": ("Pa s", "pressure impulse of the first impact"),
    }
    return pd.DataFrame(
        [(key, values[key], *names[key]) for key in names], columns=RUN_STATISTIC_COLUMNS
    )


#: scene keys that choose what a run records, not the flow: left out of the fingerprint, so
#: asking for snapshots or wall forces keeps a run in its ensemble and under its baseline
RECORDING_KEYS = ("outputs", "snapshots")


def scene_fingerprint(scene: dict[str, Any]) -> str:
    """12 hex digits identifying a scene up to its ensemble member (``fluid.perturbation``,
    ``fluid.seed`` and the seed of an irregular motion, ``motion.seed``, left out: members of
    different seeds are realizations of one sea state) and up to what it records
    (:data:`RECORDING_KEYS`): runs with the same fingerprint are members of one ensemble, and a
    baseline applies only to runs with its fingerprint."""
    scene = json.loads(json.dumps(scene, sort_keys=True, default=str))
    scene.get("fluid", {}).pop("perturbation", None)
    scene.get("fluid", {}).pop("seed", None)
    scene.get("motion", {}).pop("seed", None)
    for key in RECORDING_KEYS:
        scene.pop(key, None)
    text = json.dumps(scene, sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def ensemble_table(members: pd.DataFrame) -> pd.DataFrame:
    """Ensemble statistics (:data:`ENSEMBLE_COLUMNS`) of per-member run statistics.

    ``members`` has the columns ``case, method, l0_mm, fingerprint, member, completed,
    statistic, value``; one output row per (case, method, l0_mm, fingerprint, statistic) with
    the number of members, how many completed, and :func:`summarise_values` of the values of
    the completed members.
    """
    rows = []
    keys = ["case", "method", "l0_mm", "fingerprint", "statistic"]
    for key, group in members.groupby(keys, sort=True):
        done = group[group["completed"].astype(bool)]
        summary = summarise_values(done["value"].to_numpy(float), phase=is_phase(key[-1]))
        rows.append(
            (
                *key,
                int(group["member"].nunique()),
                int(done["member"].nunique()),
                summary["median"],
                summary["p10"],
                summary["p90"],
                summary["spread"],
            )
        )
    return pd.DataFrame(rows, columns=ENSEMBLE_COLUMNS)


#: columns of :func:`compare_bands`
BAND_COLUMNS = [
    "case",
    "method",
    "l0_mm",
    "statistic",
    "baseline_median",
    "baseline_spread",
    "baseline_members",
    "current_median",
    "current_members",
    "difference",
    "band",
    "moved",
    "note",
]


def band_width(statistic: str, median: float, spread: float, k: float, floors: dict) -> float:
    """``max(k x spread, floor)``; the floor of pressures and impulses is relative to the
    baseline median, that of phases (periods) and times (s) absolute."""
    family = floor_family(statistic)
    floor = float(floors[family])
    if family in ("pressure", "impulse"):
        floor *= abs(median)
    spread = spread if np.isfinite(spread) else 0.0
    return max(k * spread, floor)


def compare_bands(
    current: pd.DataFrame,
    baseline: pd.DataFrame,
    k: float,
    floors: dict[str, float],
    statistics: list[str] | None = None,
) -> pd.DataFrame:
    """Compare current ensemble statistics with a baseline ensemble (:data:`BAND_COLUMNS`).

    Both tables are :func:`ensemble_table` tables. Every current (case, method, l0_mm,
    fingerprint) group is checked against the baseline rows with the same key; ``statistics``
    (default: all the baseline has) restricts the statistics. A statistic moved when
    ``|current median - baseline median| > band`` (:func:`band_width`; phase differences
    wrapped), when its current value is missing but the baseline has one, or when fewer
    current members completed than ran while all baseline members completed. A current group
    with no baseline of its fingerprint is one row that moved (``note``: no baseline).
    """
    rows = []
    group_keys = ["case", "method", "l0_mm", "fingerprint"]
    current = current.assign(l0_mm=current["l0_mm"].astype(float))
    baseline = baseline.assign(l0_mm=baseline["l0_mm"].astype(float))
    for key, cur in current.groupby(group_keys, sort=True):
        base = baseline[(baseline[group_keys] == pd.Series(key, index=group_keys)).all(axis=1)]
        case, method, l0_mm, fingerprint = key
        if len(base) == 0:
            rows.append(
                (case, method, l0_mm, "*", *[math.nan] * 3, math.nan, int(cur["members"].max()))
                + (math.nan, math.nan, True, f"no baseline for scene {fingerprint}")
            )
            continue
        wanted = statistics if statistics is not None else list(base["statistic"])
        for statistic in wanted:
            b = base[base["statistic"] == statistic]
            c = cur[cur["statistic"] == statistic]
            if len(b) == 0:
                continue
            b, bm = b.iloc[0], float(b.iloc[0]["median"])
            cm = float(c.iloc[0]["median"]) if len(c) else math.nan
            members = int(c.iloc[0]["members"]) if len(c) else 0
            completed = int(c.iloc[0]["completed"]) if len(c) else 0
            band = band_width(statistic, bm, float(b["spread"]), k, floors)
            difference = cm - bm
            if is_phase(statistic):
                difference = float(wrap_phase(difference))
            note = ""
            moved = not abs(difference) <= band
            if not np.isfinite(bm):
                moved = np.isfinite(cm)
                note = "baseline has no value" if moved else ""
            elif not np.isfinite(cm):
                note = "no current value"
            if completed < members and int(b["completed"]) == int(b["members"]):
                moved, note = True, f"{members - completed} of {members} members stopped"
            rows.append(
                (case, method, l0_mm, statistic, bm, float(b["spread"]), int(b["members"]))
                + (cm, members, difference, band, bool(moved), note)
            )
    return pd.DataFrame(rows, columns=BAND_COLUMNS)


def band_report(table: pd.DataFrame, k: float, floors: dict[str, float]) -> str:
    """Plain-text summary of a :func:`compare_bands` table: what moved, or that nothing did."""
    rule = f"band = max({k:g} x baseline spread, floor {floors})"
    if len(table) == 0:
        return f"no statistic compared ({rule})"
    moved = table[table["moved"].astype(bool)]
    groups = table.groupby(["case", "method", "l0_mm"]).ngroups
    head = f"{len(table)} statistics of {groups} ensembles compared; {len(moved)} moved; {rule}"
    if len(moved) == 0:
        return head
    columns = ["case", "method", "l0_mm", "statistic", "baseline_median", "current_median"]
    columns += ["difference", "band", "note"]
    return head + "\n" + moved[columns].to_string(index=False, float_format="%.4g")
