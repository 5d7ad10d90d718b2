"""Study-level helpers for the Snakemake workflow: run set-up, per-run metrics, convergence.

Used by ``workflow/scripts/*.py``, the peak-timing regression check and the tests alike, so a
run is set up, and a metric computed, the same way everywhere.

Run set-up
----------
A *case* of the study configuration (``workflow/config/config.yaml``) names a built-in scene
and how to run it: ``scene``, ``kind`` (which metrics apply: ``dambreak``, ``lobovsky``,
``sloshing``, ``hydrostatic``), ``end`` (s) or ``periods`` (forcing periods, sloshing),
``output_interval`` (s), ``probe``, optional ``resonance`` (force at the linear natural period
T_1 of the tank and fill, :func:`solver.analysis.theory.sloshing_natural_period`), optional
``snapshots`` (else the scene's, dropped past the end), and ``set`` (extra ``key=value``
scene overrides). :func:`run_overrides` turns a case, a method and a spacing into the scene
overrides; :func:`build_scene` loads the scene.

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

from solver.analysis import peaks as peak_analysis
from solver.analysis import reference, theory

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


def spacing_label(l0_mm: float) -> str:
    """The spacing as it appears in result paths (``l0_<label>``): mm, shortest form."""
    return f"{float(l0_mm):g}"


def run_overrides(case: dict[str, Any], method: str, l0_mm: float) -> list[str]:
    """Scene overrides (``key=value``) for one run of ``case`` with ``method`` at ``l0_mm``."""
    from solver.scene import load_scene

    base = list(case.get("set", [])) + [f"method={method}"]
    scene = load_scene(case["scene"], base)
    extra = []
    period = None
    if case.get("resonance"):
        depth = max(block["y1"] for block in scene["fluid"]["blocks"]) - min(
            block["y0"] for block in scene["fluid"]["blocks"]
        )
        period = theory.sloshing_natural_period(scene["tank"]["length"], depth)
        extra.append(f"motion.period={period:.6g}")
    elif scene["motion"]["kind"] == "sway":
        period = scene["motion"]["period"]
    if "periods" in case:
        if period is None:
            raise ValueError(f"case {case['scene']}: 'periods' needs a sway motion")
        end = float(case["periods"]) * float(f"{period:.6g}")
    else:
        end = float(case["end"])
    end = float(f"{end:.6g}")
    snapshots = case.get("snapshots", scene.get("snapshots", []))
    snapshots = [float(s) for s in snapshots if float(s) <= end]
    extra += [
        f"resolution.l0={float(l0_mm) / 1000.0:.6g}",
        f"time.end={end:.6g}",
        f"time.output_interval={float(case['output_interval']):.6g}",
        "snapshots=[" + ", ".join(f"{s:.6g}" for s in snapshots) + "]",
    ]
    return base + extra


def build_scene(case: dict[str, Any], method: str, l0_mm: float) -> dict[str, Any]:
    """The validated scene of one run (:func:`run_overrides` applied)."""
    from solver.scene import load_scene

    return load_scene(case["scene"], run_overrides(case, method, l0_mm))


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
      Moyce Table 2), ``column_height_rms`` (H against Table 6, back-wall gauge),
      ``impact_time_s`` / ``impact_peak_pa`` / ``impact_impulse_pa_s`` of the first impact at
      the probe (:func:`solver.analysis.peaks.first_impact`), ``impact_noise`` (the project's
      noise measure over the impact, :func:`solver.analysis.peaks.pressure_noise`).
    * ``lobovsky``: the first-impact metrics at the probe.
    * ``sloshing``: per complete period after the ramp (:func:`peaks.analyse_periods`) at the
      probe: mean ``peak_pressure_pa`` (primary peak), circular-mean ``peak_phase`` in [0, 1),
      mean ``impulse_pa_s`` per period, mean ``peaks_per_period`` and ``peak_interval_s``,
      ``periods_analysed``, and ``pressure_noise`` over the analysed periods.
    * ``hydrostatic``: ``hydrostatic_error``: the largest relative error over the probes of the
      time-mean pressure over the second half of the run against rho g d (d below the initial
      surface), and ``final_max_speed``.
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
    out = dict.fromkeys(
        ("impact_time_s", "impact_peak_pa", "impact_impulse_pa_s", "impact_noise"), math.nan
    )
    t, p = _probe_series(ds, probe)
    if t.size < 10 or np.max(p) <= 0.0:
        return out
    try:
        t0, t1, impulse = peak_analysis.first_impact(t, p)
    except ValueError:
        return out
    window = (t >= t0) & (t <= t1)
    out.update(
        impact_time_s=t0,
        impact_peak_pa=float(np.max(p[window])) if np.any(window) else math.nan,
        impact_impulse_pa_s=impulse,
    )
    try:
        out["impact_noise"] = peak_analysis.pressure_noise(t, p, t0=t0, t1=max(t1, t0 + 0.02))
    except ValueError:
        pass
    return out


def ramp_end(scene: dict[str, Any]) -> float:
    """Time (s) the sway ramp ends: ``ramp_periods x period``."""
    motion = scene["motion"]
    return float(motion["ramp_periods"]) * float(motion["period"])


def period_table(ds, probe: str) -> pd.DataFrame:
    """:func:`peaks.analyse_periods` of the probe over the complete periods after the ramp.

    Empty (with the columns) when the run did not reach the end of one period after the ramp.
    """
    scene = _scene_of(ds)
    period = float(scene["motion"]["period"])
    t, p = _probe_series(ds, probe)
    start = ramp_end(scene)
    if t.size < 3 or t[-1] < start + period - 1e-9:
        return pd.DataFrame(columns=peak_analysis.PERIOD_COLUMNS)
    return peak_analysis.analyse_periods(t, p, period, start_time=start)


def _circular_mean(phases: np.ndarray) -> float:
    phases = phases[np.isfinite(phases)]
    if phases.size == 0:
        return math.nan
    angle = np.angle(np.mean(np.exp(2j * np.pi * phases)))
    return float(np.mod(angle / (2 * np.pi), 1.0))


def _sloshing(ds, scene, probe: str) -> dict[str, float]:
    table = period_table(ds, probe)
    out = {
        "peak_pressure_pa": math.nan,
        "peak_phase": math.nan,
        "impulse_pa_s": math.nan,
        "peaks_per_period": math.nan,
        "peak_interval_s": math.nan,
        "periods_analysed": float(len(table)),
        "pressure_noise": math.nan,
    }
    if len(table) == 0:
        return out
    out.update(
        peak_pressure_pa=float(np.nanmean(table["primary_pressure"])),
        peak_phase=_circular_mean(table["primary_phase"].to_numpy(float)),
        impulse_pa_s=float(np.mean(table["impulse"])),
        peaks_per_period=float(np.mean(table["n_peaks"])),
        peak_interval_s=float(np.nanmean(table["interval"]))
        if np.any(np.isfinite(table["interval"].to_numpy(float)))
        else math.nan,
    )
    t, p = _probe_series(ds, probe)
    t0 = float(table["t_start"].iloc[0])
    t1 = t0 + len(table) * float(scene["motion"]["period"])
    try:
        out["pressure_noise"] = peak_analysis.pressure_noise(t, p, t0=t0, t1=t1)
    except ValueError:
        pass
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


def compare_peaks(
    current: pd.DataFrame,
    baseline: pd.DataFrame,
    phase_tolerance: float,
    pressure_tolerance: float,
) -> pd.DataFrame:
    """Compare per-period peak tables with their baseline; one row per checked quantity.

    Both tables have the columns ``case, method, l0_mm, status, period_index, primary_phase,
    primary_pressure, secondary_phase, secondary_pressure``. Rows are matched on
    ``(case, method, l0_mm, period_index)``. A phase moved when its wrapped difference exceeds
    ``phase_tolerance`` (fraction of a period); a magnitude moved when the relative difference
    exceeds ``pressure_tolerance``; a run moved when its status or its number of periods
    changed. Returns columns ``case, method, l0_mm, period_index, quantity, baseline, current,
    difference, tolerance, moved``.
    """
    keys = ["case", "method", "l0_key", "period_index"]
    run_keys = ["case", "method", "l0_key"]
    current = current.assign(l0_key=current["l0_mm"].map(spacing_label))
    baseline = baseline.assign(l0_key=baseline["l0_mm"].map(spacing_label))
    rows = []

    def add(run, period, quantity, base, cur, difference, tolerance, moved):
        rows.append((*run, period, quantity, base, cur, difference, tolerance, bool(moved)))

    for run, base_run in baseline.groupby(run_keys, sort=True):
        cur_run = current[
            (current["case"] == run[0])
            & (current["method"] == run[1])
            & (current["l0_key"] == run[2])
        ]
        base_status = _status_key(str(base_run["status"].iloc[0]))
        cur_status = _status_key(str(cur_run["status"].iloc[0])) if len(cur_run) else "missing"
        add(run, -1, "status", base_status, cur_status, "", "same", base_status != cur_status)
        base_periods = base_run.dropna(subset=["period_index"])
        cur_periods = cur_run.dropna(subset=["period_index"])
        n_base, n_cur = len(base_periods), len(cur_periods)
        add(run, -1, "periods", n_base, n_cur, n_cur - n_base, 0, n_base != n_cur)
        merged = base_periods.merge(cur_periods, on=keys, suffixes=("_base", "_cur"))
        for _, r in merged.iterrows():
            period = int(r["period_index"])
            for rank in ("primary", "secondary"):
                bp, cp = float(r[f"{rank}_phase_base"]), float(r[f"{rank}_phase_cur"])
                if np.isfinite(bp) or np.isfinite(cp):
                    diff = float(np.mod(cp - bp + 0.5, 1.0) - 0.5)  # NaN if either is NaN
                    add(
                        run,
                        period,
                        f"{rank}_phase",
                        bp,
                        cp,
                        diff,
                        phase_tolerance,
                        not abs(diff) <= phase_tolerance,
                    )
                bm, cm = float(r[f"{rank}_pressure_base"]), float(r[f"{rank}_pressure_cur"])
                if np.isfinite(bm) or np.isfinite(cm):
                    rel = (cm - bm) / abs(bm) if bm else math.nan
                    add(
                        run,
                        period,
                        f"{rank}_pressure",
                        bm,
                        cm,
                        rel,
                        pressure_tolerance,
                        not abs(rel) <= pressure_tolerance,
                    )
    columns = [
        *run_keys,
        "period_index",
        "quantity",
        "baseline",
        "current",
        "difference",
        "tolerance",
        "moved",
    ]
    table = pd.DataFrame(rows, columns=columns).rename(columns={"l0_key": "l0_mm"})
    return table


def _status_key(status: str) -> str:
    return (
        "completed"
        if status == "completed"
        else "unstable"
        if status.startswith("unstable")
        else status
    )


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
    "sloshing": "peak_pressure_pa",
    "lobovsky": "impact_impulse_pa_s",
}


def runs_table(summaries: list[dict[str, Any]]) -> pd.DataFrame:
    """One flat row per run: :data:`RUN_COLUMNS`, cost, metrics and stability metrics."""
    rows = []
    for s in summaries:
        row = {k: v for k, v in s.items() if k not in ("metrics", "stability")}
        row.update({f"metric.{k}": v for k, v in s["metrics"].items()})
        row.update({f"stability.{k}": v for k, v in s["stability"].items()})
        rows.append(row)
    return pd.DataFrame(rows)


def metrics_long(summaries: list[dict[str, Any]]) -> pd.DataFrame:
    """Long table ``case, method, l0_mm, status, metric, value`` of the case metrics."""
    rows = [
        (s["case"], s["method"], s["l0_mm"], s["status"], name, value)
        for s in summaries
        for name, value in s["metrics"].items()
    ]
    return pd.DataFrame(rows, columns=["case", "method", "l0_mm", "status", "metric", "value"])


def convergence_table(metrics: pd.DataFrame) -> pd.DataFrame:
    """Observed order per (case, method, metric): :func:`observed_order`.

    Error metrics (:data:`ERROR_METRICS`) are fitted against their reference value 0 (the
    measurement or theory); every other metric by Richardson extrapolation of the three finest
    runs. ``reference`` says which; ``finest`` is the value of the finest stable run.
    """
    rows = []
    for (case, method, metric), group in metrics.groupby(["case", "method", "metric"], sort=False):
        group = group.sort_values("l0_mm")
        if metric == "periods_analysed":
            continue
        ref_value = 0.0 if metric in ERROR_METRICS else None
        result = observed_order(group["l0_mm"], group["value"], ref_value)
        finite = group[np.isfinite(group["value"].to_numpy(float))]
        rows.append(
            {
                "case": case,
                "method": method,
                "metric": metric,
                "spacings_mm": " ".join(f"{v:g}" for v in group["l0_mm"]),
                "values": " ".join(f"{v:.4g}" for v in group["value"]),
                "finest": float(finite["value"].iloc[0]) if len(finite) else math.nan,
                "reference": ERROR_METRICS.get(metric, "Richardson extrapolation (3 finest)")
                if result["method"] != "none"
                else "none",
                "order": result["order"],
                "extrapolated": result["extrapolated"],
                "note": result["note"],
            }
        )
    return pd.DataFrame(rows)


def work_precision_table(
    summaries: list[dict[str, Any]], convergence: pd.DataFrame
) -> pd.DataFrame:
    """One point per (case, method, spacing): job wall time and the error of the case's metric.

    For error metrics the error is the metric itself (against measurement or theory); for the
    others ``|f - f_ref| / |f_ref|`` with f_ref the Richardson-extrapolated value when an order
    was found, else the finest stable run of the same method (whose own error is then 0 and is
    left out of the log plot). ``error_definition`` says which.
    """
    rows = []
    for s in summaries:
        metric = WORK_PRECISION_METRIC[s["kind"]]
        value = s["metrics"].get(metric, math.nan)
        definition = metric
        if metric in ERROR_METRICS:
            error = value
            definition = f"{metric} (vs {ERROR_METRICS[metric]})"
        else:
            conv = convergence[
                (convergence["case"] == s["case"])
                & (convergence["method"] == s["method"])
                & (convergence["metric"] == metric)
            ]
            ref, how = math.nan, "finest run"
            if len(conv):
                if np.isfinite(conv["extrapolated"].iloc[0]):
                    ref, how = float(conv["extrapolated"].iloc[0]), "Richardson"
                else:
                    ref = float(conv["finest"].iloc[0])
            error = abs(value - ref) / abs(ref) if np.isfinite(ref) and ref else math.nan
            definition = f"relative error of {metric} vs {how}"
        rows.append(
            {
                "case": s["case"],
                "method": s["method"],
                "l0_mm": s["l0_mm"],
                "status": s["status"],
                "wall_time_s": s["job_wall_s"],
                "error": error,
                "error_definition": definition,
            }
        )
    return pd.DataFrame(rows)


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


def peak_baseline_rows(summary: dict[str, Any], periods: pd.DataFrame) -> pd.DataFrame:
    """The per-period peak rows of one sloshing run as stored in ``data/baselines/``."""
    columns = [
        "period_index",
        "primary_phase",
        "primary_pressure",
        "secondary_phase",
        "secondary_pressure",
    ]
    head = {
        "case": summary["case"],
        "method": summary["method"],
        "l0_mm": summary["l0_mm"],
        "status": summary["status"],
    }
    if len(periods) == 0:
        return pd.DataFrame([{**head, **dict.fromkeys(columns, math.nan)}])
    table = periods[columns].copy()
    for key, value in reversed(head.items()):
        table.insert(0, key, value)
    return table


#: columns of :func:`compare_peaks`
REGRESSION_COLUMNS = [
    "case",
    "method",
    "l0_mm",
    "period_index",
    "quantity",
    "baseline",
    "current",
    "difference",
    "tolerance",
    "moved",
]


def regression_report(table: pd.DataFrame) -> str:
    """Plain-text summary of a :func:`compare_peaks` table: what moved, or that nothing did."""
    if len(table) == 0:
        return "no baseline for this study: nothing compared (snakemake update_baselines)"
    moved = table[table["moved"].astype(bool)]
    runs = table.groupby(["case", "method", "l0_mm"]).ngroups
    head = f"{len(table)} quantities of {runs} runs compared; {len(moved)} moved"
    if len(moved) == 0:
        return head
    return head + "\n" + moved.to_string(index=False)


def summarise(ds, case_name: str, case: dict[str, Any], l0_mm: float) -> dict[str, Any]:
    """The summary of one run kept next to it (``summary.json``): :func:`run_summary`, the case
    ``kind``, the stability ``test`` and ``sweep_value`` (if any), :func:`case_metrics` and
    :func:`stability_metrics`."""
    summary = run_summary(ds, case_name, ds.attrs["method"], l0_mm)
    summary.update(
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


def add_benchmark(summary: dict[str, Any], benchmark_tsv: str) -> dict[str, Any]:
    """Add the job's wall time ``job_wall_s`` and ``max_rss_mb`` from Snakemake's benchmark."""
    bench = pd.read_csv(benchmark_tsv, sep="\t")
    summary = dict(summary)
    summary["job_wall_s"] = float(bench["s"].iloc[0])
    rss = pd.to_numeric(bench.get("max_rss", pd.Series([math.nan])), errors="coerce")
    summary["max_rss_mb"] = float(rss.iloc[0])
    return summary
