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
import re
import textwrap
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
    "impact1_impulse": "first-impact impulse at the sensor (Pa s)",
}

#: legend entry of the points that come from a single member (no ensemble, no spread)
ONE_REALIZATION = "hollow: one realization"


def _methods_in(frame: pd.DataFrame) -> list[str]:
    """The methods of a table in the order of :data:`METHODS` (unknown ones last)."""
    present = list(dict.fromkeys(frame["method"]))
    return [m for m in METHODS if m in present] + [m for m in present if m not in METHODS]


def _realizations(frame: pd.DataFrame) -> np.ndarray:
    """Members each row's value is from: ``completed`` where the table has it, else ``members``."""
    column = "completed" if "completed" in frame else "members"
    if column not in frame:
        return np.full(len(frame), 2)
    return frame[column].to_numpy(float)


def _points(ax, x, y, yerr, colour, label, single) -> None:
    """One method's line with error bars and its markers: filled, hollow where ``single``
    (the value is one realization)."""
    x, y, single = np.asarray(x, float), np.asarray(y, float), np.asarray(single, bool)
    ax.errorbar(x, y, yerr=yerr, fmt="-", color=colour, label=label, lw=1, capsize=2)
    ax.plot(x[~single], y[~single], "o", color=colour, ms=5)
    ax.plot(x[single], y[single], "o", color=colour, ms=5, mfc="none", mew=1.2)


def _hollow_lines(ax) -> list:
    """The lines of an axes with hollow markers (points of one realization)."""
    return [
        line
        for line in ax.lines
        if str(line.get_markerfacecolor()) == "none" and len(line.get_xdata())
    ]


def _one_realization_legend(ax, fontsize=6) -> None:
    """The legend, with the hollow-marker entry when the axes has a hollow point."""
    handles, labels = ax.get_legend_handles_labels()
    if _hollow_lines(ax):
        handles.append(
            matplotlib.lines.Line2D([], [], ls="", marker="o", ms=4, mfc="none", color="0.3")
        )
        labels.append(ONE_REALIZATION)
    if handles:
        ax.legend(handles, labels, fontsize=fontsize)


def _readable_log_axis(ax, which: str, values, decades: float = 1.5) -> None:
    """Tick labels of a log axis that never overlap.

    Minor tick labels are always off. An axis spanning less than about a decade (``decades``),
    or with fewer than two powers of ten in view, gets its ticks at the plotted values, thinned
    to at most about five per axis, with plain labels: its default minor labels are in
    scientific notation, in a large font, over each other (as the convergence figure's spacing
    axis, which has its ticks at the spacings).
    """
    axis = ax.xaxis if which == "x" else ax.yaxis
    lo, hi = ax.get_xlim() if which == "x" else ax.get_ylim()
    axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    if not (lo > 0 and hi > lo):
        return
    labelled = math.floor(math.log10(hi) + 1e-9) - math.ceil(math.log10(lo) - 1e-9) + 1
    if math.log10(hi / lo) >= decades and labelled >= 2:
        return
    values = sorted({float(v) for v in values if np.isfinite(v) and lo <= v <= hi})
    gap = math.log10(hi / lo) / 5.0
    kept: list[float] = []
    for v in values:
        if not kept or math.log10(v / kept[-1]) >= gap:
            kept.append(v)
    axis.set_major_locator(matplotlib.ticker.FixedLocator(kept))
    axis.set_major_formatter(matplotlib.ticker.FixedFormatter([f"{v:.3g}" for v in kept]))
    axis.set_minor_locator(matplotlib.ticker.NullLocator())
    (ax.set_xlim if which == "x" else ax.set_ylim)(lo, hi)


def _suptitle(fig, text: str) -> None:
    """A figure title wrapped to the figure's width (a long one would widen the saved PNG)."""
    fig.suptitle("\n".join(textwrap.wrap(text, int(fig.get_figwidth() * 13))), fontsize=9)


def _convergence_panels(ensemble: pd.DataFrame) -> list[tuple[str, str, str]]:
    """``(case, statistic, kind)`` of every panel: ``spacing`` (against the spacing) where the
    statistic has a finite median at two spacings or more, else ``strip`` (its members)."""
    panels = []
    for case in dict.fromkeys(ensemble["case"]):
        for statistic in CONVERGENCE_PANELS:
            sub = ensemble[(ensemble["case"] == case) & (ensemble["statistic"] == statistic)]
            finite = sub[np.isfinite(sub["median"].to_numpy(float))]
            if len(finite):
                kind = "spacing" if finite["l0_mm"].nunique() >= 2 else "strip"
                panels.append((case, statistic, kind))
    return panels


def _spacing_panel(ax, case, statistic, sub) -> pd.DataFrame:
    """Ensemble medians of one statistic against the spacing, every method."""
    for method in _methods_in(sub):
        group = sub[sub["method"] == method].sort_values("l0_mm")
        group = group[np.isfinite(group["median"].to_numpy(float))]
        spread = group["spread"].to_numpy(float)
        _points(
            ax,
            group["l0_mm"],
            group["median"],
            np.where(np.isfinite(spread), spread, 0.0),
            METHOD_COLOUR.get(method, "0.3"),
            METHOD_LABEL.get(method, method),
            _realizations(group) < 2,
        )
    ax.set_xscale("log")
    # ticks at the spacings run: a log axis spanning less than a decade otherwise labels its
    # minor ticks in scientific notation, in a large font, over each other
    spacings = sorted(float(v) for v in sub["l0_mm"].unique())
    ax.set_xticks(spacings, [f"{v:g}" for v in spacings])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_title(f"{case} ({_members_note(sub)})", fontsize=8)
    ax.set_xlabel("particle spacing l0 (mm)", fontsize=7)
    return sub.assign(panel="spacing")


def _members_note(sub: pd.DataFrame) -> str:
    """``members: k`` or ``members: 2 at 14 mm, 1 at 12, 10 mm``: the members run per spacing."""
    per = sub.groupby("l0_mm")["members"].max().sort_index(ascending=False).astype(int)
    if per.nunique() == 1:
        return f"members: {per.iloc[0]}"
    parts = [
        f"{k} at " + ", ".join(f"{v:g}" for v in per.index[per == k]) + " mm" for k in per.unique()
    ]
    return "members: " + "; ".join(parts)


def _convergence_legend(fig, axes, methods, strips: bool) -> None:
    """One legend for the whole figure, under it: the methods, hollow markers, strip lines."""
    line = matplotlib.lines.Line2D
    handles = [
        line([], [], color=METHOD_COLOUR.get(m, "0.3"), marker="o", ms=4, lw=1) for m in methods
    ]
    labels = [METHOD_LABEL.get(m, m) for m in methods]
    if any(_hollow_lines(ax) for ax in axes):
        handles.append(line([], [], ls="", marker="o", ms=4, mfc="none", color="0.3"))
        labels.append(ONE_REALIZATION)
    if strips:
        handles.append(line([], [], color="0.3", lw=1))
        labels.append("one-spacing strip: line at the members' median")
    fig.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=len(handles),
        fontsize=8,
        frameon=False,
    )


def _strip_panel(ax, case, statistic, sub, members) -> pd.DataFrame:
    """One spacing only: the member values of each method side by side (a line at their
    median). From ``members`` (the member table) where given, else the ensemble medians."""
    finite = sub[np.isfinite(sub["median"].to_numpy(float))]
    l0 = float(finite["l0_mm"].iloc[0])
    methods = _methods_in(sub)
    labels, rows = [], []
    for i, method in enumerate(methods):
        colour = METHOD_COLOUR.get(method, "0.3")
        here = sub[(sub["method"] == method) & (sub["l0_mm"].astype(float) == l0)]
        unstable = 0
        if members is not None:
            own = members[
                (members["case"] == case)
                & (members["method"] == method)
                & (members["statistic"] == statistic)
                & (members["l0_mm"].astype(float) == l0)
            ]
            done = own["completed"].astype(bool).to_numpy()
            unstable = int((~done).sum())
            values = own["value"].to_numpy(float)[done]
            values = values[np.isfinite(values)]
            rows.append(own.assign(panel="strip"))
        else:
            values = here["median"].to_numpy(float)
            values = values[np.isfinite(values)]
            rows.append(here.assign(panel="strip"))
        single = values.size == 1 and (members is not None or _realizations(here).max() < 2)
        offsets = np.linspace(-0.12, 0.12, values.size) if values.size > 1 else np.zeros(1)
        if values.size:
            ax.plot(
                i + offsets[: values.size],
                values,
                "o",
                color=colour,
                ms=4,
                mfc="none" if single else colour,
                mew=1.2,
            )
            ax.hlines(np.median(values), i - 0.25, i + 0.25, color=colour, lw=1)
        count = values.size if members is not None else int(_realizations(here).max(initial=0))
        text = f"{METHOD_LABEL.get(method, method)}\n{count} member{'s' * (count != 1)}"
        labels.append(text + (f", {unstable} unstable" if unstable else ""))
    ax.set_xticks(range(len(methods)), labels)
    ax.set_xlim(-0.6, len(methods) - 0.4)
    ax.set_title(f"{case}: one spacing (l0 = {l0:g} mm), its members", fontsize=8)
    return pd.concat(rows, ignore_index=True) if rows else sub.iloc[:0]


def convergence_figure(
    ensemble: pd.DataFrame, stem, members: pd.DataFrame | None = None
) -> list[tuple[str, str, str]]:
    """Ensemble medians of the load statistics against spacing, every method, with the
    ensemble spread (robust standard deviation of the members) as error bars.

    A statistic with a finite median at one spacing only has no panel against the spacing: it
    gets a strip of its member values per method instead (``members``: the member table,
    reports/data/members.csv; without it, the medians). A point from a single member is drawn
    hollow ('one realization'). Returns the panels drawn, ``(case, statistic, kind)`` with
    ``kind`` ``spacing`` or ``strip``.
    """
    panels = _convergence_panels(ensemble)
    ncols = 3
    nrows = max(1, int(math.ceil(len(panels) / ncols)))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.0 * ncols, 2.9 * nrows), squeeze=False)
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    drawn = []
    for ax, (case, statistic, kind) in zip(axes.flat, panels, strict=False):
        sub = ensemble[(ensemble["case"] == case) & (ensemble["statistic"] == statistic)]
        if kind == "spacing":
            drawn.append(_spacing_panel(ax, case, statistic, sub).assign(statistic=statistic))
        else:
            drawn.append(_strip_panel(ax, case, statistic, sub, members))
        ax.set_ylabel(CONVERGENCE_PANELS[statistic], fontsize=7)
        ax.tick_params(labelsize=7)
    _suptitle(
        fig,
        "Ensemble medians against spacing (error bars: ensemble spread, the RMS deviation of "
        "the members from their median; unstable members left out). Hollow markers: one "
        "realization (a single member, no spread: an impact statistic of one member may differ "
        "from another realization by more than between spacings). A case run at one spacing "
        "shows its members per method (line: their median).",
    )
    fig.tight_layout()
    used = ensemble[ensemble["case"].isin({case for case, _, _ in panels})]
    strips = any(kind == "strip" for _, _, kind in panels)
    _convergence_legend(fig, axes.flat[: len(panels)], _methods_in(used), strips)
    save(fig, stem, pd.concat(drawn, ignore_index=True) if drawn else ensemble.iloc[:0])
    return panels


_SHORT_DEFINITION = (
    (re.compile(r"Richardson estimate \(order p = ([^)]*)\)"), "vs Richardson, p = {}"),
    (re.compile(r"finest spacing \(l0 = ([^)]*)\)"), "self-conv. vs {}"),
)


def _short_definition(definition: str) -> str:
    """The reference of an error definition in a few words (a legend entry)."""
    for pattern, text in _SHORT_DEFINITION:
        match = pattern.search(definition)
        if match:
            return text.format(match.group(1))
    return definition


def work_precision_figure(points: pd.DataFrame, stem) -> list[tuple[str, str]]:
    """Error against run time: one panel per case, one point per (method, spacing).

    A case without a positive finite error (one spacing, whose self-convergence difference
    is 0; or every run unstable) has no panel: it is named with the reason in a note under
    the figure, in the ``left_out`` column of the figure's CSV, and returned as the list of
    ``(case, reason)`` (:func:`metrics.work_precision_left_out`). A point from a single
    member is hollow ('one realization').
    """
    left_out = metrics.work_precision_left_out(points)
    skipped = {case for case, _ in left_out}
    cases = [case for case in dict.fromkeys(points["case"]) if case not in skipped]
    ncols = min(3, max(1, len(cases)))
    nrows = max(1, int(math.ceil(len(cases) / ncols)))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.3 * nrows), squeeze=False)
    for ax in axes.flat[len(cases) :]:
        ax.axis("off")
    for ax, case in zip(axes.flat, cases, strict=False):
        sub = points[points["case"] == case]
        definitions = list(dict.fromkeys(sub["error_definition"].astype(str)))
        xs, ys = [], []
        for method in _methods_in(sub):
            group = sub[sub["method"] == method].sort_values("wall_time_s")
            ok = (np.isfinite(group["error"]) & (group["error"] > 0)).to_numpy()
            group = group[ok]
            if not len(group):
                continue
            error = group["error"].to_numpy(float)
            bar = group["error_bar"].to_numpy(float)
            label = METHOD_LABEL.get(method, method)
            if len(definitions) > 1:
                label += f" ({_short_definition(str(group['error_definition'].iloc[0]))})"
            _points(
                ax,
                group["wall_time_s"],
                error,
                np.where(np.isfinite(bar), np.minimum(bar, 0.9 * error), 0.0),
                METHOD_COLOUR.get(method, "0.3"),
                label,
                _realizations(group) < 2,
            )
            for _, r in group.iterrows():
                ax.annotate(
                    f"{r['l0_mm']:g}",
                    (r["wall_time_s"], r["error"]),
                    xytext=(3, 3),
                    textcoords="offset points",
                    fontsize=6,
                )
            xs.extend(group["wall_time_s"].to_numpy(float))
            ys.extend(error)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.margins(0.12)  # room for the spacing labels beside the points
        _readable_log_axis(ax, "x", xs)
        _readable_log_axis(ax, "y", ys)
        title = definitions[0] if len(definitions) == 1 else "error: reference per method"
        ax.set_title(f"{case}\n" + "\n".join(textwrap.wrap(title, 72)), fontsize=7)
        ax.set_xlabel("wall time (s, benchmark TSV)", fontsize=7)
        ax.set_ylabel("error (see title)", fontsize=7)
        ax.tick_params(labelsize=6)
        _one_realization_legend(ax)
    if not cases:
        axes.flat[0].text(
            0.5, 0.5, "no case with a positive error", ha="center", va="center", fontsize=8
        )
    _suptitle(
        fig,
        "Error of the ensemble median against run time (labels: l0 in mm; error bars: ensemble "
        "spread, clipped to the log axis; a self-convergence difference is 0 at the finest "
        "spacing, its reference, which is not drawn; hollow: one realization, a single member)",
    )
    fig.tight_layout()
    if left_out:
        note = "Left out, without a positive finite error: " + "; ".join(
            f"{case}: {reason}" for case, reason in left_out
        )
        width = int(fig.get_figwidth() * 16)
        fig.text(0.5, 0.0, "\n".join(textwrap.wrap(note, width)), ha="center", va="top", fontsize=7)
    reasons = dict(left_out)
    save(fig, stem, points.assign(left_out=points["case"].map(reasons).fillna("")))
    return left_out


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


#: the impacts the SPHERIC 10 benchmark measured (its first four), drawn by rolling_impacts
ROLLING_IMPACTS = (1, 2, 3, 4)
#: markers of the rolling tank's member points per spacing (two spacings or more), coarse first
_SPACING_MARKERS = ("s", "^", "D", "v", "P")
#: fonts of the rolling-tank figure, readable at A4 width
_ROLLING_FONTS = {
    "font.size": 8,
    "axes.titlesize": 8.5,
    "axes.labelsize": 8,
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
    "legend.fontsize": 7,
}


def rolling_impacts(
    run_files,
    impacts_table: pd.DataFrame,
    probe,
    stem,
    title,
    members: pd.DataFrame | None = None,
    measured: pd.DataFrame | None = None,
) -> None:
    """The rolling tank (SPHERIC test 10) against the benchmark's measurements.

    (a) The probe's 20 kHz sensor record (:func:`solver.analysis.impacts.sensor_record`) of
    member 0 at the finest spacing of ``run_files``, per method, with its first four impacts
    marked (:func:`metrics.impact_rule`), over the measured S1 record of the benchmark's
    reference repetition (:func:`experiments.spheric10_reference_record`, a 5 ms min/max
    envelope) and its impacts (same threshold). Impacts are numbered in time order, so a
    simulated impact k more than an eighth of the roll period from the measured impact k is
    another wave: a note under the figure names it.
    (b) The peaks of the first four impacts: per impact a box of the measured repetitions
    (``measured``, default :func:`experiments.spheric10_measured_peaks`, 102 repetitions;
    box: quartiles, line: median, whiskers: 5 and 95 %, points beyond), beside it the members
    of each method as jittered points, one colour per method; with two spacings or more one
    marker per spacing, the spacings side by side. A line at the members' median where there
    are two or more; hollow points: one realization.
    (c) The impulse of each impact, simulated only (the benchmark publishes no impulse): with
    two spacings or more the ensemble mean against the spacing (``impacts_table``,
    :func:`solver.analysis.impacts.impact_ensemble_table`; error bars: standard deviation over
    the members, hollow: one realization), else the members per impact and method as in (b).

    ``members``: the study's member table (``reports/data/members.csv``): (b) and (c) draw its
    completed members of the case(s) of ``impacts_table`` (:func:`impacts.member_impacts`).
    None: the impacts of the completed runs of ``run_files`` (each its own member).
    ``stem.csv`` holds what is drawn, column ``panel``: ``a_record`` (simulated sensor
    records), ``a_measured_record``, ``a_impacts`` (impact peaks marked in (a), simulated and
    measured), ``b_measured`` (the measured repetitions), ``b_simulated`` and ``c_simulated``
    (member values with their x position), ``c_spacing`` (the ensemble table drawn against
    the spacing) and ``b_comparison`` (:func:`impacts.measured_comparison`).
    """
    from solver.analysis import impacts

    runs = [_open(f) for f in run_files]
    measured = experiments.spheric10_measured_peaks() if measured is None else measured
    simulated = _rolling_members(runs, probe, impacts_table, members)
    simulated = simulated[simulated["impact"].isin(ROLLING_IMPACTS)]
    methods = _methods_in(simulated) if len(simulated) else []
    spacings = sorted(
        {float(v) for v in simulated.loc[np.isfinite(simulated["peak_pa"]), "l0_mm"]},
        reverse=True,
    )
    reference = _measured_reference_impacts(runs)
    notes = _impact_number_notes(simulated, reference, runs)
    handles = _rolling_legend(simulated, methods, spacings)
    # the legend and the notes get rows of their own (in inches: about 0.17 per legend row,
    # 0.13 per line of notes), under the panels, so that nothing overlaps at any note length
    legend_h = 0.17 * math.ceil(len(handles) / 2) + 0.08
    notes_h = 0.13 * sum(note.count("\n") + 1 for note in notes) + 0.08 if notes else 0.0
    heights = [2.9, 3.7, legend_h] + ([notes_h] if notes else [])
    with plt.rc_context(_ROLLING_FONTS):
        fig = plt.figure(figsize=(7.5, sum(heights) + 0.6), layout="constrained")
        grid = fig.add_gridspec(len(heights), 2, height_ratios=heights, width_ratios=[1.45, 1.0])
        ax = fig.add_subplot(grid[0, :])
        ax_peak = fig.add_subplot(grid[1, 0])
        ax_impulse = fig.add_subplot(grid[1, 1])
        rows = _rolling_record_panel(ax, runs, probe, reference)
        rows.append(_measured_boxes(ax_peak, measured))
        rows.append(
            _member_strip(ax_peak, simulated, "peak_pa", methods, spacings, 1e-3).assign(
                panel="b_simulated"
            )
        )
        ax_peak.set_title("(b) impact peaks: measured and simulated")
        ax_peak.set_ylabel(f"impact peak at {probe}, 20 kHz sensor (kPa)")
        _impact_axis(ax_peak)
        if len(spacings) >= 2:
            rows.append(_impulse_against_spacing(ax_impulse, impacts_table, simulated, methods))
        else:
            rows.append(
                _member_strip(ax_impulse, simulated, "impulse_pa_s", methods, spacings, 1.0).assign(
                    panel="c_simulated"
                )
            )
            _impact_axis(ax_impulse)
            where = f" (l0 = {spacings[0]:g} mm)" if spacings else ""
            ax_impulse.set_title(f"(c) impact impulse, members{where}")
        ax_impulse.set_ylabel(
            f"impact impulse at {probe} (Pa s)\nsimulated only: no measured impulse exists"
        )
        ax_legend = fig.add_subplot(grid[2, :])
        ax_legend.axis("off")
        ax_legend.legend(handles=handles, loc="center", ncol=2, frameon=False)
        if notes:
            ax_notes = fig.add_subplot(grid[3, :])
            ax_notes.axis("off")
            ax_notes.text(0.0, 1.0, "\n".join(notes), va="top", fontsize=7, in_layout=False)
        fig.suptitle(title, fontsize=9)
        if len(simulated):
            comparison = impacts.measured_comparison(simulated, measured)
            rows.append(comparison.assign(panel="b_comparison"))
        save(fig, stem, pd.concat([r for r in rows if len(r)], ignore_index=True))


def _rolling_members(runs, probe, impacts_table, members) -> pd.DataFrame:
    """The members' impacts (:func:`solver.analysis.impacts.member_impacts` columns): from the
    member table where given (its completed members of the cases of ``impacts_table``, or of
    every case without one), else from the completed runs themselves."""
    from solver.analysis import impacts

    if members is not None:
        table = impacts.member_impacts(members)
        if impacts_table is not None and "case" in impacts_table and len(impacts_table):
            table = table[table["case"].isin(set(impacts_table["case"]))]
        return table.reset_index(drop=True)
    names = {"peak_pressure": "peak_pa", "peak_time": "time_s", "impulse": "impulse_pa_s"}
    tables = []
    for ds in runs:
        if ds.attrs.get("status") != "completed":
            continue
        found = impacts.find_impacts(*metrics._probe_series(ds, probe), **metrics.impact_rule(ds))
        tables.append(
            found.rename(columns=names).assign(
                case=_scene(ds)["name"],
                method=ds.attrs["method"],
                l0_mm=round(float(ds.attrs["l0"]) * 1000.0, 6),
                member=_member(ds),
            )
        )
    if not tables:
        return pd.DataFrame(columns=impacts.MEMBER_IMPACT_COLUMNS)
    return pd.concat(tables, ignore_index=True)[impacts.MEMBER_IMPACT_COLUMNS]


def _measured_reference_impacts(runs) -> pd.DataFrame:
    """The impacts (:func:`solver.analysis.impacts.find_impacts`) of the benchmark's measured
    reference record at the threshold and merge gap of the first run's impact rule
    (:func:`metrics.impact_rule`; the default rule without a run)."""
    from solver.analysis import impacts

    time, pressure = experiments.spheric10_reference_record()
    rule = {}
    if runs:
        own = metrics.impact_rule(runs[0])
        rule = {key: own[key] for key in ("threshold", "merge_gap") if key in own}
    return impacts.find_impacts(time, pressure, **rule)


def _impact_number_notes(simulated, reference, runs) -> list[str]:
    """A note per method with a member whose impact k peaks more than a quarter of the roll
    period from the measured reference impact k: impacts are numbered in time order, and an
    impact's peak may lie anywhere in its wet spell (up to about 0.4 s after its start), so
    such a one is another wave (a wetting the experiment does not count as an impact)."""
    import textwrap

    if not len(simulated) or not len(reference):
        return []
    period = float(_scene(runs[0])["motion"].get("period", 1.6365)) if runs else 1.6365
    measured_times = reference.set_index("impact")["peak_time"]
    several = simulated["l0_mm"].nunique() > 1
    notes = []
    for method in _methods_in(simulated):
        own = simulated[simulated["method"] == method]
        far = []
        for k in ROLLING_IMPACTS:
            ref = float(measured_times.get(k, np.nan))
            rows = own[(own["impact"] == k) & np.isfinite(own["time_s"].to_numpy(float))]
            rows = rows[np.abs(rows["time_s"].to_numpy(float) - ref) > period / 4.0]
            if len(rows) and np.isfinite(ref):
                when = ", ".join(
                    f"{r.time_s:.2f} s (member {r.member}"
                    + (f", l0 = {r.l0_mm:g} mm)" if several else ")")
                    for r in rows.itertuples()
                )
                far.append(f"impact {k} at {when}, measured at {ref:.2f} s")
        if far:
            text = (
                f"{METHOD_LABEL.get(method, method)}: "
                + "; ".join(far)
                + ". Impacts are numbered in time order: (b) and (c) set another wave beside "
                "that measured impact."
            )
            notes.append(textwrap.fill(text, 120))
    return notes


def _rolling_record_panel(ax, runs, probe, reference) -> list[pd.DataFrame]:
    """Panel (a) of :func:`rolling_impacts`; returns the data drawn."""
    from solver.analysis import impacts

    record_t, record_p = experiments.spheric10_reference_record()
    ax.plot(record_t, record_p, lw=0.5, color="0.6", label="measured, reference repetition")
    ax.plot(reference["peak_time"], reference["peak_pressure"], "v", color="0.4", ms=5)
    columns = {"peak_time": "time_s", "peak_pressure": "pressure_pa"}
    rows = [
        pd.DataFrame({"panel": "a_measured_record", "time_s": record_t, "pressure_pa": record_p}),
        reference.rename(columns=columns)[["impact", "time_s", "pressure_pa"]].assign(
            panel="a_impacts", series="measured reference repetition"
        ),
    ]
    end = 0.0
    groups = _by_method(runs)
    for method in _methods_in(pd.DataFrame({"method": list(groups)})):
        first = min(groups[method], key=lambda ds: (float(ds.attrs["l0"]), _member(ds)))
        colour = METHOD_COLOUR.get(method, "0.3")
        t, p = metrics._probe_series(first, probe)
        ts, ps = impacts.sensor_record(t, p)
        end = max(end, float(ts[-1]))
        l0 = float(first.attrs["l0"]) * 1000.0
        ax.plot(ts, ps, lw=0.6, color=colour, label=f"{_label(first)}, l0 = {l0:g} mm, member 0")
        found = impacts.find_impacts(t, p, **metrics.impact_rule(first))
        ax.plot(found["peak_time"], found["peak_pressure"], "v", color=colour, ms=5, mec="k")
        rows.append(
            pd.DataFrame(
                {
                    "panel": "a_record",
                    "series": method,
                    "l0_mm": l0,
                    "time_s": ts,
                    "pressure_pa": ps,
                }
            )
        )
        rows.append(
            found.rename(columns=columns)[["impact", "time_s", "pressure_pa"]].assign(
                panel="a_impacts", series=method, l0_mm=l0
            )
        )
    ax.set_xlim(0.0, end if end > 0.0 else float(record_t[-1]))
    ax.set(xlabel="time (s)", ylabel=f"pressure at {probe} (Pa)")
    ax.set_title(
        "(a) S1 sensor record (20 kHz), the first four impacts marked (triangles; grey: measured)"
    )
    ax.legend(loc="upper left", fontsize=7)
    return rows


def _measured_boxes(ax, measured: pd.DataFrame) -> pd.DataFrame:
    """The measured repetitions of each impact as a box left of the impact's tick (kPa)."""
    data = [
        measured.loc[measured["impact"] == k, "peak_pa"].to_numpy(float) for k in ROLLING_IMPACTS
    ]
    drawn = [k for k, values in zip(ROLLING_IMPACTS, data, strict=True) if values.size]
    boxes = ax.boxplot(
        [values * 1e-3 for values in data if values.size],
        positions=[k - 0.22 for k in drawn],
        widths=0.26,
        whis=(5, 95),
        patch_artist=True,
        manage_ticks=False,
        medianprops={"color": "k", "lw": 1.2},
        flierprops={"marker": ".", "ms": 3, "mfc": "0.4", "mec": "0.4"},
    )
    for box in boxes["boxes"]:
        box.set(facecolor="0.85", edgecolor="0.3", gid="measured_box")
    return measured.assign(panel="b_measured")


def _member_strip(ax, simulated, column, methods, spacings, scale) -> pd.DataFrame:
    """The members' ``column`` (times ``scale``) per impact right of the impact's tick: one
    slot per (method, spacing), jittered points, a line at the median of two or more, hollow
    points for one realization. Returns the rows drawn with their x position."""
    slots = [(method, l0) for method in methods for l0 in spacings]
    if not slots:
        return simulated.iloc[:0]
    step = 0.55 / len(slots)
    jitter = np.random.default_rng(0)
    drawn = []
    for k in ROLLING_IMPACTS:
        for j, (method, l0) in enumerate(slots):
            own = simulated[
                (simulated["method"] == method)
                & (simulated["l0_mm"].astype(float) == l0)
                & (simulated["impact"] == k)
            ]
            own = own[np.isfinite(own[column].to_numpy(float))]
            if not len(own):
                continue
            values = own[column].to_numpy(float) * scale
            centre = k + 0.02 + (j + 0.5) * step
            x = centre + (jitter.uniform(-0.3, 0.3, values.size) * step if values.size > 1 else 0.0)
            colour = METHOD_COLOUR.get(method, "0.3")
            marker = _SPACING_MARKERS[spacings.index(l0) % len(_SPACING_MARKERS)]
            ax.plot(
                x,
                values,
                ls="",
                marker=marker if len(spacings) > 1 else "o",
                ms=4,
                color=colour,
                mfc="none" if values.size == 1 else colour,
                mew=1.0,
                alpha=0.85,
            )
            if values.size > 1:
                ax.hlines(np.median(values), centre - 0.4 * step, centre + 0.4 * step, color=colour)
            drawn.append(own.assign(x=np.broadcast_to(x, values.shape)))
    return pd.concat(drawn, ignore_index=True) if drawn else simulated.iloc[:0]


def _impact_axis(ax) -> None:
    """x axis of the impacts: a tick per impact, the boxes left of it, the members right."""
    ax.set_xticks(ROLLING_IMPACTS, [str(k) for k in ROLLING_IMPACTS])
    ax.set_xlabel("impact (in time order)")
    ax.set_xlim(ROLLING_IMPACTS[0] - 0.45, ROLLING_IMPACTS[-1] + 0.65)
    ax.grid(axis="y", lw=0.3, alpha=0.5)


def _impulse_against_spacing(ax, impacts_table, simulated, methods) -> pd.DataFrame:
    """Panel (c) with two spacings or more: the ensemble mean impulse of each impact against
    the spacing, error bars the standard deviation over the members, hollow: one realization
    (``impacts_table``; the members' summary where it has no impulse rows)."""
    from solver.analysis import impacts

    table = impacts_table if impacts_table is not None else pd.DataFrame(columns=["statistic"])
    if not len(table) or not table["statistic"].str.endswith("_impulse").any():
        rows = [
            {
                "method": method,
                "l0_mm": float(l0),
                "statistic": f"impact{k}_impulse",
                **impacts.ensemble_summary(group["impulse_pa_s"]),
            }
            for (method, l0, k), group in simulated.groupby(["method", "l0_mm", "impact"])
        ]
        table = pd.DataFrame(rows)
    drawn = []
    for (method, number), group in _impact_groups(table, "impulse"):
        if number not in ROLLING_IMPACTS or method not in methods:
            continue
        x = group["l0_mm"].to_numpy(float)
        y = group["mean"].to_numpy(float)
        single = group["members"].to_numpy(float) < 2
        colour = METHOD_COLOUR.get(method, "0.3")
        marker = "osD^"[(number - 1) % 4]
        ax.errorbar(
            x,
            y,
            yerr=np.nan_to_num(group["std"].to_numpy(float)),
            fmt="-",
            color=colour,
            lw=0.8,
            capsize=2,
            alpha=1.0 - 0.15 * (number - 1),
        )
        ax.plot(x[~single], y[~single], marker, color=colour, ms=4, ls="")
        ax.plot(x[single], y[single], marker, color=colour, ms=4, ls="", mfc="none", mew=1.0)
        drawn.append(group.assign(panel="c_spacing"))
    spacings = sorted(float(v) for v in simulated["l0_mm"].unique())
    ax.set_xscale("log")
    ax.set_xticks(spacings, [f"{v:g}" for v in spacings])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("particle spacing l0 (mm)")
    ax.set_title("(c) impact impulse, ensemble mean (markers: impact 1 o, 2 s, 3 D, 4 ^)")
    return pd.concat(drawn, ignore_index=True) if drawn else table.iloc[:0]


def _rolling_legend(simulated, methods, spacings) -> list:
    """Legend of panels (b) and (c): the measured box, each method with its members, the
    spacing markers (two spacings or more) and the hollow one-realization marker."""
    lines = matplotlib.lines.Line2D
    handles = [
        matplotlib.patches.Patch(
            facecolor="0.85",
            edgecolor="0.3",
            label="measured: 102 repetitions (box: quartiles and median, whiskers: 5-95 %)",
        )
    ]
    single = False
    for method in methods:
        own = simulated[simulated["method"] == method]
        counts = own.groupby("l0_mm")["member"].nunique()
        count = int(counts.max()) if len(counts) else 0
        single |= bool((counts == 1).any())
        text = "one realization" if count == 1 else f"{count} members (line: median)"
        handles.append(
            lines(
                [],
                [],
                ls="",
                marker="o",
                ms=4,
                color=METHOD_COLOUR.get(method, "0.3"),
                label=f"{METHOD_LABEL.get(method, method)}: {text}",
            )
        )
    if len(spacings) > 1:
        for i, l0 in enumerate(spacings):
            marker = _SPACING_MARKERS[i % len(_SPACING_MARKERS)]
            handles.append(
                lines([], [], ls="", marker=marker, ms=4, color="0.3", label=f"l0 = {l0:g} mm")
            )
    if single:
        handles.append(
            lines([], [], ls="", marker="o", ms=4, mfc="none", color="0.3", label=ONE_REALIZATION)
        )
    return handles


def _impact_groups(table: pd.DataFrame, quantity: str):
    """((method, impact number), rows sorted by spacing) of one impact quantity."""
    from solver.analysis.impacts import IMPACT_STATISTIC

    parts = table["statistic"].str.extract(IMPACT_STATISTIC.pattern)
    sub = table.assign(number=parts[0], quantity=parts[1])
    sub = sub[sub["quantity"] == quantity].astype({"number": int})
    for key, group in sub.groupby(["method", "number"]):
        yield key, group.sort_values("l0_mm")


#: line colours of the fitted families in the exceedance figure
FAMILY_COLOUR = {
    "weibull3": "tab:orange",
    "gpd": "tab:purple",
    "lognormal": "tab:cyan",
    "gev": "tab:brown",
    "gumbel": "tab:olive",
    "normal": "tab:gray",
}


def impact_exceedance(fits, curves, empirical, stem, case, settings) -> None:
    """The exceedance figure of the irregular-sea case (:mod:`study.loads`): per method (its
    finest spacing) the pooled impact peaks against their empirical exceedance probability per
    impact (Weibull plotting positions), each fitted family's curve with its pointwise bootstrap
    band, and the return levels of ``settings['return_periods_h']`` (vertical lines at the
    exceedance probability per impact 1 / (rate D))."""
    methods = [m for m in METHODS if m in set(empirical.get("method", []))]
    fig, axes = plt.subplots(
        1, max(len(methods), 1), figsize=(4.2 * max(len(methods), 1), 2.8), squeeze=False
    )
    axes = axes[0]
    data = []
    if not methods:
        axes[0].text(0.5, 0.5, "no irregular case with 20 impacts or more", ha="center")
        axes[0].set_axis_off()
    for ax, method in zip(axes, methods, strict=False):
        finest = float(empirical.loc[empirical["method"] == method, "l0_mm"].min())
        points = empirical[(empirical["method"] == method) & (empirical["l0_mm"] == finest)]
        lines = curves[(curves["method"] == method) & (curves["l0_mm"] == finest)]
        rows = fits[(fits["method"] == method) & (fits["l0_mm"] == finest)]
        ax.plot(
            points["exceedance_probability"],
            points["peak_pa"] * 1e-3,
            "o",
            ms=2.5,
            mfc="none",
            mec="k",
            mew=0.6,
            label=f"{len(points)} impacts",
        )
        for family, sub in lines.groupby("family", sort=False):
            colour = FAMILY_COLOUR.get(family, "k")
            p = rows.loc[rows["family"] == family, "ad_p_value"]
            label = f"{family} (AD p = {float(p.iloc[0]):.2f})" if len(p) else family
            ax.plot(sub["exceedance_probability"], sub["level_pa"] * 1e-3, color=colour, lw=1.0)
            ax.fill_between(
                sub["exceedance_probability"],
                sub["level_lo_pa"] * 1e-3,
                sub["level_hi_pa"] * 1e-3,
                color=colour,
                alpha=0.2,
                lw=0,
                label=label,
            )
        # the bands of a heavy tail run far above the data: the axis stops at twice the largest
        # of the peaks and the fitted levels
        top = max(
            float(points["peak_pa"].max()), float(lines["level_pa"].max()) if len(lines) else 0
        )
        ax.set_ylim(0.0, 2.0e-3 * top)
        rate = float(rows["impact_rate_per_s"].iloc[0]) if len(rows) else math.nan
        for hours in settings.get("return_periods_h", [1, 3]):
            if np.isfinite(rate) and rate > 0:
                ax.axvline(1.0 / (rate * hours * 3600.0), color="0.5", ls=":", lw=0.8)
                ax.text(
                    1.0 / (rate * hours * 3600.0),
                    0.98,
                    f" {hours:g} h",
                    transform=ax.get_xaxis_transform(),
                    va="top",
                    fontsize=7,
                    color="0.3",
                )
        ax.set_xscale("log")
        ax.invert_xaxis()
        ax.set_xlabel("exceedance probability per impact")
        ax.set_title(f"{METHOD_LABEL.get(method, method)}, l0 = {finest:g} mm", fontsize=9)
        ax.legend(fontsize=6, loc="upper left")
        ax.grid(alpha=0.3, which="both", lw=0.4)
        data.append(points.assign(series="empirical"))
        data.append(lines.assign(series="fit"))
    axes[0].set_ylabel("impact peak at P1 (kPa)")
    # the title is the report's caption (workflow/report/impact_exceedance.rst)
    fig.tight_layout()
    save(fig, stem, pd.concat(data, ignore_index=True) if data else pd.DataFrame())


def spheric10_qq(simulated, measured, stem) -> None:
    """Q-Q plot of the simulated SPHERIC 10 impact peaks against the 102 measured repetitions,
    per impact (a panel each): per method and spacing the sorted member peaks against the
    measured quantiles at the same plotting positions ``(i - 0.5) / n``, and the line of equal
    quantiles."""
    fig, axes = plt.subplots(1, 4, figsize=(13, 2.2), squeeze=False)
    axes = axes[0]
    data = []
    for ax, impact in zip(axes, ROLLING_IMPACTS, strict=False):
        reference = measured.loc[measured["impact"] == impact, "peak_pa"].to_numpy(float)
        sub = simulated[simulated["impact"] == impact]
        top = float(np.nanmax(reference)) if reference.size else 1.0
        for (method, l0), group in sub.groupby(["method", "l0_mm"], sort=False):
            values = np.sort(group["peak_pa"].to_numpy(float))
            values = values[np.isfinite(values)]
            if not values.size or not reference.size:
                continue
            positions = (np.arange(1, values.size + 1) - 0.5) / values.size
            quantiles = np.quantile(reference, positions)
            ax.plot(
                quantiles * 1e-3,
                values * 1e-3,
                "o-",
                ms=4,
                lw=0.6,
                color=METHOD_COLOUR.get(method, "k"),
                label=f"{METHOD_LABEL.get(method, method)}, {l0:g} mm ({values.size})",
            )
            top = max(top, float(values.max()))
            data.append(
                pd.DataFrame(
                    {
                        "impact": impact,
                        "method": method,
                        "l0_mm": l0,
                        "position": positions,
                        "measured_quantile_pa": quantiles,
                        "simulated_pa": values,
                    }
                )
            )
        ax.plot([0, top * 1.05e-3], [0, top * 1.05e-3], color="0.5", lw=0.8, ls="--")
        ax.set_title(f"impact {impact}", fontsize=9)
        ax.set_xlabel("measured quantile (kPa)")
        ax.grid(alpha=0.3, lw=0.4)
    axes[0].set_ylabel("simulated member peak (kPa)")
    handles = {}
    for ax in axes:  # one legend for the panels, below them (a panel's own hid its points)
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if handles:
        fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=len(handles),
                   fontsize=7, bbox_to_anchor=(0.5, -0.08))  # fmt: skip
    # the title is the report's caption (workflow/report/spheric10_qq.rst)
    fig.tight_layout()
    save(fig, stem, pd.concat(data, ignore_index=True) if data else pd.DataFrame())
