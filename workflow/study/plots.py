"""Study figures (the paper's Fig. 1, 3, 5, 6, 7 style, convergence, work-precision, stability).

Every function reads run files (netCDF written by the solver) or study tables, draws one figure,
and writes it as ``<stem>.png`` and ``<stem>.pdf`` together with ``<stem>.csv``, the data the
figure was drawn from (long format, SI units in the column names). Runs that went unstable are
drawn up to where they stopped and named as such in the legend or a note; a missing measured
series is said in the figure, never drawn.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import xarray as xr  # noqa: E402

from solver.analysis import experiments, reference, theory  # noqa: E402
from solver.methods import METHODS  # noqa: E402
from study import metrics  # noqa: E402

METHOD_LABEL = {name: cls.label for name, cls in METHODS.items()}
METHOD_COLOUR = dict(zip(METHODS, ["tab:blue", "tab:red", "tab:green", "tab:purple"], strict=False))


def save(fig, stem: str | Path, data: pd.DataFrame) -> None:
    """Write ``stem.png``, ``stem.pdf`` and the figure's data ``stem.csv``."""
    stem = str(stem)  # not Path.with_suffix: stems such as "fig6_sloshing_T1.3_pressure"
    Path(stem).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(stem + ".png", dpi=130, bbox_inches="tight")
    fig.savefig(stem + ".pdf", bbox_inches="tight")
    plt.close(fig)
    data.to_csv(stem + ".csv", index=False)


def _open(path):
    with xr.open_dataset(path) as ds:
        return ds.load()


def _status_note(ds) -> str:
    """`` [unstable at t=... s]`` for a run that did not complete (the reason is in the tables)."""
    status = ds.attrs.get("status", "?")
    if status == "completed":
        return ""
    when = metrics.parse_status(status)["failure_time_s"]
    return f" [unstable at t={when:.3g} s]" if np.isfinite(when) else f" [{status[:40]}]"


def _robust_ylim(runs, probe):
    """y-limits: the full range of the completed runs (an unstable run's blow-up would flatten
    everything else); with no completed run, up to the 99th percentile of all samples."""
    done = [ds for ds in runs if ds.attrs.get("status") == "completed"]
    series = [metrics._probe_series(ds, probe)[1] for ds in (done or runs)]
    values = np.concatenate(series) if series else np.zeros(0)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None
    top = float(values.max()) if done else float(np.percentile(values, 99.0))
    bottom = min(0.0, float(values.min()) if done else float(np.percentile(values, 1.0)))
    span = max(top - bottom, 1.0)
    return bottom - 0.05 * span, top + 0.1 * span


def _label(ds) -> str:
    return f"{METHOD_LABEL.get(ds.attrs['method'], ds.attrs['method'])}{_status_note(ds)}"


def _scene(ds) -> dict:
    return json.loads(ds.attrs["scene_json"])


def fig1_dambreak(run_files, particle_files, stem) -> None:
    """Fig. 1 style: free-surface shapes at Martin & Moyce times (particles of the finest runs,
    one row per method) and surge front Z(T) and column height H(tau) against Martin & Moyce
    (1952), every spacing and method."""
    runs = [_open(f) for f in run_files]
    snaps = [_open(f) for f in particle_files]
    n_snap = max((s.sizes.get("snapshot", 0) for s in snaps), default=0)
    ncols = max(n_snap, 2)
    fig = plt.figure(figsize=(2.2 * ncols, 2.0 * len(snaps) + 3.2))
    grid = fig.add_gridspec(len(snaps) + 1, ncols, height_ratios=[1] * len(snaps) + [1.6])
    rows = []
    for i, s in enumerate(snaps):
        scene = _scene(s)
        a, _ = metrics._column(scene)
        factor = theory.dambreak_scales(a).surge_time_factor
        for j in range(ncols):
            ax = fig.add_subplot(grid[i, j])
            ax.set_aspect("equal")
            ax.set_xlim(0, scene["tank"]["length"])
            ax.set_ylim(0, 0.32)
            ax.tick_params(labelsize=6)
            if j >= s.sizes.get("snapshot", 0):
                ax.text(
                    0.5,
                    0.5,
                    "no snapshot\n(run stopped)",
                    ha="center",
                    va="center",
                    transform=ax.transAxes,
                    fontsize=7,
                )
                continue
            x = s["particle_x"].values[j]
            y = s["particle_y"].values[j]
            p = s["particle_pressure"].values[j]
            ok = np.isfinite(x) & np.isfinite(y)
            ax.scatter(x[ok], y[ok], s=0.4, c=p[ok], cmap="viridis", vmin=0, vmax=3000)
            t = float(s["snapshot_time"].values[j])
            ax.set_title(
                f"{METHOD_LABEL[s.attrs['method']]}\nt={t:.3f} s, T={t * factor:.2f}", fontsize=7
            )
            rows.append(
                pd.DataFrame(
                    {
                        "panel": "shape",
                        "method": s.attrs["method"],
                        "l0_m": s.attrs["l0"],
                        "time_s": t,
                        "x_m": x[ok],
                        "y_m": y[ok],
                        "pressure_pa": p[ok],
                    }
                )
            )
    ax_front = fig.add_subplot(grid[-1, : ncols // 2])
    ax_col = fig.add_subplot(grid[-1, ncols // 2 :])
    table2 = reference.martin_moyce_surge_front()
    table6 = reference.martin_moyce_column_height()
    ax_front.plot(table2["T"], table2["Z"], "ko", ms=4, label="Martin & Moyce (1952)")
    ax_col.plot(table6["tau"], table6["H"], "ko", ms=4, label="Martin & Moyce (1952)")
    for ds in runs:
        scene = _scene(ds)
        a, n2 = metrics._column(scene)
        t = ds["time"].values
        style = {
            "color": METHOD_COLOUR[ds.attrs["method"]],
            "lw": 1,
            "alpha": 0.4 + 0.6 * (ds.attrs["l0"] == min(r.attrs["l0"] for r in runs)),
        }
        label = f"{_label(ds)}, l0={ds.attrs['l0'] * 1000:g} mm"
        if "surge_front" in ds:
            T, Z = theory.surge_front_nondim(t, ds["surge_front"].values, a)
            ax_front.plot(T, Z, label=label, **style)
            rows.append(
                pd.DataFrame(
                    {
                        "panel": "surge_front",
                        "method": ds.attrs["method"],
                        "l0_m": ds.attrs["l0"],
                        "T": T,
                        "Z": Z,
                    }
                )
            )
        level = ds["water_level"].isel(gauge=0).values
        tau, H = theory.column_height_nondim(t, level, a, n2)
        ax_col.plot(tau, H, label=label, **style)
        rows.append(
            pd.DataFrame(
                {
                    "panel": "column_height",
                    "method": ds.attrs["method"],
                    "l0_m": ds.attrs["l0"],
                    "tau": tau,
                    "H": H,
                }
            )
        )
    ax_front.set(xlabel="T = t sqrt(2g/a)", ylabel="Z = x/a", xlim=(0, 4), ylim=(1, 4.2))
    ax_col.set(xlabel="tau = t sqrt(g/a)", ylabel="H = h/(n^2 a)", xlim=(0, 3), ylim=(0, 1.05))
    ax_front.legend(fontsize=5, loc="lower right")
    ax_front.set_title("surge front", fontsize=8)
    ax_col.set_title("residual column", fontsize=8)
    fig.suptitle(
        "Dam break (Fig. 1 style): shapes (colour: pressure, Pa) and Martin & Moyce", fontsize=9
    )
    save(fig, stem, pd.concat(rows, ignore_index=True) if rows else pd.DataFrame())


def _member(ds) -> int:
    return int(_scene(ds)["fluid"].get("seed", 0)) if _scene(ds)["fluid"].get("perturbation") else 0


def _by_method(runs) -> dict[str, list]:
    """Runs grouped by method, member 0 (the exact lattice) first."""
    groups: dict[str, list] = {}
    for ds in sorted(runs, key=_member):
        groups.setdefault(ds.attrs["method"], []).append(ds)
    return groups


def pressure_history(run_files, probe, stem, title, t_window=None, measured_case=None) -> None:
    """Fig. 3/7 style: probe pressure against time per method: member 0 (the exact lattice)
    as a line and, when the runs hold an ensemble, the range of its members as a band; a note
    when ``data/experiments/`` has no measured series for ``measured_case`` (one that exists
    is scored and drawn by :func:`fig6_measured`). For a sloshing tank a second
    panel shows the phase-averaged pressure over the analysed periods
    (:func:`metrics.phase_average_of_case`): the mean of the members and the band of their
    range (one member: mean +- the standard deviation over the periods)."""
    runs = [_open(f) for f in run_files]
    groups = _by_method(runs)
    sloshing = _scene(runs[0])["motion"]["kind"] == "sway"
    if sloshing:
        fig, (ax, ax_phase) = plt.subplots(
            1, 2, figsize=(12, 3.6), gridspec_kw={"width_ratios": [2.2, 1]}
        )
    else:
        fig, ax = plt.subplots(figsize=(9, 3.6))
    rows = []
    for method, members in groups.items():
        colour = METHOD_COLOUR[method]
        t, p = metrics._probe_series(members[0], probe)
        keep = np.ones(t.size, bool)
        if t_window is not None:
            keep = (t >= t_window[0]) & (t <= t_window[1])
        label = f"{_label(members[0])}, l0={members[0].attrs['l0'] * 1000:g} mm"
        if len(members) > 1:
            others = np.array(
                [np.interp(t, *metrics._probe_series(ds, probe), right=np.nan) for ds in members]
            )
            low, high = np.nanmin(others, axis=0), np.nanmax(others, axis=0)
            ax.fill_between(t[keep], low[keep], high[keep], color=colour, alpha=0.25, lw=0)
            label += f" (band: range of {len(members)} members)"
            rows.append(
                pd.DataFrame(
                    {
                        "series": f"{method} member range",
                        "time_s": t[keep],
                        "pressure_pa": high[keep],
                        "low_pa": low[keep],
                    }
                )
            )
        ax.plot(t[keep], p[keep], lw=0.7, color=colour, label=label)
        rows.append(
            pd.DataFrame(
                {
                    "series": method,
                    "l0_m": members[0].attrs["l0"],
                    "time_s": t[keep],
                    "pressure_pa": p[keep],
                }
            )
        )
        if sloshing:
            rows.append(_phase_panel(ax_phase, method, members, probe))
    note = None
    if measured_case is not None:
        if experiments.find_measured_series(measured_case, "P1") is None:
            note = (
                f"No measured series for {measured_case} in data/experiments/: "
                "the experiment is not overlaid."
            )
        else:
            note = f"The measured {measured_case} series is compared in the Fig. 6 figure."
    if note:  # under the axes, where no curve or legend can hide it
        fig.text(0.01, -0.02, note, va="top", fontsize=8)
    limits = _robust_ylim(runs, probe)
    if limits is not None:
        ax.set_ylim(*limits)
        off = [
            f"{_label(ds)}: max {np.nanmax(metrics._probe_series(ds, probe)[1]):.3g} Pa"
            for ds in runs
            if np.nanmax(metrics._probe_series(ds, probe)[1], initial=0.0) > limits[1]
        ]
        if off:
            ax.text(
                0.01,
                0.03,
                "off scale (blow-up before the stop): " + "; ".join(off),
                transform=ax.transAxes,
                fontsize=6,
                va="bottom",
            )
    ax.set(xlabel="time (s)", ylabel=f"pressure at {probe} (Pa)", title=title)
    ax.legend(fontsize=7, loc="upper right")
    save(fig, stem, pd.concat(rows, ignore_index=True) if rows else pd.DataFrame())


def _phase_panel(ax, method, members, probe) -> pd.DataFrame:
    """The phase-averaged probe pressure of a method's members with its band (see
    :func:`pressure_history`); returns the data drawn."""
    case = {"kind": "sloshing", "probe": probe}
    curves = [metrics.phase_average_of_case(ds, case) for ds in members]
    curves = [c for c in curves if len(c)]
    if not curves:
        ax.text(0.5, 0.5, f"{METHOD_LABEL[method]}: no analysed period", transform=ax.transAxes)
        return pd.DataFrame()
    phase = curves[0]["phase"].to_numpy(float)
    means = np.array([c["mean_pa"].to_numpy(float) for c in curves])
    mean = means.mean(axis=0)
    if len(curves) > 1:
        low, high, what = means.min(axis=0), means.max(axis=0), f"range of {len(curves)} members"
    else:
        std = curves[0]["std_pa"].to_numpy(float)
        low, high, what = mean - std, mean + std, "+- std over periods"
    colour = METHOD_COLOUR[method]
    ax.fill_between(phase, low, high, color=colour, alpha=0.25, lw=0)
    periods = int(curves[0]["periods"].iloc[0])
    ax.plot(phase, mean, color=colour, lw=1.0, label=f"{METHOD_LABEL[method]} (band: {what})")
    ax.set(
        xlabel="phase (fraction of the forcing period)",
        ylabel=f"phase-averaged pressure at {probe} (Pa)",
        title=f"phase average over {periods} analysed periods",
    )
    ax.legend(fontsize=6, loc="upper right")
    return pd.DataFrame(
        {"series": f"{method} phase average", "phase": phase, "pressure_pa": mean, "low_pa": low}
        | {"high_pa": high}
    )


#: the curves of the Fig. 6 comparison: (method of the run, variable, label, line style)
_SCORED_CURVES = (
    ("original", "pressure", "original MPS", "-"),
    ("subflow", "pressure", "present: P_ALE", "-"),
    ("subflow", "pressure_mps", "present run: its MPS pressure", "--"),
    ("stabilised", "pressure", "stabilised MPS", "-"),
)


def fig6_measured(run_files, stem, title, measured_case) -> None:
    """Fig. 6 style against the experiment (issue 18): per end wall (P1 left and right) the
    phase average over periods 13-18 of each method's pressure (member 0), aligned on the
    measured trace and clipped at 2500 Pa as the score does (:mod:`solver.analysis.scoring`),
    and the last three periods overlaid with the measured trace repeated (aligned on the first
    curve). Runs that do not cover 18 periods are named in a note, not scored."""
    from solver.analysis import scoring

    measured = experiments.find_measured_series(measured_case, "P1")
    runs = [_open(f) for f in run_files]
    groups = _by_method(runs)
    probes = scoring.p1_probes(runs[0])
    fig, axes = plt.subplots(
        len(probes),
        2,
        figsize=(12, 3.2 * len(probes)),
        squeeze=False,
        gridspec_kw={"width_ratios": [1, 1.6]},
    )
    rows, notes = [], []
    if measured is None:
        notes.append(f"No measured series for {measured_case} in data/experiments/.")
    for (ax_phase, ax_time), probe in zip(axes, probes, strict=True):
        anchor_shift = None
        for method, variable, label, style in _SCORED_CURVES:
            if method not in groups or variable not in groups[method][0]:
                continue
            ds = groups[method][0]
            t, p = metrics._probe_series(ds, probe, variable)
            period = float(_scene(ds)["motion"]["period"])
            colour = METHOD_COLOUR[method]
            if measured is None or not scoring.scorable(t, period):
                notes.append(f"{label} ({probe}): {_status_note(ds) or 'fewer than 18 periods'}")
                continue
            score = scoring.score_series(t, p, period, measured.abscissa, measured.pressure)
            name = f"{label}, l0={ds.attrs['l0'] * 1e3:g} mm"
            ax_phase.plot(
                score.phase,
                score.simulated,
                style,
                color=colour,
                lw=1.0,
                label=f"{name}: {score.impulse_error:+.1%}, {score.rms_pa:.0f} Pa",
            )
            last = (t >= 15 * period) & (t <= 18 * period)
            ax_time.plot(t[last], p[last], style, color=colour, lw=0.7, label=name)
            rows.append(
                pd.DataFrame(
                    {
                        "series": f"{label} {probe}",
                        "panel": "phase average",
                        "x": score.phase,
                        "pressure_pa": score.simulated,
                    }
                )
            )
            rows.append(
                pd.DataFrame(
                    {
                        "series": f"{label} {probe}",
                        "panel": "periods 16-18",
                        "x": t[last],
                        "pressure_pa": p[last],
                    }
                )
            )
            if anchor_shift is None:
                anchor_shift, anchor_period, anchor_label = score.shift_phase, period, label
                ax_phase.plot(score.phase, score.measured, "k-", lw=1.4, label="measured")
                rows.append(
                    pd.DataFrame(
                        {
                            "series": "measured",
                            "panel": "phase average",
                            "x": score.phase,
                            "pressure_pa": score.measured,
                        }
                    )
                )
        if anchor_shift is not None:
            # the trace's phase phi sits at simulated phase phi + shift (Score.simulated)
            k = np.arange(14, 19)[:, None]
            tm = ((k + measured.abscissa[None, :] + anchor_shift) * anchor_period).ravel()
            pm = np.tile(measured.pressure, k.size)
            inside = (tm >= 15 * anchor_period) & (tm <= 18 * anchor_period)
            ax_time.plot(
                tm[inside], pm[inside], "k-", lw=1.0, label=f"measured (aligned on {anchor_label})"
            )
        ax_phase.set(
            xlabel="phase of the measured trace",
            ylabel=f"pressure at {probe} (Pa)",
            title=f"{probe}: periods 13-18, aligned, clipped at 2500 Pa (impulse error, RMS)",
        )
        ax_time.set(
            xlabel="time (s)", ylabel=f"pressure at {probe} (Pa)", title=f"{probe}: periods 16-18"
        )
        for ax in (ax_phase, ax_time):
            ax.title.set_fontsize(8)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=6, loc="upper right")
    if measured is not None:
        notes.insert(
            0,
            "Measured: "
            + measured.metadata["source"].split(":")[0].strip()
            + "; a digitised, phase-folded trace whose phase origin is not stated: each "
            "simulation is aligned on it by circular cross-correlation.",
        )
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    if notes:  # under the axes, where no curve or legend can hide it
        fig.text(0.01, -0.01, "\n".join(notes), va="top", fontsize=7)
    save(fig, stem, pd.concat(rows, ignore_index=True) if rows else pd.DataFrame())


#: the most snapshots Fig. 5 draws per method (the scene's 8 phases of one period)
FIG5_PANELS = 8


def fig5_indices(snapshots, panels: int = FIG5_PANELS) -> list[int]:
    """The snapshots Fig. 5 draws: all of them up to ``panels``; of a run that asked for more
    (the animation's frames, ``animation_frames``), every ``n / panels``-th of the times the
    scene asked for (of 40 frames over a period: its 8 phases k T / 8), those the run took."""
    taken = snapshots["snapshot_requested_time"].values if snapshots.sizes.get("snapshot") else []
    asked = sorted(float(t) for t in json.loads(snapshots.attrs["scene_json"])["snapshots"])
    if len(asked) <= panels:
        return list(range(len(taken)))
    wanted = {round(asked[k * len(asked) // panels], 6) for k in range(panels)}
    return [j for j, t in enumerate(taken) if round(float(t), 6) in wanted]


def fig5_snapshots(particle_files, stem, title) -> None:
    """Fig. 5 style: particle snapshots over one period after the ramp, coloured by pressure;
    one row per method (a run that stopped before the snapshots shows a note); at most
    :data:`FIG5_PANELS` per method (:func:`fig5_indices`)."""
    snaps = [_open(f) for f in particle_files]
    picks = [fig5_indices(s) for s in snaps]
    ncols = max(max((len(pick) for pick in picks), default=0), 1)
    cols = min(ncols, 4)
    nrows_per = int(math.ceil(ncols / cols))
    fig, axes = plt.subplots(
        nrows_per * len(snaps),
        cols,
        squeeze=False,
        figsize=(3.2 * cols, 1.2 * nrows_per * len(snaps) + 0.6),
    )
    rows = []
    mappable = None
    for i, (s, pick) in enumerate(zip(snaps, picks, strict=True)):
        scene = _scene(s)
        n = len(pick)
        for panel in range(nrows_per * cols):
            ax = axes[i * nrows_per + panel // cols, panel % cols]
            ax.set_aspect("equal")
            ax.set_xlim(0, scene["tank"]["length"])
            ax.set_ylim(0, min(scene["tank"]["height"], 0.2))
            ax.tick_params(labelsize=6)
            if panel >= n:
                if panel == 0:
                    ax.text(
                        0.02,
                        0.5,
                        f"{_label(s)}: no snapshot\n(run stopped earlier)",
                        transform=ax.transAxes,
                        fontsize=7,
                        va="center",
                    )
                continue
            j = pick[panel]
            x, y = s["particle_x"].values[j], s["particle_y"].values[j]
            p = s["particle_pressure"].values[j]
            ok = np.isfinite(x) & np.isfinite(y)
            mappable = ax.scatter(x[ok], y[ok], s=0.5, c=p[ok], cmap="viridis", vmin=0, vmax=1500)
            t = float(s["snapshot_time"].values[j])
            ax.set_title(f"{METHOD_LABEL[s.attrs['method']]}, t={t:.3f} s", fontsize=7)
            rows.append(
                pd.DataFrame(
                    {
                        "method": s.attrs["method"],
                        "l0_m": s.attrs["l0"],
                        "time_s": t,
                        "x_m": x[ok],
                        "y_m": y[ok],
                        "pressure_pa": p[ok],
                    }
                )
            )
    if mappable is not None:
        fig.colorbar(mappable, ax=axes, shrink=0.6, label="pressure (Pa)")
    fig.suptitle(title, fontsize=9)
    save(fig, stem, pd.concat(rows, ignore_index=True) if rows else pd.DataFrame())


#: the statistics drawn against the spacing (a case shows those it has), with their axis labels
CONVERGENCE_PANELS = {
    "surge_front_rms": "surge front RMS error (vs Martin & Moyce)",
    "impact_pressure": "first-impact peak, 5 ms-smoothed (Pa)",
    "impact_impulse": "first-impact impulse (Pa s)",
    "hydrostatic_error": "hydrostatic error (vs rho g d)",
    "primary_pressure_median": "median primary peak, 5 ms-smoothed (Pa)",
    "impulse_mean": "mean impulse per period (Pa s)",
    "primary_phase_median": "median primary-peak phase",
}


def convergence_figure(ensemble: pd.DataFrame, stem) -> None:
    """Ensemble medians of the load statistics against spacing, every method, with the
    ensemble spread (robust standard deviation of the members) as error bars."""
    cases = list(dict.fromkeys(ensemble["case"]))
    panels = [
        (case, statistic)
        for case in cases
        for statistic in CONVERGENCE_PANELS
        if np.isfinite(
            ensemble.loc[
                (ensemble["case"] == case) & (ensemble["statistic"] == statistic), "median"
            ].to_numpy(float)
        ).any()
    ]
    ncols = 3
    nrows = max(1, int(math.ceil(len(panels) / ncols)))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.0 * ncols, 2.9 * nrows), squeeze=False)
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    drawn = []
    for ax, (case, statistic) in zip(axes.flat, panels, strict=False):
        sub = ensemble[(ensemble["case"] == case) & (ensemble["statistic"] == statistic)]
        for method, group in sub.groupby("method"):
            group = group.sort_values("l0_mm")
            spread = group["spread"].to_numpy(float)
            ax.errorbar(
                group["l0_mm"],
                group["median"],
                yerr=np.where(np.isfinite(spread), spread, 0.0),
                fmt="o-",
                color=METHOD_COLOUR[method],
                label=f"{METHOD_LABEL[method]} (members: {int(group['members'].max())})",
                ms=3,
                capsize=2,
            )
        drawn.append(sub)
        ax.set_xscale("log")
        # ticks at the spacings run: a log axis spanning less than a decade otherwise labels its
        # minor ticks in scientific notation, in a large font, over each other
        spacings = sorted(float(v) for v in sub["l0_mm"].unique())
        ax.set_xticks(spacings, [f"{v:g}" for v in spacings])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_title(case, fontsize=8)
        ax.set_ylabel(CONVERGENCE_PANELS[statistic], fontsize=7)
        ax.set_xlabel("particle spacing l0 (mm)", fontsize=7)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6)
    fig.suptitle(
        "Ensemble medians against spacing (error bars: ensemble spread, the RMS deviation of "
        "the members from their median; unstable members left out)",
        fontsize=9,
    )
    fig.tight_layout()
    save(fig, stem, pd.concat(drawn, ignore_index=True) if drawn else ensemble.iloc[:0])


def work_precision_figure(points: pd.DataFrame, stem) -> None:
    """Error against run time: one panel per case, one point per (method, spacing)."""
    cases = list(dict.fromkeys(points["case"]))
    ncols = min(3, max(1, len(cases)))
    nrows = max(1, int(math.ceil(len(cases) / ncols)))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows), squeeze=False)
    for ax in axes.flat[len(cases) :]:
        ax.axis("off")
    for ax, case in zip(axes.flat, cases, strict=False):
        sub = points[points["case"] == case]
        for method, group in sub.groupby("method"):
            group = group.sort_values("wall_time_s")
            ok = np.isfinite(group["error"]) & (group["error"] > 0)
            bar = group["error_bar"].to_numpy(float)[ok.to_numpy()]
            ax.errorbar(
                group["wall_time_s"][ok],
                group["error"][ok],
                yerr=np.where(np.isfinite(bar), np.minimum(bar, 0.9 * group["error"][ok]), 0.0),
                fmt="o-",
                ms=4,
                capsize=2,
                color=METHOD_COLOUR[method],
                label=METHOD_LABEL[method],
            )
            for _, r in group[ok].iterrows():
                ax.annotate(f"{r['l0_mm']:g}", (r["wall_time_s"], r["error"]), fontsize=6)
        positive = np.isfinite(sub["error"]) & (sub["error"] > 0)
        if positive.any():
            ax.set_xscale("log")
            ax.set_yscale("log")
        else:
            ax.text(
                0.5,
                0.5,
                "no positive error to plot\n(single spacing, or unstable)",
                ha="center",
                va="center",
                transform=ax.transAxes,
                fontsize=7,
            )
        label = sub["error_definition"].iloc[0] if len(sub) else ""
        ax.set_title(f"{case}\n{label}", fontsize=7)
        ax.set_xlabel("wall time (s, benchmark TSV)", fontsize=7)
        ax.set_ylabel("error", fontsize=7)
        ax.tick_params(labelsize=6)
        if positive.any():
            ax.legend(fontsize=6)
    fig.suptitle(
        "Error of the ensemble median against run time (labels: l0 in mm; error bars: ensemble "
        "spread, clipped to the log axis; zero-error points left out)",
        fontsize=9,
    )
    fig.tight_layout()
    save(fig, stem, points)


def stability_figure(table: pd.DataFrame, run_files, stem) -> None:
    """Stability study: Courant sweep outcome and the energy history of every stability run."""
    runs = [_open(f) for f in run_files]
    fig, (ax_c, ax_e) = plt.subplots(1, 2, figsize=(11, 3.6))
    courant = table[table["test"] == "courant"]
    rows = []
    for method, group in courant.groupby("method"):
        group = group.sort_values("sweep_value")
        stable = group["stable"].astype(bool)
        ax_c.plot(
            group["sweep_value"],
            group["simulated_s"] / group["end_time_s"],
            "o-",
            color=METHOD_COLOUR[method],
            label=METHOD_LABEL[method],
        )
        ax_c.plot(
            group["sweep_value"][~stable],
            (group["simulated_s"] / group["end_time_s"])[~stable],
            "x",
            ms=9,
            color=METHOD_COLOUR[method],
        )
    ax_c.set(
        xscale="log",
        xlabel="Courant number",
        ylabel="fraction of end time reached",
        title="Courant sweep (x: unstable)",
        ylim=(0, 1.05),
    )
    ax_c.legend(fontsize=7)
    swept = set(table.loc[np.isfinite(table["sweep_value"].to_numpy(float)), "case"])
    for path, ds in zip(run_files, runs, strict=True):
        case, method = Path(path).parts[-4], Path(path).parts[-3]
        e = (ds["kinetic_energy"] + ds["potential_energy"]).values
        t = ds["time"].values
        if case in swept or e.size == 0 or not np.isfinite(e[0]) or e[0] == 0:
            continue
        label = f"{case.removeprefix('stability_')}, {method}{_status_note(ds)}"
        ax_e.plot(t, e / e[0], lw=0.8, ls="-" if method == "original" else "--", label=label)
        rows.append(
            pd.DataFrame(
                {
                    "panel": "energy",
                    "run": f"{case}/{method}",
                    "status": ds.attrs["status"],
                    "time_s": t,
                    "energy_ratio": e / e[0],
                }
            )
        )
    ax_e.set(
        xlabel="time (s)",
        ylabel="E(t) / E(0)",
        title="total energy of the stability runs (dashed: sub-flow)",
    )
    ax_e.legend(fontsize=5)
    save(
        fig,
        stem,
        pd.concat([table.assign(panel="table"), *rows], ignore_index=True) if rows else table,
    )


def rolling_impacts(run_files, impacts_table: pd.DataFrame, probe, stem, title) -> None:
    """The rolling tank (SPHERIC 10): (a) the probe's 20 kHz sensor record
    (:func:`solver.analysis.impacts.sensor_record`) of member 0 at the finest spacing, per
    method, with the first four impacts marked; (b) and (c) the ensemble mean of each impact's
    peak and impulse against the spacing, error bars the members' standard deviation."""
    from solver.analysis import impacts

    runs = [_open(f) for f in run_files]
    groups = _by_method(runs)
    fig, (ax, ax_peak, ax_impulse) = plt.subplots(
        1, 3, figsize=(13, 3.6), gridspec_kw={"width_ratios": [2.2, 1, 1]}
    )
    rows = []
    for method, members in groups.items():
        colour = METHOD_COLOUR[method]
        t, p = metrics._probe_series(members[0], probe)
        ts, ps = impacts.sensor_record(t, p)
        label = f"{_label(members[0])}, l0={members[0].attrs['l0'] * 1000:g} mm, member 0"
        ax.plot(ts, ps, lw=0.5, color=colour, label=label)
        found = impacts.find_impacts(t, p, **metrics.impact_rule(members[0]))
        ax.plot(found["peak_time"], found["peak_pressure"], "v", color=colour, ms=5)
        rows.append(pd.DataFrame({"series": method, "time_s": ts, "pressure_pa": ps}))
    ax.set(xlabel="time (s)", ylabel=f"pressure at {probe}, 20 kHz sensor (Pa)", title=title)
    ax.title.set_fontsize(8)
    ax.legend(fontsize=7, loc="upper left")
    for axis, quantity, ylabel in (
        (ax_peak, "pressure", "impact peak, mean (Pa)"),
        (ax_impulse, "impulse", "impact impulse, mean (Pa s)"),
    ):
        for (method, number), group in _impact_groups(impacts_table, quantity):
            axis.errorbar(
                group["l0_mm"],
                group["mean"],
                yerr=np.nan_to_num(group["std"].to_numpy(float)),
                fmt="o-" if number == 1 else ["s--", "^-.", "d:"][(number - 2) % 3],
                color=METHOD_COLOUR[method],
                alpha=1.0 - 0.18 * (number - 1),
                label=f"{METHOD_LABEL[method]}, impact {number}",
                ms=3,
                capsize=2,
            )
        axis.set_xscale("log")
        axis.set_xlabel("particle spacing l0 (mm)", fontsize=7)
        axis.set_ylabel(ylabel, fontsize=7)
        axis.tick_params(labelsize=7)
    ax_peak.legend(fontsize=5, ncol=2)
    fig.tight_layout()
    save(fig, stem, pd.concat(rows, ignore_index=True) if rows else pd.DataFrame())


def _impact_groups(table: pd.DataFrame, quantity: str):
    """((method, impact number), rows sorted by spacing) of one impact quantity."""
    from solver.analysis.impacts import IMPACT_STATISTIC

    parts = table["statistic"].str.extract(IMPACT_STATISTIC.pattern)
    sub = table.assign(number=parts[0], quantity=parts[1])
    sub = sub[sub["quantity"] == quantity].astype({"number": int})
    for key, group in sub.groupby(["method", "number"]):
        yield key, group.sort_values("l0_mm")
