"""Per-run metrics and study tables: summaries, load statistics, convergence, work-precision.

Used by ``workflow/scripts/*.py``, the statistical regression check and the tests alike, so a
metric is computed the same way everywhere. The run set-up is :mod:`study.cases`.

Convergence
-----------
:func:`observed_order` estimates the observed order of convergence of a metric over three or
more spacings: against a reference value (a measurement or theory) by a least-squares fit of
``log |f - f_ref|`` on ``log h``, and without one by generalised Richardson extrapolation of the
three finest runs (any refinement ratios): ``p`` solves
``(f3 - f2) / (f2 - f1) = (h3^p - h2^p) / (h2^p - h1^p)`` (h1 finest), and
``f_extrap = f1 - (f2 - f1) h1^p / (h2^p - h1^p)``. A non-monotone sequence has no order.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from scipy import optimize

from solver.analysis import experiments, forces, impacts, reference, scoring, statistics, theory
from solver.analysis import peaks as peak_analysis

#: columns of the per-run summary table (one row per run)
RUN_COLUMNS = [
    "case",
    "method",
    "l0_mm",
    "status",
    "stable",
    "failure_time_s",
    "failure_reason",
    "end_time_s",
    "simulated_s",
    "steps",
    "particles",
    "wall_time_s",
    "particle_steps_per_s",
]


def parse_status(status: str) -> dict[str, Any]:
    """``{"stable", "failure_time_s", "failure_reason"}`` from a run's ``status`` attribute.

    ``completed`` is stable; ``unstable: <reason> at t=<s>`` is not, with its reason and time.
    """
    status = str(status)
    if status == "completed":
        return {"stable": True, "failure_time_s": math.nan, "failure_reason": ""}
    reason = status.split(":", 1)[1].strip() if ":" in status else status
    failure_time = math.nan
    if " at t=" in reason:
        reason, _, when = reason.rpartition(" at t=")
        try:
            failure_time = float(when.split()[0].rstrip("s"))
        except (ValueError, IndexError):
            failure_time = math.nan
    return {"stable": False, "failure_time_s": failure_time, "failure_reason": reason.strip()}


def run_summary(ds, case_name: str, method: str, l0_mm: float) -> dict[str, Any]:
    """One row of :data:`RUN_COLUMNS` for a run's probe dataset."""
    attrs = ds.attrs
    scene = _scene_of(ds)
    time = ds["time"].values
    row = {
        "case": case_name,
        "method": method,
        "l0_mm": float(l0_mm),
        "status": attrs["status"],
        **parse_status(attrs["status"]),
        "end_time_s": float(scene["time"]["end"]),
        "simulated_s": float(time[-1]) if time.size else 0.0,
        "steps": int(attrs["steps"]),
        "particles": int(attrs["particles"]),
        "wall_time_s": float(attrs["wall_time_s"]),
        "particle_steps_per_s": float(attrs["particle_steps_per_s"]),
    }
    return row


def _scene_of(ds) -> dict[str, Any]:
    import json

    return json.loads(ds.attrs["scene_json"])


def _probe_series(ds, probe: str, variable: str = "pressure") -> tuple[np.ndarray, np.ndarray]:
    t = ds["time"].values.astype(float)
    p = ds[variable].sel(probe=probe).values.astype(float)
    finite = np.isfinite(p)
    return t[finite], p[finite]


def _column(scene: dict[str, Any]) -> tuple[float, float]:
    """Width a and aspect n^2 of the (single) dam-break column of a scene."""
    block = scene["fluid"]["blocks"][0]
    width = block["x1"] - block["x0"]
    return width, (block["y1"] - block["y0"]) / width


def case_metrics(ds, case: dict[str, Any]) -> dict[str, float]:
    """Metrics of one run by its case ``kind`` (NaN where the run ended too early).

    * ``dambreak`` (Martin & Moyce geometry): ``surge_front_rms`` (RMS of Z against Martin &
      Moyce Table 2), ``column_height_rms`` (H against Table 6, back-wall gauge) and
      ``impact_noise`` (the project's noise measure over the first impact at the probe,
      :func:`solver.analysis.peaks.pressure_noise`).
    * ``lobovsky``: ``impact_noise``.
    * ``sloshing``: per complete period after the ramp (:func:`period_table`) at the probe:
      mean ``peaks_per_period`` and ``peak_interval_s``, and ``pressure_noise`` over the
      analysed periods.
    * ``rolling`` (a rolling tank, SPHERIC test 10): ``run_up_max`` (m), the highest water level
      over the run at the wall gauges in the tank frame, ``roof_clearance`` (m), the tank height
      minus it (negative: the run-up reached the roof), and ``impacts_found``, the number of
      impacts at the probe among the first four (:func:`solver.analysis.impacts.find_impacts`).
    * ``irregular`` (a tank under an irregular motion): ``impacts_found`` after the ramp at
      every probe and ``impact_rate`` per probe and second (the impact tables and fits:
      :mod:`study.loads`).
    * ``hydrostatic``: ``hydrostatic_error``: the largest relative error over the probes of the
      time-mean pressure over the second half of the run against rho g d (d below the initial
      surface), and ``final_max_speed``.

    The load statistics (impact peak, time and impulse; period medians and percentiles of the
    peaks and impulses) are :func:`run_statistics`.
    """
    kind = case["kind"]
    scene = _scene_of(ds)
    if kind == "dambreak":
        return {**_dambreak_front(ds, scene), **_impact(ds, case["probe"])}
    if kind == "lobovsky":
        return _impact(ds, case["probe"])
    if kind == "sloshing":
        return _sloshing(ds, scene, case["probe"])
    if kind == "hydrostatic":
        return _hydrostatic(ds, scene)
    if kind == "rolling":
        return _rolling(ds, scene, case["probe"])
    if kind == "irregular":
        return _irregular(ds, scene)
    raise ValueError(f"unknown case kind {kind!r}")


def _dambreak_front(ds, scene) -> dict[str, float]:
    a, n_squared = _column(scene)
    out = {"surge_front_rms": math.nan, "column_height_rms": math.nan}
    t = ds["time"].values.astype(float)
    if "surge_front" in ds:
        front = ds["surge_front"].values.astype(float)
        ok = np.isfinite(front)
        if np.count_nonzero(ok) > 2:
            try:
                out["surge_front_rms"] = reference.surge_front_rms(t[ok], front[ok], a)
            except ValueError:
                pass
    if "water_level" in ds and ds.sizes.get("gauge", 0):
        level = ds["water_level"].isel(gauge=0).values.astype(float)
        ok = np.isfinite(level)
        if np.count_nonzero(ok) > 2:
            try:
                out["column_height_rms"] = reference.column_height_rms(
                    t[ok], level[ok], a, n_squared
                )
            except ValueError:
                pass
    return out


def _impact(ds, probe: str) -> dict[str, float]:
    out = {"impact_noise": math.nan}
    t, p = _probe_series(ds, probe)
    if t.size < 10 or np.max(p) <= 0.0:
        return out
    try:
        t0, t1, _ = peak_analysis.first_impact(t, p)
        out["impact_noise"] = peak_analysis.pressure_noise(t, p, t0=t0, t1=max(t1, t0 + 0.02))
    except ValueError:
        pass
    return out


#: the default of the study key ``load_statistics.declustering_periods``: a quarter of the
#: forcing period, the merge gap of the regression metrics (:func:`impact_rule` explains
#: why an eighth split one impact in two)
DECLUSTERING_PERIODS = 0.25


def impact_rule(ds, declustering_periods: float = DECLUSTERING_PERIODS) -> dict[str, float]:
    """The impact rule of a run (:func:`solver.analysis.impacts.find_impacts`); the wet spells
    merge over ``declustering_periods`` forcing periods (the study key
    ``load_statistics.declustering_periods`` for the impact tables, :mod:`study.loads`; the
    regression metrics keep the default a quarter, the rule of their baselines).

    The shortest impact lasts ``MIN_DURATION`` or twice the run's longest time step, whichever
    is longer (the probe record interpolates between steps, so a spike of one step lasts up to
    two).  A forced tank's wave reaches a wall once per forcing period, so the wet spells of
    one impact are merged over gaps up to a quarter of the period (0.41 s for SPHERIC 10; its
    sensor is dry for about 1.2 s between impacts).  At l0 = 10 mm the 20 ms default split the
    second impact's tail, 36 ms after it, into an impact of its own; with the space potential
    free surface of the stabilised method (issue 36) the run-up after the impact holds S1 near
    ``rho g h`` for about 0.5 s and dips below it for up to 0.23 s (6 mm), which an eighth of
    the period (0.2 s) still split.

    The threshold is the same for every method and spacing: ``rho g h``, the pressure
    of the fill depth h (910 Pa for SPHERIC 10).  A sensor at the still-water level that reads
    more is loaded by a wave thrown at the wall; the first gentle wettings of the start read
    less (0.36-0.42 kPa at 10-15 mm).  A threshold relative to the record's own largest value
    (the default of :func:`~solver.analysis.impacts.find_impacts`) counted those wettings as
    impacts for the present method, whose peaks are lower, and not for the original method.
    """
    longest = float(np.nanmax(ds["dt"].to_numpy())) if "dt" in ds and ds["dt"].size else 0.0
    scene = _scene_of(ds)
    rule = {"min_duration": max(impacts.MIN_DURATION, 2.0 * longest)}
    period = forcing_period(scene)  # the peak period of an irregular motion
    if period:
        rule["merge_gap"] = max(impacts.MERGE_GAP, float(period) * float(declustering_periods))
    depth = max(block["y1"] for block in scene["fluid"]["blocks"])
    rule["threshold"] = scene["fluid"]["density"] * scene["gravity"] * depth
    return rule


def _irregular(ds, scene) -> dict[str, float]:
    """``impacts_found``: the impacts after the motion's ramp over every probe
    (:func:`run_impact_table`), and ``impact_rate`` (1/s): them per probe and
    second of sea state after the ramp."""
    table = run_impact_table(ds, dict.fromkeys(RUN_COLUMNS[:-2], ""))
    table = table[table["variable"] == "pressure"]
    found = float(table["after_ramp"].sum()) if len(table) else 0.0
    t = ds["time"].to_numpy()
    probes = int(ds.sizes.get("probe", 0))
    seconds = exposure(scene, [float(t[-1]) if t.size else 0.0], probes)
    return {"impacts_found": found, "impact_rate": found / seconds if seconds > 0 else math.nan}


def _rolling(ds, scene, probe: str) -> dict[str, float]:
    level = ds["water_level"].to_numpy().astype(float) if "water_level" in ds else np.array([])
    run_up = float(np.nanmax(level)) if np.isfinite(level).any() else math.nan
    t, p = _probe_series(ds, probe)
    found = impacts.find_impacts(t, p, **impact_rule(ds)) if t.size >= 10 else None
    return {
        "run_up_max": run_up,
        "roof_clearance": float(scene["tank"]["height"]) - run_up,
        "impacts_found": float(found["peak_pressure"].notna().sum()) if found is not None else 0.0,
    }


def period_table(ds, probe: str) -> pd.DataFrame:
    """:func:`statistics.period_table` of the probe (peaks of the 5 ms-smoothed pressure) over
    the complete periods after the ramp.

    Empty (with the columns) when the run did not reach the end of one period after the ramp.
    """
    scene = _scene_of(ds)
    period = float(scene["motion"]["period"])
    t, p = _probe_series(ds, probe)
    start = ramp_end(scene)
    if t.size < 3 or t[-1] < start + period - 1e-9:
        return pd.DataFrame(columns=peak_analysis.PERIOD_COLUMNS)
    return statistics.period_table(t, p, period, start)


def _sloshing(ds, scene, probe: str) -> dict[str, float]:
    table = period_table(ds, probe)
    out = {"peaks_per_period": math.nan, "peak_interval_s": math.nan, "pressure_noise": math.nan}
    if len(table) == 0:
        return out
    intervals = table["interval"].to_numpy(float)
    out.update(
        peaks_per_period=float(np.mean(table["n_peaks"])),
        peak_interval_s=float(np.nanmean(intervals)) if np.isfinite(intervals).any() else math.nan,
    )
    t, p = _probe_series(ds, probe)
    t0 = float(table["t_start"].iloc[0])
    t1 = t0 + len(table) * float(scene["motion"]["period"])
    try:
        out["pressure_noise"] = peak_analysis.pressure_noise(t, p, t0=t0, t1=t1)
    except ValueError:
        pass
    out.update(_force_balance(ds, t0, t1))
    return out


def _force_balance(ds, t0: float, t1: float) -> dict[str, float]:
    """The wall force balance over the analysed periods (solver.analysis.forces), for runs
    with ``outputs.wall_forces``: ``force_balance_error`` the RMS error of the 5 ms windows
    over the RMS momentum rate, for the method's pressure and (``_mps``, sub-flow runs) the
    MPS pressure."""
    out = {}
    for variable, suffix in (("wall_force", ""), ("wall_force_mps", "_mps")):
        if variable in ds:
            table = forces.force_balance(ds, variable, start=t0, end=t1)
            out[f"force_balance_error{suffix}"] = forces.balance_summary(table)["relative_error"]
    return out


def _hydrostatic(ds, scene) -> dict[str, float]:
    surface = max(block["y1"] for block in scene["fluid"]["blocks"])
    rho = scene["fluid"]["density"]
    g = scene["gravity"]
    t = ds["time"].values.astype(float)
    out = {"hydrostatic_error": math.nan, "final_max_speed": math.nan}
    if t.size < 4 or t[-1] < 0.5 * scene["time"]["end"]:
        return out
    late = t >= 0.5 * t[-1]
    errors = []
    for probe in ds["probe"].values:
        depth = surface - float(ds["probe_y"].sel(probe=probe))
        if depth <= 0:
            continue
        p = ds["pressure"].sel(probe=probe).values[late]
        expected = theory.hydrostatic_pressure(depth, rho, g)
        errors.append(abs(float(np.nanmean(p)) - expected) / expected)
    out["hydrostatic_error"] = max(errors) if errors else math.nan
    out["final_max_speed"] = float(ds["max_speed"].values[-1])
    return out


def stability_metrics(ds, case: dict[str, Any]) -> dict[str, float]:
    """Drift and noise of one stability run.

    * ``energy_drift``: ``(E_end - E_0) / E_0`` with E = kinetic + potential energy per unit
      depth (for a forced tank the energy is not conserved: read it as the net gain).
    * ``level_drift``: for a tank that is never forced and starts flat (``hydrostatic``), the
      change of the mean gauge water level over the run relative to the initial depth, the
      volume drift (the number of particles is constant, the volume they fill is not).
    * ``final_max_speed`` (m/s): the largest particle speed at the end, spurious motion at rest.
    * ``pressure_noise``: :func:`peaks.pressure_noise` of the probe from 10 % of the record
      to its end (to 90 % of it for an unstable run, whose last samples are the blow-up), with
      a window of 5 ms or 5 samples, whichever is longer.
    """
    t = ds["time"].values.astype(float)
    energy = (ds["kinetic_energy"] + ds["potential_energy"]).values.astype(float)
    out = {
        "energy_drift": math.nan,
        "level_drift": math.nan,
        "final_max_speed": math.nan,
        "pressure_noise": math.nan,
    }
    if t.size < 4:
        return out
    finite = np.isfinite(energy)
    if np.count_nonzero(finite) >= 2 and energy[finite][0] != 0:
        e = energy[finite]
        out["energy_drift"] = float((e[-1] - e[0]) / e[0])
    out["final_max_speed"] = float(ds["max_speed"].values[-1])
    if case["kind"] == "hydrostatic" and "water_level" in ds:
        level = ds["water_level"].mean("gauge").values.astype(float)
        ok = np.isfinite(level)
        if np.count_nonzero(ok) >= 2:
            out["level_drift"] = float((level[ok][-1] - level[ok][0]) / level[ok][0])
    tp, p = _probe_series(ds, case["probe"])
    if tp.size > 20:
        # over the first 90 % of an unstable run (its last samples are the blow-up) and with a
        # window of at least 5 samples (coarsely sampled runs)
        t1 = tp[-1] if ds.attrs["status"] == "completed" else 0.9 * tp[-1]
        window = max(0.005, 5.0 * float(np.median(np.diff(tp))))
        try:
            out["pressure_noise"] = peak_analysis.pressure_noise(
                tp, p, window=window, t0=0.1 * tp[-1], t1=t1
            )
        except ValueError:
            pass
    return out


def observed_order(
    spacings: list[float] | np.ndarray,
    values: list[float] | np.ndarray,
    reference_value: float | None = None,
) -> dict[str, Any]:
    """Observed order of convergence of a metric over spacings (module docstring).

    Returns ``{"order", "extrapolated", "method", "note"}``; ``method`` is ``reference`` (fit of
    the error against a measurement or theory), ``richardson`` (three finest runs) or ``none``.
    NaN values (unstable or too-short runs) are dropped first.
    """
    h = np.asarray(spacings, float)
    f = np.asarray(values, float)
    keep = np.isfinite(h) & np.isfinite(f)
    h, f = h[keep], f[keep]
    order = np.argsort(h)
    h, f = h[order], f[order]
    result = {"order": math.nan, "extrapolated": math.nan, "method": "none", "note": ""}
    if h.size < 2 or (reference_value is None and h.size < 3):
        result["note"] = f"{h.size} usable run(s); need {2 if reference_value is not None else 3}"
        return result
    if reference_value is not None:
        error = np.abs(f - reference_value)
        if np.any(error <= 0):
            result["note"] = "zero error at some spacing"
            return result
        slope = np.polyfit(np.log(h), np.log(error), 1)[0]
        result.update(order=float(slope), extrapolated=float(reference_value), method="reference")
        return result
    h1, h2, h3 = h[:3]
    f1, f2, f3 = f[:3]
    d21, d32 = f2 - f1, f3 - f2
    if d21 == 0 or d32 == 0 or np.sign(d21) != np.sign(d32):
        result["note"] = "not monotone in the three finest runs: no order"
        result["method"] = "richardson"
        return result
    ratio = d32 / d21

    def mismatch(p):
        return (h3**p - h2**p) / (h2**p - h1**p) - ratio

    try:
        p = optimize.brentq(mismatch, 0.05, 8.0)
    except ValueError:
        result["note"] = f"ratio {ratio:.3g} gives no order in [0.05, 8]"
        result["method"] = "richardson"
        return result
    extrapolated = f1 - d21 * h1**p / (h2**p - h1**p)
    result.update(order=float(p), extrapolated=float(extrapolated), method="richardson")
    return result


#: metrics that are already errors against a measurement or theory (reference value 0)
ERROR_METRICS = {
    "surge_front_rms": "Martin & Moyce (1952) measurement, Table 2",
    "column_height_rms": "Martin & Moyce (1952) measurement, Table 6",
    "hydrostatic_error": "hydrostatic theory rho g d",
}

#: the metric each case kind's error-against-run-time diagram uses
WORK_PRECISION_METRIC = {
    "dambreak": "surge_front_rms",
    "hydrostatic": "hydrostatic_error",
    "sloshing": "impulse_mean",
    "lobovsky": "impact_impulse",
    "rolling": "impact1_impulse",
    "irregular": "impact_impulse_median",
}


#: the scores against the measured trace in the error-against-run-time diagram (a panel each):
#: the method's own pressure at the left-wall P1 (P_ALE for the sub-flow method)
MEASURED_WORK_PRECISION = (
    (
        "measured_impulse_error_left",
        "vs measured: |impulse error|",
        "|impulse error| at P1 left vs the measured trace, periods 13-18",
    ),
    (
        "measured_rms_pressure_left",
        "vs measured: RMS (Pa)",
        "RMS (Pa) at P1 left vs the measured trace, periods 13-18",
    ),
)


def runs_table(summaries: list[dict[str, Any]]) -> pd.DataFrame:
    """One flat row per run: :data:`RUN_COLUMNS`, cost, metrics and stability metrics."""
    rows = []
    for s in summaries:
        row = {k: v for k, v in s.items() if k not in ("metrics", "stability")}
        row.update({f"metric.{k}": v for k, v in s["metrics"].items()})
        row.update({f"stability.{k}": v for k, v in s["stability"].items()})
        rows.append(row)
    return pd.DataFrame(rows)


def member_table(summaries: list[dict[str, Any]], run_stats: list[pd.DataFrame]) -> pd.DataFrame:
    """The member table of :func:`statistics.ensemble_table` for runs of the study: each run's
    load statistics (:func:`run_statistics`) and case metrics (:func:`case_metrics`)."""
    tables = []
    for summary, stats in zip(summaries, run_stats, strict=True):
        metrics = pd.DataFrame(
            {"statistic": list(summary["metrics"]), "value": list(summary["metrics"].values())}
        )
        both = pd.concat([stats[["statistic", "value"]], metrics], ignore_index=True)
        tables.append(member_statistics(summary, both))
    columns = ["case", "method", "l0_mm", "fingerprint", "member", "completed"]
    return pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=columns)


#: statistics left out of the convergence table: percentiles over periods (their medians are
#: in it) and counts
NOT_CONVERGED = ("_p10", "_p90", "periods_analysed", "impacts_found")


def _resolved(values: np.ndarray, spreads: np.ndarray) -> bool | None:
    """Whether successive spacings differ by more than twice their combined ensemble spread.

    A spacing without an ensemble (a single member, spread NaN) takes the largest spread known
    at the other spacings of the statistic: the realization scatter of neighbouring spacings is
    alike, and leaving it out would call any change resolved.  None when no spacing has one.
    """
    known = np.isfinite(spreads)
    if values.size < 2 or not known.any():
        return None
    filled = np.where(known, spreads, spreads[known].max())
    combined = np.sqrt(filled[1:] ** 2 + filled[:-1] ** 2)
    return bool(np.all(np.abs(np.diff(values)) > 2.0 * combined))


def convergence_table(ensemble: pd.DataFrame) -> pd.DataFrame:
    """Observed order per (case, method, statistic) from the ensemble medians
    (:func:`statistics.ensemble_table`), with their spreads.

    Error metrics (:data:`ERROR_METRICS`) are fitted against their reference value 0 (the
    measurement or theory); every other statistic by Richardson extrapolation of the three
    finest spacings (:func:`observed_order`). ``verdict`` says whether it converges:
    ``order p`` when an order was found and the spacings differ by more than twice their
    combined ensemble spread, ``within ensemble spread`` when they do not (the change with
    the spacing is not resolved by the ensemble), ``no order`` otherwise; ``(1 member)``
    marks a statistic without an ensemble spread, ``(spread from k of n spacings)`` one whose
    spread is known at some spacings only (:func:`_resolved`).
    """
    rows = []
    table = ensemble[~ensemble["statistic"].str.contains("|".join(NOT_CONVERGED))]
    for (case, method, statistic), group in table.groupby(
        ["case", "method", "statistic"], sort=False
    ):
        group = group.sort_values("l0_mm")
        values = group["median"].to_numpy(float)
        spreads = group["spread"].to_numpy(float)
        ref_value = 0.0 if statistic in ERROR_METRICS else None
        result = observed_order(group["l0_mm"], values, ref_value)
        finite = np.isfinite(values)
        resolved = _resolved(values[finite], spreads[finite])
        if resolved is False:
            verdict = "within ensemble spread"
        elif np.isfinite(result["order"]):
            verdict = f"order {result['order']:.2g}"
        else:
            verdict = "no order"
        if int(group["completed"].max()) < 2:
            verdict += " (1 member)"
        elif not np.all(np.isfinite(spreads[finite])):
            ensembles = int(np.isfinite(spreads[finite]).sum())
            verdict += f" (spread from {ensembles} of {int(finite.sum())} spacings)"
        rows.append(
            {
                "case": case,
                "method": method,
                "statistic": statistic,
                "members": int(group["members"].max()),
                "spacings_mm": " ".join(f"{v:g}" for v in group["l0_mm"]),
                "medians": " ".join(f"{v:.4g}" for v in values),
                "spreads": " ".join(f"{v:.2g}" for v in spreads),
                "finest": float(values[finite][0]) if finite.any() else math.nan,
                "reference": ERROR_METRICS.get(statistic, "Richardson extrapolation (3 finest)")
                if result["method"] != "none"
                else "none",
                "order": result["order"],
                "extrapolated": result["extrapolated"],
                "verdict": verdict,
                "note": result["note"],
            }
        )
    return pd.DataFrame(rows)


def work_precision_table(
    summaries: list[dict[str, Any]], ensemble: pd.DataFrame, convergence: pd.DataFrame
) -> pd.DataFrame:
    """One point per (case, method, spacing): the median job wall time of the members and the
    error of the case's statistic (:data:`WORK_PRECISION_METRIC`) from its ensemble median.

    For error metrics the error is the median itself (against measurement or theory,
    ``reference`` 0). For the others ``|f - f_ref| / |f_ref|``: with f_ref the
    Richardson-extrapolated value where the statistic converges with an order (verdict
    ``order p`` of :func:`convergence_table`), an *error vs the Richardson estimate*; else
    f_ref is the finest spacing's own median and the error is a *self-convergence difference*
    (zero at the finest spacing itself, which the log plot leaves out). ``reference`` is
    f_ref, ``error_bar`` the ensemble spread in the unit of the error, ``error_definition``
    says which reference; ``members`` the members run, ``completed`` those the median is from
    (1: one realization, no spread). Runs scored against the measured trace add a point per
    score of :data:`MEASURED_WORK_PRECISION` (case ``<case> vs measured: ...``). ``left_out``:
    why the point's case is left out of the figure (:func:`work_precision_left_out`), else "".
    """
    wall = pd.DataFrame(
        [(s["ensemble"], s["method"], float(s["l0_mm"]), s["job_wall_s"]) for s in summaries],
        columns=["case", "method", "l0_mm", "wall_time_s"],
    )
    kinds = {s["ensemble"]: s["kind"] for s in summaries}

    def ensemble_rows(case, method, statistic):
        return ensemble[
            (ensemble["case"] == case)
            & (ensemble["method"] == method)
            & (ensemble["statistic"] == statistic)
        ]

    def completed_of(row, times):
        if len(row) and "completed" in row:
            return int(row["completed"].iloc[0])
        return len(times)

    rows = []
    for (case, method, l0_mm), times in wall.groupby(["case", "method", "l0_mm"], sort=False):
        metric = WORK_PRECISION_METRIC[kinds[case]]
        rows_of_metric = ensemble_rows(case, method, metric)
        row = rows_of_metric[rows_of_metric["l0_mm"].astype(float) == l0_mm]
        value = float(row["median"].iloc[0]) if len(row) else math.nan
        spread = float(row["spread"].iloc[0]) if len(row) else math.nan
        if metric in ERROR_METRICS:
            ref = 0.0
            error, bar = value, spread
            definition = f"{metric} (vs {ERROR_METRICS[metric]})"
        else:
            conv = convergence[
                (convergence["case"] == case)
                & (convergence["method"] == method)
                & (convergence["statistic"] == metric)
            ]
            finite = rows_of_metric[np.isfinite(rows_of_metric["median"].to_numpy(float))]
            ref = math.nan
            definition = f"{metric}: self-convergence difference, no finite value"
            ordered = len(conv) and str(conv["verdict"].iloc[0]).startswith("order")
            if ordered and np.isfinite(conv["extrapolated"].iloc[0]):
                ref = float(conv["extrapolated"].iloc[0])
                definition = (
                    f"{metric}: relative error vs the Richardson estimate "
                    f"(order p = {float(conv['order'].iloc[0]):.2g})"
                )
            elif len(finite):
                finest = finite.loc[finite["l0_mm"].astype(float).idxmin()]
                ref = float(finest["median"])
                definition = (
                    f"{metric}: relative self-convergence difference vs the finest spacing "
                    f"(l0 = {float(finest['l0_mm']):g} mm)"
                )
            ok = np.isfinite(ref) and ref != 0
            error = abs(value - ref) / abs(ref) if ok else math.nan
            bar = spread / abs(ref) if ok else math.nan
        rows.append(
            {
                "case": case,
                "method": method,
                "l0_mm": l0_mm,
                "members": len(times),
                "completed": completed_of(row, times),
                "wall_time_s": float(times["wall_time_s"].median()),
                "error": error,
                "error_bar": bar,
                "reference": ref,
                "error_definition": definition,
            }
        )
        for statistic, name, definition in MEASURED_WORK_PRECISION:
            row = ensemble_rows(case, method, statistic)
            row = row[row["l0_mm"].astype(float) == l0_mm]
            if not len(row) or not np.isfinite(float(row["median"].iloc[0])):
                continue
            rows.append(
                {
                    "case": f"{case} {name}",
                    "method": method,
                    "l0_mm": l0_mm,
                    "members": len(times),
                    "completed": completed_of(row, times),
                    "wall_time_s": float(times["wall_time_s"].median()),
                    "error": abs(float(row["median"].iloc[0])),
                    "error_bar": float(row["spread"].iloc[0]),
                    "reference": 0.0,
                    "error_definition": definition,
                }
            )
    table = pd.DataFrame(rows, columns=WORK_PRECISION_COLUMNS)
    reasons = dict(work_precision_left_out(table))
    table["left_out"] = table["case"].map(reasons).fillna("")
    return table


#: columns of :func:`work_precision_table` (``left_out`` is added last)
WORK_PRECISION_COLUMNS = [
    "case",
    "method",
    "l0_mm",
    "members",
    "completed",
    "wall_time_s",
    "error",
    "error_bar",
    "reference",
    "error_definition",
]


def work_precision_left_out(points: pd.DataFrame) -> list[tuple[str, str]]:
    """The cases of a :func:`work_precision_table` without a positive finite error, which the
    error-against-run-time figure leaves out, each with the reason: ``(case, reason)``."""
    out = []
    for case, sub in points.groupby("case", sort=False):
        error = sub["error"].to_numpy(float)
        if np.any(np.isfinite(error) & (error > 0)):
            continue
        spacings = sorted({float(v) for v in sub["l0_mm"]})
        completed = sub["completed"].to_numpy(float) if "completed" in sub else np.ones(len(sub))
        if len(spacings) < 2:
            reason = (
                f"one spacing (l0 = {spacings[0]:g} mm): no self-convergence difference "
                "without a second spacing"
                if spacings
                else "no runs"
            )
        elif np.all(completed == 0):
            reason = "every member unstable: no statistic"
        elif not np.isfinite(error).any():
            reason = "no finite error (statistic missing or runs unstable)"
        else:
            reason = "zero error at every spacing"
        out.append((str(case), reason))
    return out


def stability_table(summaries: list[dict[str, Any]]) -> pd.DataFrame:
    """One row per stability run: outcome, failure time and reason, drifts, pressure noise."""
    rows = []
    for s in summaries:
        rows.append(
            {
                "test": s.get("test") or "finest spacing",
                "case": s["case"],
                "method": s["method"],
                "l0_mm": s["l0_mm"],
                "sweep_value": s.get("sweep_value", math.nan),
                "stable": bool(s["stable"]),
                "status": s["status"],
                "failure_time_s": s["failure_time_s"],
                "failure_reason": s["failure_reason"],
                "end_time_s": s["end_time_s"],
                "simulated_s": s["simulated_s"],
                **s["stability"],
            }
        )
    return pd.DataFrame(rows)


def summarise(ds, case_name: str, case: dict[str, Any], l0_mm: float) -> dict[str, Any]:
    """The summary of one run kept next to it (``summary.json``): :func:`run_summary`, the
    ensemble it belongs to (``ensemble``: the study case; ``member``; ``fingerprint``:
    :func:`statistics.scene_fingerprint`), the case ``kind``, the stability ``test`` and
    ``sweep_value`` (if any), :func:`case_metrics` and :func:`stability_metrics`."""
    summary = run_summary(ds, case_name, ds.attrs["method"], l0_mm)
    summary.update(
        ensemble=case.get("ensemble", case_name),
        member=int(case.get("member", 0)),
        fingerprint=statistics.scene_fingerprint(_scene_of(ds)),
        kind=case["kind"],
        test=case.get("test", ""),
        sweep_value=case.get("sweep_value", math.nan),
        metrics=case_metrics(ds, case),
        stability=stability_metrics(ds, case),
    )
    return summary


def period_table_of_case(ds, case: dict[str, Any]) -> pd.DataFrame:
    """:func:`period_table` of the case's probe for sloshing cases, else an empty table."""
    if case["kind"] == "sloshing":
        return period_table(ds, case["probe"])
    return pd.DataFrame(columns=peak_analysis.PERIOD_COLUMNS)


def run_statistics(ds, case: dict[str, Any]) -> pd.DataFrame:
    """The load statistics of one run (:data:`statistics.RUN_STATISTIC_COLUMNS`) by its case
    ``kind``: period statistics of the probe for ``sloshing``
    (:func:`statistics.period_statistics`), first-impact statistics for ``dambreak`` and
    ``lobovsky`` (:func:`statistics.impact_statistics`), the first four impacts for
    ``rolling`` (:func:`impacts.impact_statistics`), none for ``hydrostatic``."""
    if case["kind"] == "sloshing":
        table = statistics.period_statistics(period_table(ds, case["probe"]))
        return pd.concat([table, measured_scores(ds)], ignore_index=True)
    if case["kind"] in ("dambreak", "lobovsky"):
        return statistics.impact_statistics(*_probe_series(ds, case["probe"]))
    if case["kind"] == "rolling":
        return impacts.impact_statistics(*_probe_series(ds, case["probe"]), **impact_rule(ds))
    if case["kind"] == "irregular":
        return irregular_statistics(ds)
    return pd.DataFrame(columns=statistics.RUN_STATISTIC_COLUMNS)


#: the run statistics of an ``irregular`` case (:func:`irregular_statistics`)
IRREGULAR_STATISTICS = {
    "impact_peak_median": ("Pa", "median impact peak after the ramp, every probe"),
    "impact_peak_p90": ("Pa", "90 % point of the impact peaks after the ramp, every probe"),
    "impact_impulse_median": ("Pa s", "median impact impulse after the ramp, every probe"),
    "impact_rise_time_median": ("s", "median 10-90 % rise time after the ramp, every probe"),
}


def irregular_statistics(ds) -> pd.DataFrame:
    """Run statistics of a tank under an irregular motion (:data:`IRREGULAR_STATISTICS`): the
    median and 90 % point of the impact peaks after the ramp, pooled over the probes, the median
    impulse and rise time (:func:`run_impact_table`); NaN without an impact.  The
    distributions fitted to the members' impacts pooled: :mod:`study.loads`."""
    table = run_impact_table(ds, dict.fromkeys(RUN_COLUMNS[:-2], ""))
    table = table[table["variable"] == "pressure"]
    after = table[table["after_ramp"].astype(bool)] if len(table) else table

    def quantile(column, q):
        values = after[column].to_numpy(float) if len(after) else np.array([])
        values = values[np.isfinite(values)]
        return float(np.quantile(values, q)) if values.size else math.nan

    values = {
        "impact_peak_median": quantile("peak_pressure", 0.5),
        "impact_peak_p90": quantile("peak_pressure", 0.9),
        "impact_impulse_median": quantile("impulse", 0.5),
        "impact_rise_time_median": quantile("rise_time", 0.5),
    }
    return pd.DataFrame(
        [(key, values[key], *IRREGULAR_STATISTICS[key]) for key in IRREGULAR_STATISTICS],
        columns=statistics.RUN_STATISTIC_COLUMNS,
    )


def measured_scores(ds) -> pd.DataFrame:
    """The scores of a sloshing run against the measured trace of its scene
    (:func:`scoring.score_run`, issue 18) as run statistics: ``measured_impulse_error<s>``
    (ratio of the period means over periods 13-18 minus 1) and ``measured_rms_pressure<s>``
    (Pa) over the whole period, ``measured_wet_impulse_error<s>`` (1) and
    ``measured_wet_rms_pressure<s>`` (Pa) the same over the wet phase only (the phase bins
    where the measured trace reads at least ``scoring.WET_THRESHOLD_PA``, on the same
    alignment), ``<s>`` the probe's side (``_left``, ``_right``) and ``_mps`` for the MPS
    pressure of a sub-flow run. Empty when ``data/experiments/`` has no trace for the scene or
    the run does not cover 18 forcing periods."""
    measured = experiments.find_measured_series(_scene_of(ds)["name"], "P1")
    if measured is None:
        return pd.DataFrame(columns=statistics.RUN_STATISTIC_COLUMNS)
    rows = []
    for row in scoring.score_run(ds, measured):
        what = f"at {row['probe']} ({row['variable']}) against the measured trace"
        rows.append(
            (
                f"measured_impulse_error{row['suffix']}",
                row["impulse_error"],
                "1",
                f"impulse per period over periods 13-18 {what}, ratio minus 1",
            )
        )
        rows.append(
            (
                f"measured_rms_pressure{row['suffix']}",
                row["rms_pa"],
                "Pa",
                f"RMS of the phase-averaged pressure over periods 13-18 {what}",
            )
        )
        wet = f"on the wet phase (the bins where the trace is >= {scoring.WET_THRESHOLD_PA:g} Pa)"
        rows.append(
            (
                f"measured_wet_impulse_error{row['suffix']}",
                row["wet_impulse_error"],
                "1",
                f"impulse per period over periods 13-18 {wet} {what}, ratio minus 1",
            )
        )
        rows.append(
            (
                f"measured_wet_rms_pressure{row['suffix']}",
                row["wet_rms_pa"],
                "Pa",
                f"RMS of the phase-averaged pressure over periods 13-18 {wet} {what}",
            )
        )
    return pd.DataFrame(rows, columns=statistics.RUN_STATISTIC_COLUMNS)


#: columns of :func:`phase_average_of_case`
PHASE_AVERAGE_COLUMNS = ["phase", "mean_pa", "std_pa", "periods"]


def phase_average_of_case(ds, case: dict[str, Any], n_bins: int = 200) -> pd.DataFrame:
    """The phase-averaged probe pressure of a sloshing run over its analysed periods
    (:func:`peaks.phase_average` on ``n_bins`` bins: mean and standard deviation over the
    periods, Pa); empty for other kinds or a run without a complete analysed period."""
    table = period_table_of_case(ds, case)
    if len(table) == 0:
        return pd.DataFrame(columns=PHASE_AVERAGE_COLUMNS)
    t, p = _probe_series(ds, case["probe"])
    period = float(_scene_of(ds)["motion"]["period"])
    phase, mean, std = peak_analysis.phase_average(
        t, p, period, float(table["t_start"].iloc[0]), n_bins=n_bins
    )
    return pd.DataFrame({"phase": phase, "mean_pa": mean, "std_pa": std, "periods": len(table)})


def period_rows(summary: dict[str, Any], periods: pd.DataFrame) -> pd.DataFrame:
    """The per-period table of one run with its ``case, method, l0_mm, member, status``."""
    head = {key: summary[key] for key in ("case", "method", "l0_mm", "member", "status")}
    table = periods.copy()
    for key, value in reversed(head.items()):
        table.insert(0, key, value)
    return table


def member_statistics(summary: dict[str, Any], run_stats: pd.DataFrame) -> pd.DataFrame:
    """One run's statistics in the member table of :func:`statistics.ensemble_table`: keyed
    by its ensemble (the study case), method, spacing, fingerprint and member."""
    return pd.DataFrame(
        {
            "case": summary["ensemble"],
            "method": summary["method"],
            "l0_mm": float(summary["l0_mm"]),
            "fingerprint": summary["fingerprint"],
            "member": int(summary["member"]),
            "completed": bool(summary["stable"]),
            "statistic": run_stats["statistic"],
            "value": run_stats["value"].astype(float),
        }
    )


def add_benchmark(summary: dict[str, Any], benchmark_tsv: str) -> dict[str, Any]:
    """Add the job's wall time ``job_wall_s`` and ``max_rss_mb`` from Snakemake's benchmark."""
    bench = pd.read_csv(benchmark_tsv, sep="\t")
    summary = dict(summary)
    summary["job_wall_s"] = float(bench["s"].iloc[0])
    rss = pd.to_numeric(bench.get("max_rss", pd.Series([math.nan])), errors="coerce")
    summary["max_rss_mb"] = float(rss.iloc[0])
    return summary


# -- impact tables (issue 37): every impact of a run; the fits are study.loads

#: columns of a run's impact table: the run's identity, the probe, the impact
#: (:data:`solver.analysis.impacts.IMPACT_TABLE_COLUMNS`) and ``after_ramp``
RUN_COLUMNS = ["case", "ensemble", "member", "method", "l0_mm", "probe", "variable"]
IMPACT_COLUMNS = [*RUN_COLUMNS, *impacts.IMPACT_TABLE_COLUMNS, "after_ramp"]


def forcing_period(scene: dict) -> float | None:
    """The forcing period of a scene's motion (s): ``period`` of a sway or roll, ``peak_period``
    of an irregular motion; None for a tank at rest or a table."""
    motion = scene["motion"]
    value = motion.get("period") or motion.get("peak_period")
    return float(value) if value else None


def ramp_end(scene: dict) -> float:
    """The time (s) at which the motion's ramp ends: ``ramp_periods`` periods of a sway,
    ``ramp_time`` of a roll or an irregular motion, 0 otherwise."""
    motion = scene["motion"]
    if motion.get("ramp_periods") and motion.get("period"):
        return float(motion["ramp_periods"]) * float(motion["period"])
    return float(motion.get("ramp_time") or 0.0)


def run_impact_table(
    ds, identity: dict, declustering_periods: float = DECLUSTERING_PERIODS
) -> pd.DataFrame:
    """Every impact of every probe of the run ``ds`` (:data:`IMPACT_COLUMNS`), ``identity``
    the values of :data:`RUN_COLUMNS` but ``probe`` and ``variable``: the point probes
    (``pressure``) and the sensor faces (``sensor_pressure``, where the scene has
    ``outputs.sensor_faces``).  The rule is the run's
    (:func:`impact_rule`: the threshold rho g h of the fill, the shortest impact)
    with the wet spells merged over ``declustering_periods`` forcing periods; the peak is that of
    the probe as a 20 kHz sensor records it (:func:`solver.analysis.impacts.sensor_record`).
    A run that went unstable contributes the impacts before it stopped."""
    scene = _scene_of(ds)
    rule = impact_rule(ds, declustering_periods)
    end_of_ramp = ramp_end(scene)
    tables = []
    # the point probes, and the sensor faces where the run has them (outputs.sensor_faces:
    # the face mean, the sensor model of solver.probes.sensor_pressure)
    series = (
        [("pressure", "probe", str(p)) for p in ds["probe"].values] if "probe" in ds.dims else []
    )
    if "sensor_pressure" in ds and "sensor" in ds.dims:
        series += [("sensor_pressure", "sensor", str(s)) for s in ds["sensor"].values]
    for variable, dim, name in series:
        t = ds["time"].values.astype(float)
        p = ds[variable].sel({dim: name}).values.astype(float)
        finite = np.isfinite(p)
        t, p = t[finite], p[finite]
        if t.size < 10:
            continue
        table = impacts.impact_table(t, p, **rule)
        if not len(table):
            continue
        table.insert(0, "variable", variable)
        table.insert(0, "probe", name)
        for key in reversed(RUN_COLUMNS[:-2]):
            table.insert(0, key, identity[key])
        table["after_ramp"] = table["start"] >= end_of_ramp
        tables.append(table)
    if not tables:
        return pd.DataFrame(columns=IMPACT_COLUMNS)
    return pd.concat(tables, ignore_index=True)[IMPACT_COLUMNS]


def exposure(scene: dict, end_times, probes: int) -> float:
    """Wall-seconds of sea state behind a pooled sample: per member its end time less the end
    of the ramp, summed over the members, times the number of probes pooled (s)."""
    start = ramp_end(scene)
    return float(sum(max(float(end) - start, 0.0) for end in end_times)) * int(probes)
