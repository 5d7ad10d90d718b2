"""The study report's content: :func:`build_sections` turns the study tables and figures into
a list of sections (text, tables, figures), opening with a headline (a verdict per case) and
ending with the appendices (the runs, provenance). :mod:`study.render` renders them as one
self-contained HTML page and typesets the same page to PDF (:func:`write_html`,
:func:`write_pdf`).
"""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import math
import os
import platform

import numpy as np
import pandas as pd

from solver.simulation import PARTICLES_PER_THREAD
from study import headline
from study.render import (  # noqa: F401 (the report's API)
    Section,
    write_html,
    write_pdf,
    write_tables,
)

PACKAGES = [
    "numpy",
    "numba",
    "scipy",
    "pyamg",
    "xarray",
    "netCDF4",
    "pandas",
    "matplotlib",
    "snakemake",
    "weasyprint",
]


def provenance(sha: str) -> pd.DataFrame:
    """Git SHA, package versions and the machine, as a two-column table."""
    rows = [("solver version (git)", sha), ("python", platform.python_version())]
    for name in PACKAGES:
        try:
            rows.append((name, importlib.metadata.version(name)))
        except importlib.metadata.PackageNotFoundError:
            rows.append((name, "not installed"))
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as stream:
            for line in stream:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    rows += [
        ("machine", f"{platform.system()} {platform.release()} {platform.machine()}"),
        ("cpu", f"{cpu}, {os.cpu_count()} logical cores"),
        ("report written", _dt.datetime.now().isoformat(timespec="seconds")),
    ]
    return pd.DataFrame(rows, columns=["item", "value"])


#: particle-steps/s targets at l0 = 2.5 mm on the 2-core machine (performance issue, sec. 2;
#: the stabilised method's step may cost 1.5 original steps, issue 36, requirement 5)
THROUGHPUT_TARGETS = {"original": 1.0e6, "subflow": 6.0e5, "stabilised": 1.0e6 / 1.5}


def read_bench(paths) -> dict[str, pd.DataFrame]:
    """The benchmark records (``python -m solver bench --json`` lines) as tables.

    ``throughput`` from ``bench --quick``, ``solver`` and ``tolerance`` from ``bench --solvers``.
    """
    import json

    records = []
    for path in paths:
        with open(path, encoding="utf-8") as stream:
            records += [json.loads(line) for line in stream if line.strip()]
    tables = {}
    for name in ("throughput", "solver", "tolerance"):
        rows = [r for r in records if r.get("table", "throughput") == name]
        tables[name] = pd.DataFrame(rows)
    return tables


def _bench_tables(perf: Section, bench: dict[str, pd.DataFrame] | None) -> None:
    """The benchmark part of the performance section (or a plain note that it did not run)."""
    if bench is None:
        perf.paragraphs.append(
            "MISSING: this variant does not run the benchmark (config key benchmark: false). "
            "`snakemake -j2 results/bench/bench.jsonl results/bench/solvers.jsonl` runs it; "
            "`python -m solver bench` prints the same figures."
        )
        return
    throughput = bench["throughput"]
    if len(throughput):
        t = throughput.assign(
            l0_mm=1000 * throughput["l0"],
            kB_per_particle=throughput["bytes_per_particle"] / 1024,
            target=throughput["method"].map(THROUGHPUT_TARGETS),
        )
        at_paper = np.isclose(t["l0_mm"], 2.5)
        t["target"] = t["target"].where(at_paper)
        t["meets_target"] = (t["particle_steps_per_s"] >= t["target"]).where(at_paper)
        columns = ["method", "pressure_solver", "l0_mm", "particles", "threads"]
        if "threads_requested" in t:  # a small scene runs on fewer threads than asked
            columns.append("threads_requested")
        columns += ["particle_steps_per_s", "target", "meets_target"]
        columns += ["pressure_iterations_per_step", "kB_per_particle"]
        if "subflow_iterations_per_step" in t:
            columns.insert(-1, "subflow_iterations_per_step")
        perf.paragraphs.append(
            "Benchmark (python -m solver bench --quick, run by the workflow on 2 cores while no "
            "other job runs): particle-steps per second of the T = 1.3 s sloshing tank from rest "
            "(the calm phase), median of the repeats; targets at l0 = 2.5 mm: 1e6 for original, "
            f"6e5 for subflow. threads is what the run used: at most one per "
            f"{PARTICLES_PER_THREAD:,} particles (docs/performance.md, Threads)."
        )
        perf.tables.append(("Benchmark", t[columns]))
    solvers = bench["solver"]
    if len(solvers):
        first = solvers.iloc[0]
        perf.paragraphs.append(
            f"Pressure-solver comparison (python -m solver bench --solvers): the {first['scene']}"
            f" scene at l0 = {1000 * first['l0']:g} mm ({first['particles']} particles) is run to "
            f"t = {first['t']:g} s (the first impact); from that state every solver takes the "
            f"same {first['steps']} steps at tolerance {first['tolerance']:g} on "
            f"{first['threads']} threads. set-up: aggregation, AMG hierarchy or factorisation; "
            "pressure_ms = set-up + solve per step; relative_cost against the fastest."
        )
        perf.tables.append(
            (
                "Pressure solvers",
                solvers[
                    [
                        "pressure_solver",
                        "setup_ms",
                        "solve_ms",
                        "pressure_ms",
                        "relative_cost",
                        "iterations_per_step",
                        "max_residual",
                    ]
                ],
            )
        )
    tolerance = bench["tolerance"]
    if len(tolerance):
        first = tolerance.iloc[0]
        start, end = first["window"]
        perf.paragraphs.append(
            f"Solver tolerance against a 1e-10 solve: the {first['scene']} scene at l0 = "
            f"{1000 * first['l0']:g} mm. same_state_max / same_state_rms: every step from "
            f"t = {start:g} to {end:g} s (the impact) solved again at the tolerance from the "
            f"same state; the largest and the RMS change of {first['probe']}, relative to its "
            "peak there. This is the tolerance's own effect; the criterion is a change below "
            "0.5 % of the peak. history_max / history_rms: whole runs at each tolerance against "
            f"the 1e-10 run (peak {first['peak_pa']:.0f} Pa); the run 'floor' repeats the "
            "1e-10 run from a start displaced by 1e-6 l0, so its change is a round-off-sized "
            "difference amplified by the particle motion: history changes at that level cannot "
            "tell tolerances apart. "
            "For the subflow method the system solved again is the sub-flow's, eq. (10), and "
            "the probe reads P_ALE."
        )
        perf.tables.append(
            (
                "Tolerance",
                tolerance[
                    [
                        *(["method"] if "method" in tolerance else []),
                        "run",
                        "tolerance",
                        "threads",
                        "same_state_max",
                        "same_state_rms",
                        "history_max",
                        "history_rms",
                        "iterations_per_step",
                        "wall_time_s",
                    ]
                ],
            )
        )


def ensemble_view(ensemble: pd.DataFrame, cases: list[str], statistics: tuple) -> pd.DataFrame:
    """One row per (case, method, l0_mm) and one column per statistic: the ensemble median
    with its 10 / 90 percentiles, spread and member count, as text."""
    sub = ensemble[ensemble["case"].isin(cases) & ensemble["statistic"].isin(statistics)]
    rows = {}
    for r in sub.itertuples():
        key = (r.case, r.method, float(r.l0_mm))
        text = f"{r.median:.4g}"
        if r.completed > 1:
            text += f" [{r.p10:.3g}, {r.p90:.3g}] +- {r.spread:.2g} (n={r.completed})"
        else:
            text += " (one realization)"
        rows.setdefault(key, {})[r.statistic] = text
    table = pd.DataFrame(
        [{"case": c, "method": m, "l0_mm": h, **v} for (c, m, h), v in sorted(rows.items())]
    )
    return (
        table[["case", "method", "l0_mm", *[s for s in statistics if s in table]]]
        if rows
        else table
    )


#: which pressure a score is of: (method, statistic suffix after the wall) -> label
_SCORED_PRESSURE = {
    ("original", ""): "MPS (original run)",
    ("subflow", ""): "P_ALE (present)",
    ("subflow", "_mps"): "MPS pressure of the present run",
    ("stabilised", ""): "stabilised MPS",
}


def measured_score_view(ensemble: pd.DataFrame) -> pd.DataFrame:
    """The scores against the measured trace (``measured_impulse_error<wall><_mps>`` and
    ``measured_rms_pressure...`` of :func:`study.measured_scores`) as one row per case,
    spacing, pressure and wall: the ensemble medians (and the spread with members > 1)."""
    sub = ensemble[ensemble["statistic"].astype(str).str.startswith("measured_")]
    rows = {}
    for r in sub.itertuples():
        name = r.statistic.removeprefix("measured_")
        wet = "wet_" if name.startswith("wet_") else ""
        name = name.removeprefix("wet_")
        quantity = "impulse" if name.startswith("impulse_error") else "rms"
        suffix = name.removeprefix("impulse_error").removeprefix("rms_pressure")
        mps = "_mps" if suffix.endswith("_mps") else ""
        wall = suffix.removesuffix("_mps").lstrip("_")
        label = _SCORED_PRESSURE.get((r.method, mps), f"{r.method}{mps}")
        key = (r.case, float(r.l0_mm), label, wall or "P1")
        row = rows.setdefault(key, {"members": int(r.completed)})
        if quantity == "impulse":
            row[f"{wet}impulse_error"] = f"{r.median:+.1%}"
        else:
            row[f"{wet}rms_pa"] = f"{r.median:.0f}"
        if r.completed > 1 and np.isfinite(r.spread):
            unit = f"{r.spread:.1%}" if quantity == "impulse" else f"{r.spread:.0f} Pa"
            row[f"{wet}{quantity}_spread"] = unit
    table = pd.DataFrame(
        [
            {"case": c, "l0_mm": h, "pressure": p, "wall": w, **v}
            for (c, h, p, w), v in sorted(rows.items())
        ]
    )
    order = ["case", "l0_mm", "pressure", "wall", "members", "impulse_error", "rms_pa"]
    order += ["wet_impulse_error", "wet_rms_pa", "impulse_spread", "rms_spread"]
    order += ["wet_impulse_spread", "wet_rms_spread"]
    return table[[c for c in order if c in table]] if len(table) else table


def published_scores() -> pd.DataFrame:
    """Other solvers' scores on the measured T = 1.3 s trace with the same procedure
    (data/experiments/hu_kashiwagi_kishev_2004/published_scores.csv, with their status: a
    claim or scored on the trace)."""
    from solver.analysis.experiments import EXPERIMENTS_DIR

    path = EXPERIMENTS_DIR / "hu_kashiwagi_kishev_2004" / "published_scores.csv"
    table = pd.read_csv(path)
    table["impulse_error"] = table["impulse_error"].map(lambda v: f"{v:+.1%}")
    return table.drop(columns="source")


#: the headline statistic of each case kind, and the error statistic against a measurement or
#: theory where the project has one: (statistic, what it is, error statistic, against what)
HEADLINE = {
    "dambreak": (
        "impact_impulse",
        "first-impact impulse at P1 (Pa s)",
        "surge_front_rms",
        "surge front RMS vs Martin & Moyce (1952)",
    ),
    "lobovsky": ("impact_pressure", "first-impact peak, 5 ms-smoothed (Pa)", None, ""),
    "hydrostatic": (
        "hydrostatic_error",
        "time-mean probe pressure error",
        "hydrostatic_error",
        "rho g d",
    ),
    "sloshing": (
        "impulse_mean",
        "mean impulse per period at P1 (Pa s)",
        "measured_impulse_error_left",
        "measured P1 trace (Hu et al. 2004), impulse",
    ),
    "irregular": (
        "impact_peak_p90",
        "90 % point of the impact peaks at P1 after the ramp, both walls (Pa)",
        None,
        "",
    ),
    "rolling": (
        "impact1_pressure",
        "impact 1 peak at S1, 20 kHz (Pa)",
        None,
        "102 measured repetitions (SPHERIC 10)",
    ),
}


def _ensemble_row(ensemble, case, method, l0_mm, statistic):
    rows = ensemble[
        (ensemble["case"] == case)
        & (ensemble["method"] == method)
        & (ensemble["l0_mm"].astype(float) == float(l0_mm))
        & (ensemble["statistic"] == statistic)
    ]
    return rows.iloc[0] if len(rows) else None


def _with_spread(row) -> str:
    if row is None or not np.isfinite(row["median"]):
        return "not computed"
    text = f"{row['median']:.4g}"
    if int(row["completed"]) > 1 and np.isfinite(row["spread"]):
        text += f" +- {row['spread']:.3g} (median +- spread, {int(row['completed'])} members)"
    elif int(row["completed"]) == 1:
        text += " (one realization)"
    return text


def verdict_table(
    runs: pd.DataFrame, ensemble: pd.DataFrame, cases: dict, comparison=None
) -> pd.DataFrame:
    """The headline: per case and method at its finest spacing, the key statistic of the
    case kind (:data:`HEADLINE`) as ensemble median +- spread, its error against the
    measurement or theory where the project has one (for a rolling case the ratio of the
    simulated to the measured median peak, ``comparison`` of
    :func:`study.headline.rolling_comparison`), and the wall time of the run (the job's,
    member 0)."""
    rows = []
    for case, spec in cases.items():
        statistic, what, error_statistic, reference_name = HEADLINE[spec["kind"]]
        finest = min(spec["spacings_mm"])
        for method in sorted(set(runs.loc[runs["case"] == case, "method"])):
            row = _ensemble_row(ensemble, case, method, finest, statistic)
            error = "no reference"
            if spec["kind"] == "rolling" and comparison is not None and len(comparison):
                mine = comparison[
                    (comparison["method"] == method) & (comparison["l0_mm"] == float(finest))
                ].sort_values("impact")
                if len(mine):
                    ratios = " / ".join(f"{v:.2f}" for v in mine["median_ratio"])
                    error = f"median peak / measured median, impacts 1-4: {ratios}"
            if error_statistic is not None:
                error_row = _ensemble_row(ensemble, case, method, finest, error_statistic)
                if error_row is not None and np.isfinite(error_row["median"]):
                    error = f"{error_row['median']:.3g} ({reference_name})"
                elif spec["kind"] == "sloshing":
                    error = "not scored (fewer than 18 periods)"
            run = runs[
                (runs["case"] == case)
                & (runs["method"] == method)
                & (runs["l0_mm"].astype(float) == float(finest))
            ]
            wall = float(run["job_wall_s"].iloc[0]) if len(run) else math.nan
            status = str(run["status"].iloc[0]) if len(run) else "not run"
            rows.append(
                {
                    "case": case,
                    "method": method,
                    "finest_l0_mm": finest,
                    "statistic": what,
                    "value": _with_spread(row),
                    "error": error,
                    "wall_time_s": wall,
                    "status": status,
                }
            )
    return pd.DataFrame(rows)


def _scene_periods(spec: dict) -> tuple[float, float] | None:
    """(forcing periods of the scene file, ramp periods of the case) of a sloshing case."""
    from solver.scene import load_scene

    scene = load_scene(spec["scene"])
    if scene["motion"]["kind"] != "sway":
        return None
    ramp = load_scene(spec["scene"], spec.get("set", []))["motion"]["ramp_periods"]
    return scene["time"]["end"] / scene["motion"]["period"], float(ramp)


#: the figures the headline shows, (stem, caption of the variant): the measured trace, the
#: dam-break pressure and the rolling-tank impacts against the measured repetitions
KEY_FIGURES = (
    (
        "fig6_sloshing_T1.3_pressure",
        lambda variant: (
            "Fig. 6 style: P1 at T = 1.3 s on both end walls against the measured "
            f"trace of Hu, Kashiwagi & Kishev (2004) (case {variant.get('measured_case')}, finest "
            "spacing, member 0, one realization): the phase average over periods 13-18, aligned "
            "and clipped at 2500 Pa as scored, and periods 16-18."
        ),
    ),
    (
        "fig3_dambreak_pressure",
        lambda variant: (
            "Fig. 3 style: dam-break P1 pressure history at the finest spacing, "
            "every method (the members drawn where the case has them)."
        ),
    ),
    (
        "spheric10_impacts",
        lambda variant: (
            "SPHERIC test 10, lateral impact: S1 as a 20 kHz sensor records it "
            "(member 0, finest spacing, every method; triangles: the first four impacts), and the "
            "first four impact peaks of the simulated members beside the 102 measured repetitions "
            "(boxes: quartiles, whiskers 5-95 %), and the impulses of the members."
        ),
    ),
)


def build_sections(
    tables: dict[str, pd.DataFrame],
    figures: dict[str, str],
    variant: dict,
    study_name: str,
    sha: str,
    regression_text: str,
    bench: dict[str, pd.DataFrame] | None = None,
    animations: dict[str, str] | None = None,
) -> list[Section]:
    """The report's sections from the study tables (``runs``, ``ensemble``, ``convergence``,
    ``work_precision``, ``stability``, ``peaks``, ``regression``), the figure PNGs by stem,
    the study variant's configuration, the benchmark tables (:func:`read_bench`, None when
    the variant does not run it) and the animations (GIF paths by stem)."""
    from solver.analysis.experiments import find_measured_series

    runs = tables["runs"]
    cases = variant["cases"]
    summary = Section("Headline", figures_first=True)
    summary.findings += headline.findings(tables, variant)
    summary.paragraphs.append(
        f"Study variant '{study_name}': {variant['description'].strip()} Methods: "
        f"{', '.join(variant['methods'])}; {len(runs)} solver runs "
        f"({variant['threads']} numba thread(s) each). Every number above is read from the "
        "study's tables; 'one realization' marks a statistic of a single run, which for a "
        "chaotic impact is one draw of a distribution. The checks below hold each statistic "
        "that has a tolerance against it (a FAIL row is marked); the verdict table gives per "
        "case and method at the finest spacing the key load statistic, its error against the "
        "measurement or theory the project has for it, and the run's wall time."
    )
    checks = "Checks with a tolerance, finest spacing (FAIL rows marked)"
    verdicts = "Verdict per case"
    summary.tables.append(
        (checks, headline.checks_table(tables, variant, bench, THROUGHPUT_TARGETS))
    )
    comparison = headline.rolling_comparison(tables, variant)
    summary.tables.append((verdicts, verdict_table(runs, tables["ensemble"], cases, comparison)))
    summary.summary_tables |= {checks, verdicts}
    for stem, caption in KEY_FIGURES:
        if stem in figures:
            summary.figures.append((figures[stem], caption(variant)))
    sloshing = [name for name, spec in cases.items() if spec["kind"] == "sloshing"]
    absent = [
        name
        for name in sloshing
        if find_measured_series(headline.scene_name(cases[name]), "P1") is None
    ]
    if absent:
        summary.paragraphs.append(
            "MISSING: no measured experimental series exists for "
            f"{', '.join(absent)}: data/experiments/ holds the Hu-Kashiwagi-Kishev (2004) P1 "
            "pressure at T = 1.3 s only, so Fig. 7 shows the simulations only and no error "
            "against measurement is computed there; the sloshing convergence uses Richardson "
            "extrapolation or the finest run as its reference."
        )
    for name in sloshing:
        spec = cases[name]
        periods = _scene_periods(spec)
        full, ramp = periods if periods else (None, None)
        if full and spec.get("periods", full) < full - 1e-9:
            summary.paragraphs.append(
                f"MISSING: {name} runs {spec['periods']:g} forcing periods ({ramp:g} of them "
                f"the ramp), not the scene's {full:g}, at l0 = "
                f"{', '.join(f'{v:g}' for v in spec['spacings_mm'])} mm: the study's time "
                "budget does not allow more on this machine (the 'full' variant runs 18 "
                "periods at 5, 2.5 and 1.25 mm)."
            )
        if min(spec["spacings_mm"]) > 2.5:
            summary.paragraphs.append(
                f"MISSING: {name} is not run at the paper's l0 = 2.5 mm in this variant "
                f"(finest: {min(spec['spacings_mm']):g} mm)."
            )
    if "stabilised" in variant["methods"]:
        summary.paragraphs.append(
            "MISSING: the stabilised method (beyond the paper: a refined MPS pressure, the "
            "symmetric gradient, the space potential free surface, the mixed source and a "
            "dynamic stabilisation) does not reach two of the targets it was made for: still "
            "water keeps moving faster than 0.02 sqrt(g H) = 0.034 m/s after 1 s, and the "
            "noise of its dam-break pressure is more than 1/3 of the original method's. "
            "Measurements, the ablation and the candidates tried: docs/stabilised.md."
        )
    bad = runs[~runs["stable"].astype(bool)]
    if len(bad):
        lines = "; ".join(
            f"{r.method} {r.case} l0={r.l0_mm:g} mm at t={r.failure_time_s:.4g} s "
            f"({r.failure_reason})"
            for r in bad.itertuples()
        )
        summary.paragraphs.append(
            f"{len(bad)} of {len(runs)} runs went unstable (kept as data, stopped by the "
            f"solver's guards; the stability section says which tests are there to stop): "
            f"{lines}."
        )
    else:
        summary.paragraphs.append("Every run completed.")

    perf = Section("Performance")
    appendix = Section("Runs", appendix=True)
    appendix.paragraphs.append(
        "One row per solver run. wall_time_s is the solver's own time loop (netCDF attribute),"
        " job_s the whole job from Snakemake's benchmark TSV (start-up, JIT cache load, "
        "writing); particle-steps/s counts the particles in the pressure equation per step."
    )
    appendix.tables.append(
        (
            "Runs",
            runs[
                [
                    "case",
                    "method",
                    "l0_mm",
                    "status",
                    "simulated_s",
                    "end_time_s",
                    "particles",
                    "steps",
                    "wall_time_s",
                    "job_wall_s",
                    "particle_steps_per_s",
                    "max_rss_mb",
                ]
            ],
        )
    )
    perf.paragraphs.append(
        f"Total solver job time of the study: {runs['job_wall_s'].sum():.0f} s (summed over "
        f"jobs; the wall time of a -j2 run is about half of it when two jobs fit the cores); "
        f"the {len(runs)} runs one by one: appendix A."
    )
    _bench_tables(perf, bench)

    dam = Section("Dam break")
    for stem, caption in (
        (
            "fig1_dambreak",
            "Fig. 1 style: free-surface shapes of the finest runs at the Martin & "
            "Moyce times, and the surge front Z(T) and residual column H(tau) of every run against "
            "Martin & Moyce (1952), Tables 2 and 6.",
        ),
    ):
        if stem in figures:
            dam.figures.append((figures[stem], caption))
    if "fig3_dambreak_pressure" in figures:
        dam.paragraphs.append(
            "The P1 pressure history of the dam break (Fig. 3 style) is in the headline."
        )
    impact_cols = [c for c in runs.columns if c.startswith("metric.")]
    dam_runs = runs[runs["kind"].isin(["dambreak", "lobovsky"]) & runs["case"].isin(cases)]
    if len(dam_runs):
        keep = ["case", "method", "l0_mm", "status"] + [
            c for c in impact_cols if dam_runs[c].notna().any()
        ]
        dam.tables.append(("Dam-break metrics (member 0)", dam_runs[keep]))
    ensemble = tables["ensemble"]
    dam_cases = [n for n, spec in cases.items() if spec["kind"] in ("dambreak", "lobovsky")]
    impact = ensemble_view(
        ensemble, dam_cases, ("impact_time", "impact_pressure", "impact_impulse")
    )
    if len(impact):
        dam.tables.append(("First impact: ensemble median [p10, p90], spread, members", impact))

    slosh = Section("Sloshing")
    slosh.paragraphs.append(
        "Hu-Kashiwagi-Kishev tank (0.6 m x 0.3 m, 0.06 m water, sway amplitude 0.06 m). Peaks "
        "per complete period after the 3-period ramp by the fixed rule of "
        "solver.analysis.peaks (prominence and noise floor, not tuned per case). The paper finds"
        " two characteristic peaks per period at T = 1.3 s with a nearly constant interval, and"
        " a sharp primary plus a secondary peak at T = 1.7 s; the table shows what our runs give."
    )
    for stem, caption in (
        (
            "fig5_sloshing_T1.3_snapshots",
            "Fig. 5 style: particles over one period after the "
            "ramp at T = 1.3 s, coloured by pressure (finest spacing).",
        ),
        (
            "fig7_sloshing_T1.7_pressure",
            "Fig. 7 style: P1 pressure at T = 1.7 s, original vs "
            "present, finest spacing (no measured series exists for T = 1.7 s).",
        ),
    ):
        if stem in figures:
            slosh.figures.append((figures[stem], caption))
    animation = (animations or {}).get("sloshing_T1.3_animation")
    if animation:
        slosh.animations.append(
            (
                animation,
                "One forcing period after the ramp at T = 1.3 s: the particles coloured by "
                "pressure and the P1 trace of that period with the frame's time (finest "
                "spacing, member 0, present method).",
            )
        )
    scores = measured_score_view(ensemble)
    if len(scores):
        slosh.paragraphs.append(
            "Against the measured trace (T = 1.3 s, Hu, Kashiwagi & Kishev 2004; a third "
            "party's digitisation of the published figure, clipped at 2500 Pa, its phase origin"
            " not stated), scored as the published scores below (solver.analysis.scoring): the "
            "phase average over forcing periods 13-18 on 200 bins, both curves clipped at 2500 "
            "Pa, the simulation aligned by the circular shift of largest cross-correlation; "
            "impulse error = ratio of the period means - 1, RMS of the difference. Only runs "
            "covering 18 periods are scored. Between impacts the trace reads 80-100 Pa (about "
            "rho g x 10 mm, the water above P1 at rest); it is kept as measured. The MPS pressure "
            "of a present-method run is that of the original run to the last bit (the sub-flow"
            " moves no particle)."
        )
        slosh.tables.append(("Scores against the measured trace (ensemble medians)", scores))
        slosh.tables.append(
            ("Published scores on the same trace and procedure", published_scores())
        )
    slosh.paragraphs.append(
        "Period statistics: per analysed period the primary and secondary peak of the 5 ms-"
        "smoothed pressure and the impulse; per run their medians over the periods (circular "
        "for phases) and 10 / 90 percentiles; per ensemble (members differing only by a 1e-6 l0"
        " start perturbation, member 0 the exact lattice) the median of the members, their "
        "10 / 90 percentiles and the spread (RMS deviation from the median). A single peak "
        "is a realization, not a load."
    )
    period_stats = ensemble_view(
        ensemble,
        sloshing,
        (
            "primary_phase_median",
            "primary_pressure_median",
            "primary_pressure_p90",
            "secondary_pressure_median",
            "impulse_mean",
        ),
    )
    if len(period_stats):
        slosh.tables.append(
            ("Period statistics: ensemble median [p10, p90], spread, members", period_stats)
        )
    balance_cols = [c for c in impact_cols if c.startswith("metric.force_balance")]
    slosh_runs = runs[(runs["kind"] == "sloshing") & runs["case"].isin(cases)]
    if balance_cols and len(slosh_runs):
        slosh.paragraphs.append(
            "Wall force balance (solver.analysis.forces): over the analysed periods, in 5 ms "
            "windows, the net force of the fluid on the two end walls (each method's wall "
            "pressure integrated over the wall) against the fluid's momentum rate in the tank "
            "frame, dP/dt + M a_tank. force_balance_error is the RMS difference over the RMS "
            "momentum rate, for the method's pressure and (_mps) the MPS pressure of a sub-flow "
            "run: what part of the wall load the particle motion does not account for."
        )
        keep = ["case", "method", "l0_mm", "status"] + [
            c for c in balance_cols if slosh_runs[c].notna().any()
        ]
        slosh.tables.append(("Wall force balance (member 0)", slosh_runs[keep]))
    peaks = tables["peaks"]
    peak_appendix = Section("Peaks per period", appendix=True)
    if len(peaks):
        slosh.paragraphs.append(
            "The peaks of every analysed period of every sloshing run and member: appendix B."
        )
        peak_appendix.tables.append(("Peaks per period (all sloshing runs and members)", peaks))

    roll = rolling_section(runs, tables.get("impacts"), figures, cases, comparison)
    loads_section = impact_statistics_section(tables, figures, variant)

    conv = Section("Convergence")
    conv.paragraphs.append(
        "Observed order of convergence per case, method and statistic, from the ensemble "
        "medians. 'reference' says what the order is measured against: a measurement (Martin &"
        " Moyce) or theory (hydrostatics) where one exists, fitted over all spacings; otherwise"
        " generalised Richardson extrapolation of the three finest spacings. 'verdict': 'order"
        " p' when the spacings differ by more than twice their combined ensemble spread, "
        "'within ensemble spread' when the change with the spacing is not resolved, "
        "'(1 member)' where the case has no ensemble to tell, '(spread from k of n spacings)' "
        "where only some spacings have an ensemble (the others take its largest spread)."
    )
    conv.tables.append(("Observed order", tables["convergence"]))
    if "convergence" in figures:
        conv.figures.append(
            (
                figures["convergence"],
                "Ensemble medians of the load statistics against spacing where a case has two "
                "spacings or more (error bars: the ensemble spread), a strip of the members "
                "where it has one; hollow: one realization, a single draw of a chaotic "
                "statistic.",
            )
        )
    if "work_precision" in figures:
        from study.metrics import work_precision_left_out

        left_out = work_precision_left_out(tables["work_precision"])
        note = (
            " Not drawn (no positive error): "
            + "; ".join(f"{case}: {reason}" for case, reason in left_out)
            + ". Their member values are in the convergence figure's strips."
            if left_out
            else ""
        )
        conv.figures.append(
            (
                figures["work_precision"],
                "Error against run time (job wall time from the benchmark TSV), one point per "
                "method and spacing; the error definition is in each panel's title: a "
                "self-convergence difference against the finest spacing where the statistic "
                "has no observed order, the error against the Richardson estimate where it has "
                "one, the error against measurement or theory where the project has one. "
                "Hollow: one realization." + note,
            )
        )
    conv.tables.append(("Error against run time", tables["work_precision"]))

    stab = Section("Stability")
    stab.paragraphs.append(
        "Stiff and extreme runs at a cheap spacing: Courant sweep (dam break), long rest "
        "(hydrostatic), doubled sway amplitude, forcing at the linear resonance period T_1, a "
        "deep fill (0.24 m) forced at its T_1 so that it slams the roof; plus the finest run of "
        "every convergence case ('finest spacing'). energy_drift = (E_end - E_0) / E_0 (forced "
        "runs gain energy by design); level_drift is the volume drift of the flat-surface rest "
        "run; pressure_noise is the project's measure (RMS about a 5 ms moving average over the"
        " peak)."
    )
    stab.tables.append(("Stability runs", tables["stability"]))
    if "stability" in figures:
        stab.figures.append((figures["stability"], "Courant sweep outcome and energy histories."))

    reg = Section("Statistical regression")
    rule = variant["regression"]
    reg.paragraphs.append(
        "What is compared: for the regression cases ("
        + ", ".join(f"{c} at {v:g} mm" for c, v in rule["cases"].items())
        + ") the median of the current ensemble members of each statistic ("
        + ", ".join(rule["statistics"])
        + ") against the baseline ensemble in data/baselines/statistics.csv "
        f"({rule['baseline_realizations']} members with seeds from 1001, none of them a study "
        f"member). A statistic moved when it leaves max({rule['k']:g} x baseline spread, "
        "floor); floors: "
        + ", ".join(f"{k} {v:g}" for k, v in rule["floors"].items())
        + " (phase in periods, time in s, pressure and impulse relative). A scene that changed"
        " (another fingerprint) has no baseline and fails until the baselines are remade "
        "(snakemake -j2 update_baselines)."
    )
    reg.paragraphs.append(regression_text)
    regression = tables["regression"]
    if len(regression):
        reg.tables.append(("Statistics against their baseline bands", regression))

    prov = Section("Provenance", appendix=True)
    prov.tables.append(("Versions and machine", provenance(sha)))
    rolling = [n for n, spec in cases.items() if spec["kind"] == "rolling"]
    if rolling:
        summary.paragraphs.append(
            f"MISSING: in {', '.join(rolling)} (SPHERIC test 10) the physics that shapes the "
            "measured impact peaks: the entrapped air (a single-phase model) and the sensor's "
            "face (its diameter is not stated; the simulated S1 is a point probe read as 50 us "
            "bin means). The peaks are compared with the 102 measured repetitions, the "
            "impulses with nothing (none was measured)."
        )
    sections = [summary, dam, slosh, *([roll] if roll else []), loads_section, conv, stab, reg]
    sections.append(perf)
    return [*sections, appendix, *([peak_appendix] if len(peaks) else []), prov]


def impact_view(impacts: pd.DataFrame) -> pd.DataFrame:
    """The impacts table (:func:`solver.analysis.impacts.impact_ensemble_table`) one row per
    case, method, spacing and impact: mean, standard deviation and 5 / 95 percentiles of its
    peak and impulse, and the mean and standard deviation of its peak time."""
    if impacts is None or not len(impacts):
        return pd.DataFrame()
    from solver.analysis.impacts import IMPACT_STATISTIC

    parts = impacts["statistic"].str.extract(IMPACT_STATISTIC.pattern)
    table = impacts.assign(impact=parts[0].astype(int), quantity=parts[1])
    # unstack, not pivot_table: a one-member ensemble has std NaN, which pivot_table drops
    wide = table.set_index(["case", "method", "l0_mm", "impact", "quantity"])[
        ["members", "mean", "std", "p5", "p95"]
    ].unstack("quantity")
    out = pd.DataFrame(index=wide.index)
    out["members"] = wide[("members", "pressure")].astype(int)
    for quantity, name in (
        ("pressure", "peak_pa"),
        ("time", "time_s"),
        ("impulse", "impulse_pa_s"),
    ):
        statistics = ("mean", "std") if quantity == "time" else ("mean", "std", "p5", "p95")
        for statistic in statistics:
            out[f"{name}_{statistic}"] = wide[(statistic, quantity)]
    out = out.reset_index()
    return out.sort_values(["case", "method", "l0_mm", "impact"], ascending=[1, 1, 0, 1])


def rolling_section(runs, impacts, figures, cases, comparison=None) -> Section | None:
    """The rolling-tank section (SPHERIC test 10), None when the study has no such case;
    ``comparison`` the simulated peaks against the measured repetitions
    (:func:`study.headline.rolling_comparison`)."""
    names = [n for n, spec in cases.items() if spec["kind"] == "rolling"]
    if not names:
        return None
    section = Section("Rolling tank: SPHERIC test 10, lateral impact")
    section.paragraphs.append(
        "Souto-Iglesias & Botia-Vera (2011), SPHERIC benchmark test 10: a 900 x 508 mm tank "
        "(2D here; breadth 62 mm) with 93 mm of water at 19 C rolls about the centre of its "
        "bottom, theta = 3.982 deg sin(2 pi (t - 0.1704 s) / 1.6365 s) - 0.030 deg (the fit of "
        "the measured record) after a smooth start from rest over 0.4 s (solver.motion.roll). "
        "Sensor S1 on the left wall at 93 mm, the still-water level: it is dry between "
        "impacts. Per run, the first four impacts at S1 (solver.analysis.impacts; "
        "study.metrics.impact_rule): an impact is a wet spell whose pressure exceeds rho g h "
        "= 910 Pa (h the fill depth), the same threshold for every method and spacing; "
        "its peak is that of the record as a 20 kHz sensor samples it (means over 50 us "
        "bins; no other smoothing: an impact peak lasts milliseconds, and the project's 5 ms "
        "smoothing of the sloshing peaks would cut it). The study writes S1 at 20 kHz, so "
        "the record is its own sensor record, and the solver's step (0.3-1.5 ms) is longer "
        "than the sensor's period: a spike of the original method's spurious pressure "
        "oscillation inside an impact goes into its peak, which is what the present method "
        "is built to remove. The impulse is the integral of the record between the threshold"
        " crossings. Over the ensemble members "
        "(a 1e-6 l0 start perturbation each, member 0 the exact lattice): mean, standard "
        "deviation and 5 / 95 percentiles, as the benchmark reports its about 100 "
        "repetitions."
    )
    section.paragraphs.append(
        "Measured (data/experiments/spheric10_lateral_water/): the peaks of the first four "
        "impacts at sensor 1 in 102 repetitions of the experiment (Souto-Iglesias, Botia-Vera "
        "& Bulian 2011), which the headline figure draws as boxes beside the simulated "
        "members; the table below sets the simulated medians against them (ratio of medians, "
        "and the fraction of the repetitions below the simulated median). No measured "
        "impulse exists. What the comparison leaves out: the lateral impact entraps air (the "
        "benchmark document warns of it), which this single-phase model leaves out, so the "
        "computed peaks are those of an impact without an air cushion; the sensor's diameter "
        "is not stated, and the simulated S1 is a point probe; and the peak grows as the "
        "spacing shrinks (docs/rolling.md), where the impulse is steadier. Impacts are "
        "numbered in the order they occur at S1: where a run has an extra impact, its impact k "
        "is another wave than the measured impact k; the figure notes where a simulated impact "
        "peaks more than a quarter roll period from the reference record's."
    )
    if comparison is not None and len(comparison):
        section.tables.append(
            ("Impact peaks at S1 against the 102 measured repetitions", comparison)
        )
    if "spheric10_impacts" in figures:
        section.paragraphs.append(
            "The S1 records and the impacts against the measured repetitions: the headline's "
            "figure."
        )
    view = impact_view(impacts)
    if len(view):
        section.tables.append(
            (
                "First four impacts at S1: ensemble mean, standard deviation, 5 / 95 percentiles",
                view,
            )
        )
    rolling_runs = runs[runs["case"].isin(names) | runs["ensemble"].isin(names)]
    keep = ["case", "method", "l0_mm", "status"] + [
        c
        for c in ("metric.run_up_max", "metric.roof_clearance", "metric.impacts_found")
        if c in rolling_runs
    ]
    if len(rolling_runs) and len(keep) > 4:
        clearance = rolling_runs.get("metric.roof_clearance")
        if clearance is not None and clearance.notna().any():
            lowest = float(clearance.min())
            section.paragraphs.append(
                "Run-up: the highest water level at the wall gauges stays "
                f"{lowest * 1000:.0f} mm below the roof in every run (the roof is never "
                "reached)."
                if lowest > 0
                else "Run-up: in some runs the water reaches the roof (table below)."
            )
        section.tables.append(("Run-up and impacts found, per run", rolling_runs[keep]))
    return section


def _interval(value, lo, hi, scale=1e-3, digits=3) -> str:
    """``value [lo, hi]`` times ``scale`` with ``digits`` significant digits ("-" for NaN)."""
    if not np.isfinite(value):
        return "-"
    text = f"{value * scale:.{digits}g}"
    if np.isfinite(lo) and np.isfinite(hi):
        text += f" [{lo * scale:.{digits}g}, {hi * scale:.{digits}g}]"
    return text


def load_fit_view(fits: pd.DataFrame, settings: dict) -> pd.DataFrame:
    """The fits of :func:`study.loads.fit_rows` for print: per method, spacing and family the
    impacts, the parameters, the AD p-value and the return levels in kPa with their intervals."""
    if fits is None or not len(fits) or "family" not in fits:
        return pd.DataFrame()
    rows = []
    for _, row in fits[fits["family"].notna()].iterrows():
        names = [n for n in ("shape", "location", "scale") if n in row and np.isfinite(row[n])]
        out = {
            "method": row["method"],
            "l0_mm": row["l0_mm"],
            "family": row["family"],
            "n": int(row["n"]),
            # the intervals of the parameters: reports/data/load_fits.csv
            "parameters (Pa)": ", ".join(f"{n} {row[n]:.3g}" for n in names),
            "AD p": f"{row['ad_p_value']:.3f}",
        }
        for hours in settings.get("return_periods_h", [1, 3]):
            for label in ("model", "full_scale"):
                key = f"return_{hours:g}h_{label}"
                title = (
                    f"{hours:g} h, model (kPa)"
                    if label == "model"
                    else f"{hours:g} h, 1:{settings.get('full_scale_factor', 50):g} (kPa)"
                )
                out[title] = _interval(row[f"{key}_pa"], row[f"{key}_lo_pa"], row[f"{key}_hi_pa"])
        rows.append(out)
    return pd.DataFrame(rows)


def measured_fits_view(measured_fits: pd.DataFrame) -> pd.DataFrame:
    """The measured fit table (:func:`solver.analysis.loads.grouped_fit_table`) as one row per
    impact: the AD p-value of every family (``*``: rejected at the 5 % level) and the families
    rejected."""
    rows = []
    for impact, sub in measured_fits.groupby("impact", sort=True):
        row = {"impact": int(impact), "repetitions": int(sub["n"].iloc[0])}
        for family, p in zip(sub["family"], sub["ad_p_value"], strict=True):
            row[family] = f"{p:.3f}{' *' if p < 0.05 else ''}"
        rejected = sub.loc[sub["ad_p_value"] < 0.05, "family"]
        row["rejected at 5 %"] = ", ".join(rejected) if len(rejected) else "none"
        rows.append(row)
    return pd.DataFrame(rows)


def _members(value) -> str:
    """A member count of :func:`solver.analysis.loads.members_to_detect` (NaN: over 200)."""
    return "> 200" if not np.isfinite(value) else f"{value:.0f}"


def measured_tests_view(tests: pd.DataFrame) -> pd.DataFrame:
    """:func:`study.loads.measured_comparison_rows` for print: one row per method and spacing,
    the impacts 1-4 side by side ("a / b / c / d")."""
    if tests is None or not len(tests) or "impact" not in tests:
        return pd.DataFrame()

    def joined(sub, column, form):
        values = sub[column] if column in sub else pd.Series(math.nan, index=sub.index)
        return " / ".join(form(float(v)) for v in values)

    rows = []
    for (method, l0), sub in tests.sort_values("impact").groupby(["method", "l0_mm"], sort=False):
        rows.append(
            {
                "method": method,
                "l0_mm": l0,
                "members, impacts 1-4": joined(sub, "members", lambda v: f"{v:.0f}"),
                "AD p": joined(sub, "ad_p_value", lambda v: f"{v:.3f}"),
                "KS p": joined(sub, "ks_p_value", lambda v: f"{v:.3f}"),
                "median ratio": joined(sub, "median_ratio", lambda v: f"{v:.2f}"),
                "power, 20 % shift": joined(sub, "power_20pct", lambda v: f"{v:.2f}"),
            }
        )
    return pd.DataFrame(rows)


def detection_view(tests: pd.DataFrame) -> pd.DataFrame:
    """Per impact the members a KS comparison with the measured repetitions needs to see a 10 %
    and a 20 % shift with power 0.8 (a property of the measured sample alone)."""
    if tests is None or not len(tests) or "members_for_10pct" not in tests:
        return pd.DataFrame()
    first = tests.sort_values("impact").groupby("impact", sort=True).first().reset_index()
    return pd.DataFrame(
        {
            "impact": first["impact"].astype(int),
            "members for a 10 % shift": first["members_for_10pct"].astype(float).map(_members),
            "members for a 20 % shift": first["members_for_20pct"].astype(float).map(_members),
        }
    )


def impact_statistics_section(tables, figures, variant) -> Section:
    """The "Impact statistics" section (issue 37): the impact tables of every run, the fits to
    the pooled impacts of the irregular-sea case with their return levels, the measured SPHERIC
    10 distributions and the simulated peaks against them; labelled as numerical-model load
    statistics."""
    settings = variant.get("load_statistics", {})
    section = Section("Impact statistics", figures_first=True)
    gap = float(settings.get("declustering_periods", 0.25))
    scale = float(settings.get("full_scale_factor", 50))
    section.paragraphs.append(
        "Numerical-model load statistics of a single-phase, incompressible 2D model at the "
        "stated spacing, not class design loads: no entrapped or compressed air, no liquid "
        "compressibility, a point sensor read at the run's output interval (SPHERIC 10: 50 us "
        "bin means), no third dimension; the peak grows as the spacing shrinks, the impulse is "
        "steadier (docs/loads.md). Every impact of every probe of every run (a wet spell above "
        f"rho g h of the fill, spells closer than {gap:g} forcing periods merged; start, end, "
        "peak, 10-90 % rise time, duration, impulse): one CSV per run and per ensemble under "
        "reports/data/impact_tables/ (index: reports/data/impact_index.csv)."
    )
    fits = tables.get("load_fits")
    case = settings.get("case") or next(
        (n for n, spec in variant["cases"].items() if spec["kind"] == "irregular"), None
    )
    if case is not None:
        spec = variant["cases"][case]
        section.paragraphs.append(
            f"Irregular sea ({case}): the Hu tank under JONSWAP sway (Tp 1.3 s, significant "
            f"double amplitude 0.12 m), {int(spec.get('realizations', 1))} realizations of "
            f"{float(spec['end']):g} s (motion seeds 0, 1, ...; the 5 s ramp left out), both "
            "walls' P1 pooled. Maximum-likelihood fits with seeded-bootstrap intervals and an "
            "Anderson-Darling p-value from a parametric bootstrap (small: the family is "
            f"rejected); the GPD over the {100 * float(settings.get('gpd_quantile', 0.7)):.0f} % "
            "point. The D-hour return level is exceeded once in D at the observed impact rate "
            f"(P = 1 / (rate D)). 1:{scale:g}: Froude-scaled (time x {math.sqrt(scale):.3g}, "
            f"pressure x {scale:g}), an illustration only: impact pressures do not scale by "
            "Froude."
        )
        view = load_fit_view(fits, settings)
        if len(view):
            title = (
                "Fits to the pooled impact peaks, return levels at model scale and Froude-scaled "
                "(kPa [90 % interval])"
            )
            section.tables.append((title, view))
            section.summary_tables.add(title)
        else:
            section.paragraphs.append(
                "MISSING: the irregular case has fewer than 20 impacts after the ramp in every "
                "run set: no fit."
            )
        if "impact_exceedance" in figures:
            section.figures.append(
                (
                    figures["impact_exceedance"],
                    "Pooled impact peaks at P1 against their exceedance probability per impact, "
                    "with the fitted families and their 90 % bands; dotted: the 1 h and 3 h "
                    "return periods at model scale.",
                )
            )
    measured_fits = tables.get("spheric10_measured_fits")
    tests_table = tables.get("spheric10_measured_tests")
    if measured_fits is not None and len(measured_fits):
        section.paragraphs.append(
            "Measured (data/experiments/spheric10_lateral_water/): the 102 repetitions of each "
            "of the first four SPHERIC 10 impacts at S1, fitted as above (parameters and 1 % "
            "levels: reports/data/spheric10_measured_fits.csv); the AD p-values (*: rejected at "
            "5 %), and the members a KS comparison needs to see a 10 % or 20 % shift of the "
            "median with power 0.8."
        )
        view = measured_fits_view(measured_fits)
        detect = detection_view(tests_table)
        if len(detect):
            view = view.merge(detect, on="impact", how="left")
        section.tables.append(("Fits to the measured SPHERIC 10 peaks: AD p-values", view))
    tests = measured_tests_view(tests_table)
    if len(tests):
        section.paragraphs.append(
            "Simulated against measured (solver.analysis.loads.compare_samples): the members of "
            "each method and spacing per impact against the 102 repetitions, two-sample "
            "Anderson-Darling (scipy caps its p-value to [0.001, 0.25]) and Kolmogorov-Smirnov "
            "p-values, the ratio of the medians (its bootstrap interval in "
            "reports/data/spheric10_measured_tests.csv) and the power of the KS test at the 5 % "
            "level for that many members to see a 20 % shift, impacts 1 / 2 / 3 / 4."
        )
        section.tables.append(("SPHERIC 10 peaks: simulated members against measured", tests))
    if "spheric10_qq" in figures:
        section.figures.append(
            (
                figures["spheric10_qq"],
                "SPHERIC 10, S1: simulated member peaks against the measured quantiles, per "
                "impact (dashed: equal quantiles).",
            )
        )
    return section
