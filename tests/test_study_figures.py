"""The convergence and work-precision figures of the study on small synthetic tables: what a
case run at one spacing becomes (a strip of its members; no empty work-precision panel, the
case named with its reason), hollow markers for one realization, readable log axes, and the
error definitions of :func:`study.work_precision_table`."""

import itertools

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import study
from solver.analysis import statistics
from study import plots

H = [14.0, 12.0, 10.0]


def _member_rows(case, method, l0, statistic, values, completed=True):
    return [
        {
            "case": case,
            "method": method,
            "l0_mm": l0,
            "fingerprint": "f",
            "member": k,
            "completed": completed,
            "statistic": statistic,
            "value": v,
        }
        for k, v in enumerate(values)
    ]


def _study():
    """Summaries and the member table of a small study built as the collect step builds them.

    * ``slosh`` (sloshing, impulse_mean) at 14, 12, 10 mm: original f = 1 + h^2 / 100 (two
      members at 14 mm; Richardson order 2, estimate 1), stabilised non-monotone (no order).
    * ``dam`` (dam break, surge_front_rms, an error against measurement) at 10, 7, 5 mm,
      one member each; also its first-impact impulse, one member (a chaotic statistic).
    * ``measured`` (sloshing) at 6 mm only; ``roll`` (rolling, impact1_impulse) at 10 mm only,
      two members.
    """
    rows, summaries = [], []

    def run(case, kind, method, l0, statistic, values, wall, completed=True):
        rows.extend(_member_rows(case, method, l0, statistic, values, completed))
        for k in range(len(values)):
            summaries.append(
                {
                    "ensemble": case,
                    "kind": kind,
                    "method": method,
                    "l0_mm": l0,
                    "member": k,
                    "job_wall_s": wall,
                }
            )

    for h in H:
        wall = 3000.0 / h**2
        smooth = [2.95, 2.97] if h == 14.0 else [1 + h**2 / 100]
        run("slosh", "sloshing", "original", h, "impulse_mean", smooth, wall)
        bumpy = {14.0: 1.0, 12.0: 1.5, 10.0: 1.2}[h]
        run("slosh", "sloshing", "stabilised", h, "impulse_mean", [bumpy], 1.2 * wall)
    for h, impulse in zip([10.0, 7.0, 5.0], [365.0, 1016.0, 1018.0], strict=True):
        run("dam", "dambreak", "stabilised", h, "surge_front_rms", [0.02 * h / 10], 50 / h)
        rows.extend(_member_rows("dam", "stabilised", h, "impact_impulse", [impulse]))
    run("measured", "sloshing", "original", 6.0, "impulse_mean", [3.0], 900.0)
    run("roll", "rolling", "original", 10.0, "impact1_impulse", [40.0, 44.0], 600.0)
    run("roll", "rolling", "stabilised", 10.0, "impact1_impulse", [30.0], 700.0)
    rows.extend(_member_rows("roll", "stabilised", 10.0, "impact1_impulse", [np.nan], False))
    rows[-1]["member"] = 1
    summaries.append({**summaries[-1], "member": 1})
    return summaries, pd.DataFrame(rows)


@pytest.fixture(scope="module")
def tables():
    summaries, members = _study()
    ensemble = statistics.ensemble_table(members)
    convergence = study.convergence_table(ensemble)
    points = study.work_precision_table(summaries, ensemble, convergence)
    return members, ensemble, convergence, points


@pytest.fixture
def figures(monkeypatch):
    """The figures drawn, kept open (``plots.save`` closes them)."""
    kept = []
    monkeypatch.setattr(plots, "save", lambda fig, stem, data: kept.append((fig, data)))
    yield kept
    for fig, _ in kept:
        plt.close(fig)


def test_work_precision_error_definitions(tables):
    _, _, convergence, points = tables
    verdict = convergence.set_index(["case", "method", "statistic"])["verdict"]
    assert verdict["slosh", "original", "impulse_mean"].startswith("order 2")
    slosh = points[points["case"] == "slosh"].set_index(["method", "l0_mm"])
    richardson = slosh.loc[("original", 10.0)]
    assert "Richardson estimate (order p = 2)" in richardson["error_definition"]
    assert richardson["reference"] == pytest.approx(1.0, rel=1e-6)
    assert richardson["error"] == pytest.approx(1.0, rel=1e-6)  # f = 2 at 10 mm
    assert slosh.loc[("original", 14.0), "members"] == 2
    own = slosh.loc[("stabilised", 12.0)]
    assert own["error_definition"] == (
        "impulse_mean: relative self-convergence difference vs the finest spacing (l0 = 10 mm)"
    )
    assert own["reference"] == pytest.approx(1.2)
    assert own["error"] == pytest.approx(0.25)
    assert slosh.loc[("stabilised", 10.0), "error"] == 0.0
    dam = points[points["case"] == "dam"]
    assert (dam["reference"] == 0.0).all() and (dam["completed"] == 1).all()
    assert dam["error_definition"].str.contains("vs Martin & Moyce").all()
    # the columns read by the figure and the report stay
    for column in ["case", "method", "l0_mm", "wall_time_s", "error", "error_bar"]:
        assert column in points
    left = points.drop_duplicates("case").set_index("case")["left_out"]
    assert left["slosh"] == "" and left["dam"] == ""
    assert left["measured"].startswith("one spacing (l0 = 6 mm)")
    assert left["roll"].startswith("one spacing (l0 = 10 mm)")


def _texts(fig):
    return [t.get_text() for ax in fig.axes for t in ax.texts] + [ax.get_title() for ax in fig.axes]


def _hollow(ax):
    return [
        line
        for line in ax.lines
        if str(line.get_markerfacecolor()) == "none" and len(line.get_xdata())
    ]


def _overlapping_labels(fig, ax):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for axis in (ax.xaxis, ax.yaxis):
        labels = [
            t
            for t in axis.get_ticklabels(minor=False) + axis.get_ticklabels(minor=True)
            if t.get_visible() and t.get_text()
        ]
        boxes = [t.get_window_extent(renderer) for t in labels]
        for a, b in itertools.combinations(boxes, 2):
            if a.overlaps(b):
                return True
    return False


def test_work_precision_figure_leaves_out_cases_without_an_error(tables, figures, tmp_path):
    _, _, _, points = tables
    left_out = plots.work_precision_figure(points, tmp_path / "wp")
    assert [case for case, _ in left_out] == ["measured", "roll"]
    assert all(reason.startswith("one spacing") for _, reason in left_out)
    fig, data = figures[-1]
    assert not any("no positive error" in text for text in _texts(fig))
    drawn = [ax for ax in fig.axes if ax.axison]
    assert [ax.get_title().split("\n")[0] for ax in drawn] == ["slosh", "dam"]
    assert set(data.loc[data["case"] == "roll", "left_out"]) == {dict(left_out)["roll"]}
    assert set(data.loc[data["case"] == "slosh", "left_out"]) == {""}
    note = " ".join(" ".join(t.get_text() for t in fig.texts).split())
    assert "measured: one spacing" in note and "roll: one spacing" in note
    slosh, dam = drawn
    # one member per point of the dam break: all hollow, and said in the legend
    assert len(np.concatenate([line.get_xdata() for line in _hollow(dam)])) == 3
    assert "hollow: one realization" in [t.get_text() for t in dam.get_legend().get_texts()]
    # the sloshing case: a Richardson and a self-convergence reference, named per method
    legend = [t.get_text() for t in slosh.get_legend().get_texts()]
    assert any("Richardson, p = 2" in text for text in legend)
    assert any("self-conv. vs 10 mm" in text for text in legend)
    for ax in drawn:
        assert ax.get_xscale() == ax.get_yscale() == "log"
        assert not _overlapping_labels(fig, ax)


def test_convergence_figure_strips_cases_run_at_one_spacing(tables, figures, tmp_path):
    members, ensemble, _, _ = tables
    panels = plots.convergence_figure(ensemble, tmp_path / "conv", members)
    kinds = {(case, statistic): kind for case, statistic, kind in panels}
    assert kinds["slosh", "impulse_mean"] == "spacing"
    assert kinds["dam", "impact_impulse"] == "spacing"
    assert kinds["roll", "impact1_impulse"] == "strip"
    assert kinds["measured", "impulse_mean"] == "strip"
    fig, data = figures[-1]
    axes = dict(zip(panels, fig.axes, strict=False))
    roll = axes["roll", "impact1_impulse", "strip"]
    assert roll.get_xscale() == "linear"
    labels = [t.get_text() for t in roll.get_xticklabels()]
    assert labels[0].startswith(plots.METHOD_LABEL["original"]) and "2 members" in labels[0]
    assert "1 member, 1 unstable" in labels[1]
    # the two members of the original method as they are, the single one hollow
    values = sorted(np.concatenate([line.get_ydata() for line in roll.lines]).tolist())
    assert values == [30.0, 40.0, 44.0]
    assert [line.get_ydata().tolist() for line in _hollow(roll)] == [[30.0]]
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "hollow: one realization" in legend
    assert legend[:2] == [plots.METHOD_LABEL["original"], plots.METHOD_LABEL["stabilised"]]
    # against the spacing: ticks at the spacings; one member each, so hollow throughout
    dam = axes["dam", "impact_impulse", "spacing"]
    assert dam.get_xscale() == "log"
    assert [float(t) for t in dam.get_xticks()] == [5.0, 7.0, 10.0]
    assert sorted(np.concatenate([line.get_ydata() for line in _hollow(dam)])) == [
        365.0,
        1016.0,
        1018.0,
    ]
    slosh = axes["slosh", "impulse_mean", "spacing"]
    assert slosh.get_title() == "slosh (members: 2 at 14 mm; 1 at 12, 10 mm)"
    filled = [
        line for line in slosh.lines if line.get_marker() == "o" and line not in _hollow(slosh)
    ]
    assert 14.0 in np.concatenate([line.get_xdata() for line in filled])
    assert set(data["panel"]) == {"spacing", "strip"}


def test_convergence_figure_without_members_strips_the_medians(tables, figures, tmp_path):
    _, ensemble, _, _ = tables
    panels = plots.convergence_figure(ensemble, tmp_path / "conv")
    fig, _ = figures[-1]
    roll = dict(zip(panels, fig.axes, strict=False))["roll", "impact1_impulse", "strip"]
    assert roll.get_xscale() == "linear"
    assert sorted(np.concatenate([line.get_ydata() for line in roll.lines])) == [30.0, 42.0]


def test_left_out_reasons():
    points = pd.DataFrame(
        {
            "case": ["blown", "blown", "flat", "flat"],
            "method": "original",
            "l0_mm": [20.0, 10.0, 20.0, 10.0],
            "completed": [0, 0, 1, 1],
            "error": [np.nan, np.nan, 0.0, 0.0],
        }
    )
    assert study.metrics.work_precision_left_out(points) == [
        ("blown", "every member unstable: no statistic"),
        ("flat", "zero error at every spacing"),
    ]
