"""The rolling-tank figure (study.plots.rolling_impacts, SPHERIC test 10) on tiny synthetic
runs: its three panels, the boxes of the measured repetitions, the simulated members, the
impulse panel against the spacing only with two spacings or more, and the data it writes."""

import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from solver.scene import load_scene
from study import plots

#: the impacts of the synthetic S1 record (s, Pa): near the measured ones
IMPACTS = ((2.40, 3000.0), (4.05, 5000.0), (5.68, 4000.0), (7.30, 6000.0))


def _run_file(folder, method, l0=0.01):
    """A completed run of the SPHERIC 10 scene, S1 dry but for four impacts (a 5 ms peak on a
    0.3 s hump), written at 5 kHz (coarser than the sensor: the record is its own)."""
    scene = load_scene("spheric10_lateral_water")
    t = np.arange(0.0, 8.0, 2.0e-4)
    p = np.zeros_like(t)
    for centre, peak in IMPACTS:
        hump = (t > centre) & (t < centre + 0.3)
        p += np.where(hump, 1200.0 * np.sin(np.pi * (t - centre) / 0.3), 0.0)
        p += peak * np.exp(-0.5 * ((t - centre - 0.01) / 0.0025) ** 2)
    ds = xr.Dataset(
        {"pressure": (("time", "probe"), p[:, None]), "dt": ("time", np.full(t.size, 1e-3))},
        coords={"time": t, "probe": ["S1"]},
        attrs={
            "scene_json": json.dumps(scene),
            "status": "completed",
            "method": method,
            "l0": l0,
        },
    )
    path = folder / f"{method}_run.nc"
    ds.to_netcdf(path)
    return str(path)


def _members(spacings=(10.0,)):
    """A member table: original with 3 members, subflow with one (one realization), per
    spacing; impact 3 of subflow a wave early (t = 4.3 s)."""
    rows = []
    for l0 in spacings:
        for method, count in (("original", 3), ("subflow", 1)):
            for member in range(count):
                for k, (centre, peak) in enumerate(IMPACTS, start=1):
                    time = 4.3 if (method, k) == ("subflow", 3) else centre + 0.01
                    values = {
                        "pressure": peak * (1.0 + 0.1 * member) * 10.0 / l0,
                        "time": time,
                        "impulse": 100.0 * k + member,
                    }
                    for quantity, value in values.items():
                        rows.append(
                            ("spheric10", method, l0, "f", member, True, f"impact{k}_{quantity}")
                            + (value,)
                        )
    columns = ["case", "method", "l0_mm", "fingerprint", "member", "completed", "statistic"]
    return pd.DataFrame(rows, columns=columns + ["value"])


def _impacts_table(members):
    from solver.analysis import impacts

    return impacts.impact_ensemble_table(members.drop(columns=["fingerprint", "completed"]))


@pytest.fixture
def drawn(monkeypatch):
    """The figure and data that rolling_impacts hands to save (kept open, nothing written)."""
    captured = {}

    def fake_save(fig, stem, data):
        captured.update(fig=fig, stem=stem, data=data)

    monkeypatch.setattr(plots, "save", fake_save)
    yield captured
    if "fig" in captured:
        plots.plt.close(captured["fig"])


def _panels(fig):
    axes = {ax.get_title()[:3]: ax for ax in fig.axes if ax.get_title()}
    assert set(axes) == {"(a)", "(b)", "(c)"}, [ax.get_title() for ax in fig.axes]
    return axes


def _legend_texts(fig):
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]


def test_one_spacing_boxes_members_and_a_linear_impulse_strip(tmp_path, drawn):
    runs = [_run_file(tmp_path, m) for m in ("original", "subflow")]
    members = _members()
    plots.rolling_impacts(runs, _impacts_table(members), "S1", tmp_path / "f", "T", members)
    axes = _panels(drawn["fig"])
    boxes = [p for p in axes["(b)"].patches if p.get_gid() == "measured_box"]
    assert len(boxes) == 4
    assert axes["(c)"].get_xscale() == "linear"  # one spacing: no axis against the spacing
    assert "no measured impulse" in axes["(c)"].get_ylabel()
    texts = _legend_texts(drawn["fig"])
    assert any("102 repetitions" in t for t in texts)
    assert any("present" in t.lower() and "one realization" in t for t in texts)
    assert any("3 members" in t for t in texts)
    # the subflow impact 3 a wave early is named under the figure
    notes = " ".join(t.get_text() for ax in drawn["fig"].axes for t in ax.texts)
    assert "impact 3 at 4.30 s" in notes
    data = drawn["data"]
    assert (data["panel"] == "b_measured").sum() == 102 * 4
    assert (data["panel"] == "b_simulated").sum() == (3 + 1) * 4
    assert (data["panel"] == "c_simulated").sum() == (3 + 1) * 4
    assert set(data.loc[data["panel"] == "a_record", "series"]) == {"original", "subflow"}
    comparison = data[data["panel"] == "b_comparison"]
    assert len(comparison) == 2 * 4 and (comparison["repetitions"] == 102).all()


def test_two_spacings_impulse_against_the_spacing(tmp_path, drawn):
    runs = [_run_file(tmp_path, m) for m in ("original", "subflow")]
    members = _members((10.0, 5.0))
    plots.rolling_impacts(runs, _impacts_table(members), "S1", tmp_path / "f", "T", members)
    axes = _panels(drawn["fig"])
    assert axes["(c)"].get_xscale() == "log"
    assert len([p for p in axes["(b)"].patches if p.get_gid() == "measured_box"]) == 4
    texts = _legend_texts(drawn["fig"])
    assert "l0 = 10 mm" in texts and "l0 = 5 mm" in texts
    data = drawn["data"]
    assert (data["panel"] == "b_simulated").sum() == 2 * (3 + 1) * 4
    assert (data["panel"] == "c_spacing").sum() == 2 * 2 * 4


def test_without_a_member_table_the_runs_are_the_members_and_files_are_written(tmp_path):
    runs = [_run_file(tmp_path, "original")]
    stem = tmp_path / "out" / "spheric10_impacts"
    plots.rolling_impacts(runs, pd.DataFrame(), "S1", stem, "T")
    for suffix in (".png", ".pdf", ".csv"):
        assert (tmp_path / "out" / f"spheric10_impacts{suffix}").is_file()
    data = pd.read_csv(f"{stem}.csv", low_memory=False)
    simulated = data[data["panel"] == "b_simulated"].sort_values("impact")
    np.testing.assert_allclose(
        simulated["peak_pa"], [peak for _, peak in IMPACTS], rtol=0.25
    )  # the peak on the hump, as the 5 kHz record has it
    assert (data["panel"] == "b_measured").sum() == 408
