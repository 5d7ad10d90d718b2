"""The report's headline, generated from the study tables: the findings as sentences with
their numbers (:func:`findings`) and every check that has a tolerance with its verdict
(:func:`checks_table`: PASS or FAIL, so that a failing row is marked in the report).

Nothing here is hand-written: each number is read from the study's tables (``ensemble``,
``members``, ``runs``, ``regression``), the measured series under ``data/experiments/`` or
the benchmark records; a statistic of one member is called one realization, a statistic of an
ensemble is given with its spread (the RMS deviation of the members from their median,
:func:`solver.analysis.statistics.ensemble_table`).

The tolerances and where each comes from are :data:`TOLERANCES`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from solver.methods import METHODS

#: how the sentences name each method's pressure
METHOD_NAME = {
    "original": "the original MPS method",
    "subflow": "the paper's present method (P_ALE)",
    "stabilised": "the stabilised method",
}

#: the checks' tolerances: key -> (bound, the document or test the bound comes from, where
#: its reason is given)
TOLERANCES = {
    "hydrostatic_error": (
        0.02,
        "docs/still_water.md",
    ),
    "still_speed": (
        0.02,
        "docs/still_water.md",
    ),
    "surge_front_rms": (
        0.45,
        "tests/test_dambreak.py",
    ),
    "noise_ratio": (
        1.0 / 3.0,
        "docs/subflow.md, docs/stabilised.md",
    ),
    "impulse_ratio_stabilised": (
        0.05,
        "docs/stabilised.md",
    ),
    "impulse_ratio_subflow": (
        0.10,
        "docs/subflow.md",
    ),
}

PASS, FAIL = "PASS", "FAIL"
#: the columns of :func:`checks_table`
CHECK_COLUMNS = [
    "check",
    "case",
    "method",
    "l0_mm",
    "members",
    "value",
    "tolerance",
    "verdict",
    "source",
]


@dataclass(frozen=True)
class Value:
    """An ensemble statistic: the median of the completed members, their spread (NaN for one
    member) and how many completed."""

    median: float
    spread: float
    members: int

    def text(self, fmt: str = "{:.3g}", unit: str = "") -> str:
        """``123 Pa (one realization)`` or ``123 +- 4 Pa (3 members)``."""
        unit = f" {unit}" if unit else ""
        if not np.isfinite(self.median):
            return "not computed"
        head = fmt.format(self.median)
        if self.members > 1 and np.isfinite(self.spread):
            return f"{head} +- {fmt.format(self.spread).lstrip('+')}{unit} ({self.members} members)"
        return f"{head}{unit} (one realization)" if self.members == 1 else f"{head}{unit}"


def value(ensemble: pd.DataFrame, case: str, method: str, l0_mm, statistic: str):
    """The :class:`Value` of one ensemble row, None when the study has no such row."""
    rows = ensemble[
        (ensemble["case"] == case)
        & (ensemble["method"] == method)
        & (ensemble["l0_mm"].astype(float) == float(l0_mm))
        & (ensemble["statistic"] == statistic)
    ]
    if not len(rows):
        return None
    row = rows.iloc[0]
    return Value(float(row["median"]), float(row["spread"]), int(row["completed"]))


def _cases(variant: dict, *kinds: str) -> list[tuple[str, dict]]:
    return [(name, spec) for name, spec in variant["cases"].items() if spec["kind"] in kinds]


def _methods(variant: dict) -> list[str]:
    """The variant's methods in registry order (original first)."""
    return [m for m in METHODS if m in variant["methods"]]


def _finest(spec: dict) -> float:
    return float(min(spec["spacings_mm"]))


def _row(check, case, method, l0_mm, found: Value | None, bound, key, relation="<=") -> dict:
    """One check row: the value against ``relation bound``, its verdict and the source."""
    number = found.median if found is not None else math.nan
    if not np.isfinite(number):
        verdict = "not computed"
    elif relation == "<=":
        verdict = PASS if number <= bound else FAIL
    else:  # "within": |value| <= bound
        verdict = PASS if abs(number) <= bound else FAIL
    tolerance = f"<= {bound:.3g}" if relation == "<=" else f"within +-{bound:.3g}"
    return {
        "check": check,
        "case": case,
        "method": method,
        "l0_mm": l0_mm,
        "members": _members_text(found.members if found is not None else 0),
        "value": number,
        "tolerance": tolerance,
        "verdict": verdict,
        "source": TOLERANCES[key][1],
    }


def _members_text(members: int) -> str:
    """The members column of a check: the count, and 'one realization' for one."""
    return "1: one realization" if members == 1 else str(members)


def _fluid_depth(spec: dict) -> tuple[float, float]:
    """(fluid depth H of the case's scene, m; gravity g, m/s^2)."""
    from solver.scene import load_scene

    scene = load_scene(spec["scene"], spec.get("set", []))
    return max(block["y1"] for block in scene["fluid"]["blocks"]) - min(
        block["y0"] for block in scene["fluid"]["blocks"]
    ), float(scene["gravity"])


def ratio(numerator: Value | None, denominator: Value | None) -> Value | None:
    """The ratio of two ensemble medians (the spread left out: NaN), None when one is
    missing; its member count is the smaller of the two."""
    if numerator is None or denominator is None or denominator.median == 0:
        return None
    members = min(numerator.members, denominator.members)
    return Value(numerator.median / denominator.median, math.nan, members)


def checks_table(
    tables: dict[str, pd.DataFrame],
    variant: dict,
    bench: dict | None = None,
    throughput_targets: dict[str, float] | None = None,
) -> pd.DataFrame:
    """Every check of the study that has a tolerance (:data:`TOLERANCES`), per case and method
    at the case's finest spacing: the ensemble median, the tolerance, PASS / FAIL and where
    the tolerance comes from; then the runs that completed, the statistical regression and,
    where the variant runs the benchmark, its throughput against ``throughput_targets``
    (method -> particle-steps/s at l0 = 2.5 mm)."""
    ensemble = tables["ensemble"]
    methods = _methods(variant)
    rows = []
    for case, spec in _cases(variant, "hydrostatic"):
        l0 = _finest(spec)
        depth, g = _fluid_depth(spec)
        speed_bound = 0.02 * math.sqrt(g * depth)
        for method in methods:
            rows.append(
                _row(
                    "still water: time-mean probe pressure error / (rho g d)",
                    case,
                    method,
                    l0,
                    value(ensemble, case, method, l0, "hydrostatic_error"),
                    TOLERANCES["hydrostatic_error"][0],
                    "hydrostatic_error",
                )
            )
            speed = _row(
                f"still water: largest fluid speed at the end (m/s), H = {depth:g} m",
                case,
                method,
                l0,
                value(ensemble, case, method, l0, "final_max_speed"),
                speed_bound,
                "still_speed",
            )
            rows.append(speed)
    for case, spec in _cases(variant, "dambreak"):
        l0 = _finest(spec)
        reference_noise = value(ensemble, case, "original", l0, "impact_noise")
        reference_impulse = value(ensemble, case, "original", l0, "impact_impulse")
        for method in methods:
            rows.append(
                _row(
                    "dam break: surge-front RMS against Martin & Moyce",
                    case,
                    method,
                    l0,
                    value(ensemble, case, method, l0, "surge_front_rms"),
                    TOLERANCES["surge_front_rms"][0],
                    "surge_front_rms",
                )
            )
            if method == "original":
                continue
            rows.append(
                _row(
                    "dam break: impact noise / the original's",
                    case,
                    method,
                    l0,
                    ratio(value(ensemble, case, method, l0, "impact_noise"), reference_noise),
                    TOLERANCES["noise_ratio"][0],
                    "noise_ratio",
                )
            )
            key = f"impulse_ratio_{method}"
            if key in TOLERANCES:
                found = ratio(
                    value(ensemble, case, method, l0, "impact_impulse"), reference_impulse
                )
                if found is not None:
                    found = Value(found.median - 1.0, math.nan, found.members)
                rows.append(
                    _row(
                        "dam break: first-impact impulse / the original's - 1",
                        case,
                        method,
                        l0,
                        found,
                        TOLERANCES[key][0],
                        key,
                        relation="within",
                    )
                )
    runs = tables["runs"]
    study_runs = runs[runs["case"].isin(variant["cases"]) | runs["ensemble"].isin(variant["cases"])]
    for method in methods:
        mine = study_runs[study_runs["method"] == method]
        done = int(mine["stable"].astype(bool).sum())
        rows.append(
            {
                "check": "runs of the study cases that completed (guards not fired)",
                "case": "all",
                "method": method,
                "l0_mm": math.nan,
                "members": str(len(mine)),
                "value": float(done),
                "tolerance": f"= {len(mine)}",
                "verdict": PASS if done == len(mine) else FAIL,
                "source": "solver/guards.py",
            }
        )
    regression = tables.get("regression")
    if regression is not None and len(regression):
        moved = int(regression["moved"].astype(bool).sum())
        rows.append(
            {
                "check": "statistics that moved out of their baseline band",
                "case": ", ".join(sorted(set(regression["case"]))),
                "method": "all",
                "l0_mm": math.nan,
                "members": str(len(regression)),
                "value": float(moved),
                "tolerance": "= 0",
                "verdict": PASS if moved == 0 else FAIL,
                "source": "data/baselines/",
            }
        )
    rows += _throughput_rows(bench, throughput_targets or {})
    return pd.DataFrame(rows, columns=CHECK_COLUMNS)


#: the spacing at which the benchmark's throughput targets hold (mm)
TARGET_SPACING_MM = 2.5


def _throughput_rows(bench: dict | None, targets: dict[str, float]) -> list[dict]:
    """One check per method of the benchmark (``bench --quick``) at l0 = 2.5 mm: its
    particle-steps per second against the method's target."""
    if bench is None or not len(bench.get("throughput", [])):
        return []
    rows = []
    table = bench["throughput"]
    at = table[np.isclose(1000 * table["l0"].astype(float), TARGET_SPACING_MM)]
    for r in at.itertuples():
        target = targets.get(r.method)
        if target is None:
            continue
        speed = float(r.particle_steps_per_s)
        rows.append(
            {
                "check": f"throughput, particle-steps/s ({int(r.threads)} threads)",
                "case": "bench --quick",
                "method": r.method,
                "l0_mm": TARGET_SPACING_MM,
                "members": "",
                "value": speed,
                "tolerance": f">= {target:.3g}",
                "verdict": PASS if speed >= target else FAIL,
                "source": "docs/performance.md",
            }
        )
    return rows


def _percent(v: float) -> str:
    return f"{v:+.1%}" if np.isfinite(v) else "n/a"


#: the pressures scored against the measured trace: (method, statistic suffix) in the order
#: the findings name them; the MPS pressure of a present run is the original's (the sub-flow
#: moves no particle), so it is not named twice
SCORED = (("stabilised", ""), ("original", ""), ("subflow", ""))


def measured_trace_scores(ensemble: pd.DataFrame, case: str, l0_mm: float) -> pd.DataFrame:
    """Per scored pressure (:data:`SCORED`) and wall: impulse error, RMS (Pa) and, where the
    scoring has them, the wet-phase impulse error and RMS; ensemble medians and members."""
    rows = []
    for method, suffix in SCORED:
        for wall in ("left", "right"):
            found = {}
            for name, statistic in (
                ("impulse_error", "measured_impulse_error"),
                ("rms_pa", "measured_rms_pressure"),
                ("wet_impulse_error", "measured_wet_impulse_error"),
                ("wet_rms_pa", "measured_wet_rms_pressure"),
            ):
                v = value(ensemble, case, method, l0_mm, f"{statistic}_{wall}{suffix}")
                found[name] = v.median if v is not None else math.nan
                if name == "impulse_error":
                    found["members"] = v.members if v is not None else 0
                    found["impulse_spread"] = v.spread if v is not None else math.nan
            if np.isfinite(found["impulse_error"]):
                rows.append({"method": method, "wall": wall, **found})
    return pd.DataFrame(rows)


def favoured(scores: pd.DataFrame) -> tuple[str, str] | None:
    """The method whose pressure the measured trace favours for loads, and why: the smallest
    RMS difference averaged over the two walls, with the impulse error (wet phase where the
    scoring has it) named beside it, and whether the two measures agree."""
    if not len(scores):
        return None
    by = scores.groupby("method")
    rms = by["rms_pa"].mean()
    impulse_column = (
        "wet_impulse_error" if scores["wet_impulse_error"].notna().all() else ("impulse_error")
    )
    impulse = by[impulse_column].apply(lambda v: float(np.mean(np.abs(v))))
    best = str(rms.idxmin())
    best_impulse = str(impulse.idxmin())
    phase = "wet-phase " if impulse_column.startswith("wet") else ""
    why = (
        f"its pressure is the closest to the measured trace, with the smallest RMS difference "
        f"({rms[best]:.0f} Pa averaged over the two walls, against "
        + ", ".join(f"{rms[m]:.0f} Pa for {m}" for m in rms.index if m != best)
        + ")"
    )
    if best_impulse == best:
        why += f" and the smallest {phase}impulse error ({impulse[best]:.1%} in magnitude)"
    else:
        why += (
            f"; by the {phase}impulse error alone {best_impulse} is closer "
            f"({impulse[best_impulse]:.1%} against {impulse[best]:.1%})"
        )
    return best, why


def _measured_sentences(tables, variant) -> list[str]:
    from solver.analysis import experiments, scoring

    case = variant.get("measured_case")
    if not case or case not in variant["cases"]:
        return []
    spec = variant["cases"][case]
    l0 = _finest(spec)
    scores = measured_trace_scores(tables["ensemble"], case, l0)
    if not len(scores):
        return [
            f"The measured P1 trace (Hu, Kashiwagi & Kishev 2004, T = 1.3 s) is not scored in "
            f"this variant: case {case} does not cover 18 forcing periods."
        ]
    members = int(scores["members"].min())
    realization = "one realization each" if members == 1 else f"{members} members each"
    parts = []
    for method, group in scores.groupby("method", sort=False):
        walls = group.set_index("wall")
        text = []
        for wall in ("left", "right"):
            if wall not in walls.index:
                continue
            r = walls.loc[wall]
            item = f"{_percent(r['impulse_error'])} / {r['rms_pa']:.0f} Pa {wall}"
            if members > 1 and np.isfinite(r["impulse_spread"]):
                item += f" (+- {r['impulse_spread']:.1%})"
            text.append(item)
        wet = [
            f"{_percent(walls.loc[w, 'wet_impulse_error'])} / {walls.loc[w, 'wet_rms_pa']:.0f} Pa"
            for w in ("left", "right")
            if w in walls.index and np.isfinite(walls.loc[w, "wet_impulse_error"])
        ]
        sentence = f"{METHOD_NAME[method]} {', '.join(text)}"
        if wet:
            sentence += f" (wet phase {' and '.join(wet)})"
        parts.append(sentence)
    sentences = [
        "On the measured P1 trace (Hu, Kashiwagi & Kishev 2004, T = 1.3 s; phase average of "
        f"periods 13-18, case {case}, l0 = {l0:g} mm, {realization}), impulse error / RMS "
        "difference: " + "; ".join(parts) + "."
    ]
    measured = experiments.find_measured_series(scene_name(spec), "P1")
    offset = getattr(scoring, "dry_phase_offset", None)
    if measured is not None and offset is not None:
        _, bins = scoring.measured_on_bins(measured.abscissa, measured.pressure)
        dry = offset(np.minimum(bins, scoring.SCORE_CLIP_PA))
        threshold = getattr(scoring, "WET_THRESHOLD_PA", 150.0)
        sentences.append(
            f"{dry['share']:.0%} of the measured period mean is a dry-phase offset: between "
            f"impacts ({1 - dry['wet_fraction']:.0%} of the period, below {threshold:g} Pa) "
            f"the trace reads {dry['level_pa']:.0f} Pa on average where every simulation's "
            "wall is dry (0 Pa). It lowers every whole-period impulse error by about that "
            "much; the wet-phase score leaves those bins out."
        )
    best = favoured(scores)
    if best is not None:
        sentence = f"The measurements favour {METHOD_NAME[best[0]]} for loads: {best[1]}."
        factors = peak_factors(rolling_comparison(tables, variant))
        if len(factors):
            closest = str(factors.idxmin())
            others = ", ".join(f"{factors[m]:.2f} for {m}" for m in factors.index if m != closest)
            agree = "agree" if closest == best[0] else "disagree"
            sentence += (
                f" The SPHERIC 10 impact peaks {agree}: there {closest}'s median peaks are the "
                f"closest to the measured medians, within a factor {factors[closest]:.2f} "
                f"(geometric mean over impacts 1-4 of max(ratio, 1 / ratio), against {others})."
            )
        else:
            sentence += " This is one measured case at one fill and period."
        sentences.append(sentence)
    return sentences


def peak_factors(comparison: pd.DataFrame) -> pd.Series:
    """Per method, how far its median impact peaks lie from the measured medians at the finest
    spacing of a :func:`rolling_comparison`: the geometric mean over the impacts of
    max(r, 1 / r), r the ratio of the medians (1: equal); empty without a comparison."""
    if comparison is None or not len(comparison):
        return pd.Series(dtype=float)
    finest = comparison[comparison["l0_mm"] == comparison["l0_mm"].min()]
    finest = finest[np.isfinite(finest["median_ratio"]) & (finest["median_ratio"] > 0)]
    log_ratio = np.abs(np.log(finest["median_ratio"].astype(float)))
    return np.exp(log_ratio.groupby(finest["method"]).mean())


def scene_name(spec: dict) -> str:
    """The name of a case's scene (the measured series are filed by it)."""
    from solver.scene import load_scene

    return load_scene(spec["scene"])["name"]


def _dambreak_sentences(tables, variant) -> list[str]:
    ensemble = tables["ensemble"]
    sentences = []
    for case, spec in _cases(variant, "dambreak"):
        l0 = _finest(spec)
        impulses = []
        noises = []
        reference = value(ensemble, case, "original", l0, "impact_noise")
        for method in _methods(variant):
            impulse = value(ensemble, case, method, l0, "impact_impulse")
            if impulse is not None:
                impulses.append(f"{impulse.text('{:.0f}', 'Pa s')} for {METHOD_NAME[method]}")
            if method != "original":
                r = ratio(value(ensemble, case, method, l0, "impact_noise"), reference)
                if r is not None:
                    noises.append(f"{r.median:.2f} for {METHOD_NAME[method]}")
        if impulses:
            sentences.append(
                f"Dam break ({case}, l0 = {l0:g} mm): first-impact impulse at "
                f"{spec['probe']}: " + ", ".join(impulses) + ". The impulse of one impact is "
                "chaotic and has two modes (the window closes early when the wall dries for "
                "5 ms, data/baselines/README.md): a single member is one draw of it."
                + (
                    " Pressure noise over the impact against the original's: "
                    + ", ".join(noises)
                    + " (tolerance 1/3)."
                    if noises
                    else ""
                )
            )
    return sentences


def _still_water_sentences(tables, variant) -> list[str]:
    ensemble = tables["ensemble"]
    sentences = []
    for case, spec in _cases(variant, "hydrostatic"):
        l0 = _finest(spec)
        depth, g = _fluid_depth(spec)
        errors, speeds = [], []
        for method in _methods(variant):
            error = value(ensemble, case, method, l0, "hydrostatic_error")
            speed = value(ensemble, case, method, l0, "final_max_speed")
            if error is not None:
                errors.append(f"{error.median:.3f} ({method})")
            if speed is not None:
                speeds.append(f"{speed.median:.3f} m/s ({method})")
        if errors:
            sentences.append(
                f"Still water ({case}, H = {depth:g} m, l0 = {l0:g} mm, to t = "
                f"{spec.get('end', math.nan):g} s): time-mean probe pressure error "
                + ", ".join(errors)
                + " of rho g d against the 2 % tolerance; largest fluid speed at the end "
                + ", ".join(speeds)
                + f" against 0.02 sqrt(g H) = {0.02 * math.sqrt(g * depth):.3f} m/s."
            )
    return sentences


def rolling_comparison(tables, variant) -> pd.DataFrame:
    """The simulated impact peaks of the rolling cases (members, finest spacing) against the
    102 measured repetitions of SPHERIC test 10
    (:func:`solver.analysis.impacts.measured_comparison`); empty without a rolling case."""
    from solver.analysis import experiments, impacts

    members = tables.get("members")
    rolling = [name for name, _ in _cases(variant, "rolling")]
    if members is None or not rolling:
        return pd.DataFrame()
    simulated = impacts.member_impacts(members[members["case"].isin(rolling)])
    if not len(simulated):
        return pd.DataFrame()
    return impacts.measured_comparison(simulated, experiments.spheric10_measured_peaks())


def _rolling_sentences(tables, variant) -> list[str]:
    table = rolling_comparison(tables, variant)
    if not len(table):
        return []
    finest = table["l0_mm"].min()
    sub = table[table["l0_mm"] == finest]
    measured = sub.drop_duplicates("impact").sort_values("impact")
    measured_text = " / ".join(f"{v / 1000:.1f}" for v in measured["measured_median_pa"])
    parts = []
    for method in _methods(variant):
        mine = sub[sub["method"] == method].sort_values("impact")
        if not len(mine):
            continue
        medians = " / ".join(
            f"{v / 1000:.1f}" if np.isfinite(v) else "none" for v in mine["sim_peak_median_pa"]
        )
        ratios = " / ".join(f"{v:.2f}" if np.isfinite(v) else "-" for v in mine["median_ratio"])
        parts.append(f"{medians} kPa for {METHOD_NAME[method]} (ratio {ratios})")
    # an impact no member has (no wet spell above the threshold in that roll) counts no members
    found = sub.loc[sub["members"] > 0, "members"]
    n = int(found.min()) if len(found) else 0
    realization = "one realization" if n == 1 else f"medians of {n} members"
    return [
        f"Rolling tank (SPHERIC test 10, lateral impact, sensor S1, l0 = {finest:g} mm, "
        f"{realization}): the peaks of impacts 1-4 are "
        + "; ".join(parts)
        + f", against the medians {measured_text} kPa of the 102 measured repetitions. The "
        "simulated peak is a point probe read as 50 us bin means; it grows as the spacing "
        "shrinks (docs/rolling.md), and the single-phase model leaves out the air the lateral "
        "impact entraps, which cushions the measured peak and spreads it in time."
    ]


def _unmeasured_sentence(variant) -> list[str]:
    """Which cases the study compares with no measurement of the load."""
    from solver.analysis.experiments import find_measured_series

    blind = [
        name
        for name, spec in _cases(variant, "sloshing")
        if find_measured_series(scene_name(spec), "P1") is None
    ]
    blind += [name for name, _ in _cases(variant, "lobovsky")]
    dam = [name for name, _ in _cases(variant, "dambreak")]
    if not blind and not dam:
        return []
    parts = []
    if blind:
        parts.append(f"{', '.join(blind)} (no measured pressure in data/experiments/)")
    if dam:
        parts.append(
            f"the pressures of {', '.join(dam)} (only its surge front is measured, Martin & "
            "Moyce 1952)"
        )
    return [
        "Compared with no measured load: "
        + "; ".join(parts)
        + ". Every gap of this variant is listed under 'What is missing' below."
    ]


def findings(tables: dict[str, pd.DataFrame], variant: dict) -> list[str]:
    """The headline's sentences: the score on the measured trace per method (and which method
    the measurements favour), the dry-phase offset of the trace, the rolling-tank impacts
    against the measured repetitions, the dam break, still water, and what is compared with no
    measurement."""
    return [
        *_measured_sentences(tables, variant),
        *_rolling_sentences(tables, variant),
        *_dambreak_sentences(tables, variant),
        *_still_water_sentences(tables, variant),
        *_unmeasured_sentence(variant),
    ]
