"""Impact tables and load statistics of the study (issue 37): every impact of every run, the
distributions fitted to the pooled impacts of the irregular-sea case, their return levels, and
the simulated SPHERIC 10 peaks against the measured repetitions.

- :func:`run_impact_table` (from :mod:`study.metrics`, where the run metrics use it): every
  impact of every probe of one run (:func:`solver.analysis.impacts.impact_table` under
  :func:`study.metrics.impact_rule`, the declustering gap a fraction of the forcing period),
  with the run's identity and whether the impact starts before the end of the motion's ramp;
- :func:`exposure` (also from :mod:`study.metrics`) and :func:`pooled_peaks`: the impacts a
  fit uses (after the ramp, every probe of the case's scene, every member) and the
  wall-seconds of sea state they come from;
- :func:`fit_rows`: per family the fitted parameters with their intervals, the goodness of fit
  and the return levels of the stated durations, at model scale and Froude-scaled (an
  illustration: impact pressures do not follow Froude scaling);
- :func:`exceedance_curves`: the empirical exceedance probabilities and the fitted curves with
  their bootstrap bands, which the exceedance figure draws;
- :func:`measured_comparison_rows`: the simulated SPHERIC 10 member peaks against the 102
  measured repetitions per impact (two-sample tests, the ratio of medians, the power of the
  comparison for the members there are, and the members that would detect a 10 % and a 20 %
  shift).

Pure functions over datasets and tables; the workflow's scripts read and write the files.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from solver.analysis import loads
from study.metrics import (  # noqa: F401  (the run-level part, re-exported)
    DECLUSTERING_PERIODS,
    IMPACT_COLUMNS,
    RUN_COLUMNS,
    exposure,
    forcing_period,
    ramp_end,
    run_impact_table,
)

#: shifts of the median whose detection the SPHERIC 10 comparison sizes (issue 37, part 3)
DETECTION_SHIFTS = (0.1, 0.2)

SECONDS_PER_HOUR = 3600.0


def pooled_peaks(table: pd.DataFrame, probes=None, variable="pressure") -> np.ndarray:
    """The peaks (Pa) of the impacts after the ramp in an ensemble's impact table, pooled over
    the members and the ``probes`` (default every probe in the table), of one ``variable``
    (the point probes' ``pressure`` by default; ``sensor_pressure``: the sensor faces)."""
    keep = table["after_ramp"].astype(bool) & (table["variable"] == variable)
    if probes is not None:
        keep &= table["probe"].isin(list(probes))
    values = table.loc[keep, "peak_pressure"].to_numpy(float)
    return values[np.isfinite(values)]


def fit_options(settings: dict) -> dict:
    """The keywords of :func:`solver.analysis.loads.fit` from the study's ``load_statistics``."""
    return {
        "confidence": float(settings.get("confidence", 0.9)),
        "bootstrap": int(settings.get("bootstrap", 200)),
        "gof_bootstrap": int(settings.get("bootstrap", 200)),
    }


def gpd_threshold(peaks: np.ndarray, quantile: float) -> float:
    """The threshold of the GPD fit: the ``quantile`` of the pooled peaks (Pa)."""
    return float(np.quantile(np.asarray(peaks, float), float(quantile)))


def family_fits(peaks: np.ndarray, settings: dict, seed: int = 0) -> dict[str, loads.Fit]:
    """The fits of ``settings['families']`` (:func:`solver.analysis.loads.fit`) to the pooled
    peaks; the GPD over the ``gpd_quantile`` of the peaks.  A family whose fit fails (too few
    values over the threshold) is left out."""
    out = {}
    for family in settings.get("families", ["weibull3", "gpd", "lognormal"]):
        threshold = (
            gpd_threshold(peaks, settings.get("gpd_quantile", 0.7)) if family == "gpd" else None
        )
        try:
            out[family] = loads.fit(
                peaks, family, seed=seed, threshold=threshold, **fit_options(settings)
            )
        except ValueError:
            continue
    return out


def impact_exceedance(fit: loads.Fit, n_total: int, probability: float) -> float:
    """The exceedance probability *under the fitted family* of the level exceeded by a fraction
    ``probability`` of all ``n_total`` impacts: the same for a family fitted to every peak; for
    the GPD, fitted to the ``fit.n`` peaks over its threshold, ``probability n_total / fit.n``
    (the peaks over the threshold are a fraction ``fit.n / n_total`` of the impacts).  NaN when
    the level lies below the GPD's threshold."""
    if fit.family != "gpd":
        return float(probability)
    conditional = float(probability) * n_total / fit.n
    return conditional if conditional < 1.0 else math.nan


def fit_rows(peaks: np.ndarray, rate: float, settings: dict, fits=None) -> pd.DataFrame:
    """Per fitted family (:func:`family_fits`): the parameters with their bootstrap and
    profile-likelihood intervals, the
    Anderson-Darling p-value (parametric bootstrap), and per duration D of
    ``settings['return_periods_h']`` (hours at model scale) the return level, the level
    exceeded once on average in D: ``P(X > x) = 1 / (rate D)``, ``rate`` the impacts per
    wall-second, with its interval (the bootstrap refits; the rate taken as known).  The same
    levels Froude-scaled to ``full_scale_factor`` s (an illustration): D hours at full scale are
    ``D / sqrt(s)`` hours of the model, and the pressure is ``s`` times the model's."""
    fits = family_fits(peaks, settings) if fits is None else fits
    scale = float(settings.get("full_scale_factor", 50.0))
    rows = []
    for family, result in fits.items():
        row = {
            "family": family,
            "n": result.n,
            "threshold_pa": result.threshold if result.threshold is not None else math.nan,
            "ad_p_value": result.ad_p_value,
        }
        for name, value in result.parameters.items():
            lo, hi = result.intervals[name]
            row[f"{name}"], row[f"{name}_lo"], row[f"{name}_hi"] = value, lo, hi
            # the profile-likelihood interval (solver.analysis.loads.profile_interval)
            row[f"{name}_profile_lo"], row[f"{name}_profile_hi"] = loads.profile_interval(
                result, name
            )
        for hours in settings.get("return_periods_h", [1, 3]):
            for label, duration, factor in (
                ("model", hours * SECONDS_PER_HOUR, 1.0),
                ("full_scale", hours * SECONDS_PER_HOUR / math.sqrt(scale), scale),
            ):
                p = impact_exceedance(result, len(peaks), 1.0 / (rate * duration))
                level, (lo, hi) = (
                    loads.return_level(result, p) if 0.0 < p < 1.0 else (math.nan, (math.nan,) * 2)
                )
                key = f"return_{hours:g}h_{label}"
                row[f"{key}_pa"] = level * factor
                row[f"{key}_lo_pa"] = lo * factor
                row[f"{key}_hi_pa"] = hi * factor
        rows.append(row)
    return pd.DataFrame(rows)


def exceedance_curves(
    peaks: np.ndarray, fits: dict[str, loads.Fit], smallest: float
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The empirical exceedance probabilities of the pooled peaks (Weibull plotting positions
    ``i / (n + 1)`` of the descending sample) and each fit's curve with its pointwise band
    (:func:`solver.analysis.loads.return_level` at 40 probabilities from 0.9 down to
    ``smallest``, log-spaced; the GPD's only below the fraction of the peaks over its
    threshold)."""
    x = np.sort(np.asarray(peaks, float))[::-1]
    n = x.size
    empirical = pd.DataFrame(
        {"peak_pa": x, "exceedance_probability": np.arange(1, n + 1) / (n + 1.0)}
    )
    rows = []
    for family, result in fits.items():
        for p in np.geomspace(0.9, smallest, 40):
            q = impact_exceedance(result, n, p)
            if not 0.0 < q < 1.0:
                continue
            level, (lo, hi) = loads.return_level(result, q)
            rows.append(
                {
                    "family": family,
                    "exceedance_probability": p,
                    "level_pa": level,
                    "level_lo_pa": lo,
                    "level_hi_pa": hi,
                }
            )
    return empirical, pd.DataFrame(rows)


def measured_comparison_rows(simulated: pd.DataFrame, measured: pd.DataFrame) -> pd.DataFrame:
    """The simulated impact peaks of SPHERIC 10 against the measured repetitions, per method,
    spacing and impact (:func:`solver.analysis.loads.compare_samples`): the members, the
    two-sample AD and KS p-values, the ratio of medians with its interval, the KS power
    (:func:`solver.analysis.loads.detection_power`, 5 % level) of that many members for a 10 % and
    a 20 % shift, and the members a power of 0.8 takes for those shifts
    (:func:`solver.analysis.loads.members_to_detect`).

    ``simulated``: :func:`solver.analysis.impacts.member_impacts` rows (``method, l0_mm,
    member, impact, peak_pa``); ``measured``: ``impact, peak_pa``
    (:func:`solver.analysis.experiments.spheric10_measured_peaks`)."""
    needed = {
        (impact, shift): loads.members_to_detect(sub["peak_pa"].to_numpy(float), shift)
        for impact, sub in measured.groupby("impact")
        for shift in DETECTION_SHIFTS
    }
    rows = []
    for (method, l0, impact), sub in simulated.groupby(["method", "l0_mm", "impact"]):
        reference = measured.loc[measured["impact"] == impact, "peak_pa"].to_numpy(float)
        values = sub["peak_pa"].to_numpy(float)
        values = values[np.isfinite(values)]
        if reference.size < 5:
            continue
        row = {"method": method, "l0_mm": float(l0), "impact": int(impact)}
        if values.size >= 2:
            row |= loads.compare_samples(values, reference)
        else:
            row |= {"members": int(values.size), "repetitions": int(reference.size)}
        for shift in DETECTION_SHIFTS:
            label = f"{shift * 100:.0f}pct"
            row[f"power_{label}"] = (
                loads.detection_power(reference, int(values.size), shift)
                if values.size >= 1
                else math.nan
            )
            row[f"members_for_{label}"] = needed.get((impact, shift))
        rows.append(row)
    return pd.DataFrame(rows)


def group_statistics(
    case: str, method: str, l0_mm: float, runs: pd.DataFrame, table: pd.DataFrame, settings: dict
) -> dict:
    """The load statistics of one method and spacing of ``case`` (the load_statistics rule):
    ``fits`` (:func:`fit_rows` with the group's identity: members, impacts, exposure, rate),
    ``points`` and ``lines`` (:func:`exceedance_curves`; None with fewer than 20 impacts) and
    a ``log`` line.  ``runs`` are the group's rows of the impact index, ``table`` its ensemble
    impact table.  Independent of the other groups, so the rule runs them side by side."""
    peaks = pooled_peaks(table)
    seconds = float(
        ((runs["end_time_s"] - runs["ramp_end_s"]).clip(lower=0) * runs["probes"]).sum()
    )
    identity = {
        "case": case,
        "method": method,
        "l0_mm": float(l0_mm),
        "members": int(len(runs)),
        "impacts": int(peaks.size),
        "exposure_s": seconds,
        "impact_rate_per_s": peaks.size / seconds if seconds > 0 else np.nan,
    }
    result = {
        "log": f"{method} {l0_mm:g} mm: {peaks.size} impacts in {seconds:.0f} s",
        "points": None,
        "lines": None,
    }
    if peaks.size < 20 or seconds <= 0:
        result["fits"] = pd.DataFrame([identity])
        return result
    rate = identity["impact_rate_per_s"]
    fitted = family_fits(peaks, settings)
    result["fits"] = fit_rows(peaks, rate, settings, fitted).assign(**identity)
    longest = max(settings.get("return_periods_h", [1, 3])) * SECONDS_PER_HOUR
    points, lines = exceedance_curves(peaks, fitted, 1.0 / (rate * longest))
    result["points"] = points.assign(method=method, l0_mm=float(l0_mm))
    result["lines"] = lines.assign(method=method, l0_mm=float(l0_mm))
    return result
