"""The study's impact tables and load statistics (study.loads, issue 37): the impact table of a
run on a synthetic record with known impacts, the declustering key, the exposure, the return
levels against closed forms, the exceedance curves, the members of an irregular case, and the
configuration check."""

import json
import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from scipy import stats

import study
from solver.analysis import loads as fits
from solver.analysis.statistics import scene_fingerprint
from solver.scene import load_scene
from study import loads

RHO_G_H = 998.0 * 9.81 * 0.06  # the threshold of the Hu tank's fill (588 Pa)
#: impacts of the synthetic record: (start, peak) per probe; the first inside the 5 s ramp
LEFT = ((3.0, 2000.0), (6.0, 3000.0), (7.5, 1500.0), (9.0, 4000.0))
RIGHT = ((6.7, 2500.0), (8.2, 5000.0))


def _pulse(t, start, peak, rise=0.01, length=0.06):
    """A linear rise over ``rise`` to ``peak``, then a linear fall to 0 at ``start + length``."""
    up = np.clip((t - start) / rise, 0.0, 1.0)
    down = np.clip((start + length - t) / (length - rise), 0.0, 1.0)
    return peak * np.minimum(up, down)


def _run(end=10.0, split=0.0):
    """A run-like dataset of the irregular scene at 1 kHz with the impacts :data:`LEFT` and
    :data:`RIGHT` over a 100 Pa still-water level (P1 at rest: rho g 0.01 m); ``split`` adds a
    second pulse that long after the last left impact (the same impact, or a new one)."""
    scene = load_scene("sloshing_irregular")
    t = np.arange(0.0, end, 1.0e-3)
    left = np.full_like(t, 100.0)
    right = np.full_like(t, 100.0)
    for start, peak in LEFT:
        left += _pulse(t, start, peak)
    for start, peak in RIGHT:
        right += _pulse(t, start, peak)
    if split:
        left += _pulse(t, LEFT[-1][0] + split, 1000.0)
    return xr.Dataset(
        {
            "pressure": (("time", "probe"), np.column_stack([left, right])),
            "dt": ("time", np.full(t.size, 5.0e-4)),
        },
        coords={"time": t, "probe": ["P1_left", "P1_right"]},
        attrs={"scene_json": json.dumps(scene), "status": "completed", "method": "stabilised"},
    )


IDENTITY = {"case": "c", "ensemble": "c", "member": 0, "method": "stabilised", "l0_mm": 14.0}


def test_run_impact_table_finds_every_impact_of_every_probe():
    table = loads.run_impact_table(_run(), IDENTITY)
    assert list(table.columns) == loads.IMPACT_COLUMNS
    left = table[table["probe"] == "P1_left"]
    right = table[table["probe"] == "P1_right"]
    assert len(left) == len(LEFT) and len(right) == len(RIGHT)
    # peaks of the record (100 Pa of still water under each pulse), starts at rho g h
    assert left["peak_pressure"].to_numpy() == pytest.approx([p + 100.0 for _, p in LEFT], 1e-3)
    expected = [s + 0.01 * (RHO_G_H - 100.0) / p for s, p in LEFT]
    assert left["start"].to_numpy() == pytest.approx(expected, abs=2e-4)
    # the 10-90 % rise of a 10 ms linear rise on a 100 Pa floor, to a sample
    assert left["rise_time"].to_numpy() == pytest.approx(
        [0.01 * 0.8 * p / p for _, p in LEFT], abs=1.5e-3
    )
    # the ramp of the scene ends at 5 s: the first left impact is inside it
    assert left["after_ramp"].tolist() == [False, True, True, True]
    assert table["method"].eq("stabilised").all() and table["l0_mm"].eq(14.0).all()


def test_declustering_gap_is_a_fraction_of_the_peak_period():
    """A second wet spell starting 0.3 s after an impact (0.24 s after its end) is part of it at
    a quarter of Tp = 1.3 s (0.325 s) and an impact of its own at an eighth (0.1625 s)."""
    ds = _run(split=0.3)
    quarter = loads.run_impact_table(ds, IDENTITY, 0.25)
    eighth = loads.run_impact_table(ds, IDENTITY, 0.125)
    assert (quarter["probe"] == "P1_left").sum() == len(LEFT)
    assert (eighth["probe"] == "P1_left").sum() == len(LEFT) + 1
    assert study.metrics.impact_rule(ds, 0.125)["merge_gap"] == pytest.approx(1.3 / 8)


def test_exposure_ramp_and_period_of_the_motion_kinds():
    irregular = load_scene("sloshing_irregular")
    sway = load_scene("sloshing_T1.3")
    roll = load_scene("spheric10_lateral_water")
    assert loads.ramp_end(irregular) == 5.0
    assert loads.ramp_end(sway) == pytest.approx(3 * 1.3)
    assert loads.ramp_end(roll) == pytest.approx(roll["motion"]["ramp_time"])
    assert loads.forcing_period(irregular) == 1.3 and loads.forcing_period(sway) == 1.3
    # two members of 80 s and one that stopped at 40 s, two probes, a 5 s ramp
    assert loads.exposure(irregular, [80.0, 80.0, 40.0], 2) == pytest.approx(2 * (75 + 75 + 35))
    assert loads.exposure(irregular, [3.0], 2) == 0.0


def test_pooled_peaks_leave_out_the_ramp():
    table = loads.run_impact_table(_run(), IDENTITY)
    peaks = loads.pooled_peaks(table)
    assert sorted(peaks) == pytest.approx(sorted(p + 100 for _, p in LEFT[1:] + RIGHT), 1e-3)
    assert loads.pooled_peaks(table, ["P1_right"]).size == len(RIGHT)


def test_return_levels_against_the_closed_form():
    """A Gumbel fit: the D-hour level at rate r is mu - beta ln(-ln(1 - 1/(r D))); Froude scaled
    at s, the level of D / sqrt(s) model hours times s. The GPD's is its level at the
    conditional probability (n / n_over) / (r D)."""
    x = stats.gumbel_r(2000.0, 500.0).rvs(size=400, random_state=np.random.default_rng(2))
    rate = 0.5
    settings = {"families": ["gumbel", "gpd"], "gpd_quantile": 0.7, "bootstrap": 30,
                "return_periods_h": [1], "full_scale_factor": 16}  # fmt: skip
    found = loads.family_fits(x, settings)
    rows = loads.fit_rows(x, rate, settings, found).set_index("family")
    g = found["gumbel"].parameters
    p = 1.0 / (rate * 3600.0)
    model = g["location"] - g["scale"] * math.log(-math.log(1.0 - p))
    assert rows.loc["gumbel", "return_1h_model_pa"] == pytest.approx(model, rel=1e-12)
    p_full = 1.0 / (rate * 3600.0 / 4.0)
    full = 16.0 * (g["location"] - g["scale"] * math.log(-math.log(1.0 - p_full)))
    assert rows.loc["gumbel", "return_1h_full_scale_pa"] == pytest.approx(full, rel=1e-12)
    lo, hi = rows.loc["gumbel", ["return_1h_model_lo_pa", "return_1h_model_hi_pa"]]
    assert lo < model < hi
    gpd = found["gpd"]
    assert gpd.threshold == pytest.approx(np.quantile(x, 0.7))
    conditional = p * x.size / gpd.n
    level, _ = fits.return_level(gpd, conditional)
    assert rows.loc["gpd", "return_1h_model_pa"] == pytest.approx(level, rel=1e-12)
    assert rows.loc["gpd", "n"] == gpd.n == np.count_nonzero(x > gpd.threshold)


def test_exceedance_curves_plotting_positions_and_bands():
    x = stats.lognorm(0.3, 0.0, 2000.0).rvs(size=99, random_state=np.random.default_rng(4))
    found = {"lognormal": fits.fit(x, "lognormal", bootstrap=30, gof_bootstrap=0)}
    empirical, curves = loads.exceedance_curves(x, found, 1e-3)
    assert empirical["exceedance_probability"].to_numpy() == pytest.approx(
        np.arange(1, 100) / 100.0
    )
    assert np.all(np.diff(empirical["peak_pa"]) <= 0)  # the largest peak first
    assert len(curves) == 40 and np.all(np.diff(curves["level_pa"]) > 0)
    assert np.all(curves["level_lo_pa"] <= curves["level_pa"])
    assert np.all(curves["level_pa"] <= curves["level_hi_pa"])
    # the fit's 1 % level lies on its curve's closed form
    assert curves["level_pa"].iloc[-1] == pytest.approx(found["lognormal"].frozen().isf(1e-3))


def test_measured_comparison_rows_agree_with_the_functions_they_call():
    rng = np.random.default_rng(7)
    measured = pd.DataFrame(
        {"impact": np.repeat([1, 2], 40), "peak_pa": rng.lognormal(8.0, 0.25, 80)}
    )
    simulated = pd.DataFrame(
        {"method": "original", "l0_mm": 10.0, "member": np.tile([0, 1, 2], 2),
         "impact": np.repeat([1, 2], 3), "peak_pa": 2.0 * rng.lognormal(8.0, 0.25, 6)}
    )  # fmt: skip
    rows = loads.measured_comparison_rows(simulated, measured).set_index("impact")
    reference = measured.loc[measured["impact"] == 2, "peak_pa"]
    values = simulated.loc[simulated["impact"] == 2, "peak_pa"]
    direct = fits.compare_samples(values, reference)
    assert rows.loc[2, "median_ratio"] == pytest.approx(direct["median_ratio"])
    assert rows.loc[2, "power_20pct"] == fits.detection_power(reference, 3, 0.2)
    assert rows.loc[2, "members_for_10pct"] == fits.members_to_detect(reference, 0.1)
    assert rows.loc[1, "members"] == 3


def test_members_of_an_irregular_case_are_realizations_of_its_sea_state():
    """Member k runs the scene with motion seed k (no start perturbation), and all members
    share one fingerprint (one ensemble); a sway member is a start perturbation."""
    case = {"scene": "sloshing_irregular", "kind": "irregular", "end": 20.0,
            "output_interval": 0.001}  # fmt: skip
    zero = study.build_scene(case, "original", 14)
    two = study.build_scene({**case, "member": 2}, "original", 14)
    assert zero["motion"]["seed"] == 0 and two["motion"]["seed"] == 2
    assert two["fluid"].get("perturbation", 0.0) == zero["fluid"].get("perturbation", 0.0)
    assert scene_fingerprint(zero) == scene_fingerprint(two)
    sway = {"scene": "sloshing_T1.3", "kind": "sloshing", "periods": 4, "output_interval": 0.01}
    member = study.build_scene({**sway, "member": 1}, "original", 14)
    assert member["fluid"]["perturbation"] > 0 and member["motion"]["kind"] == "sway"


def test_irregular_case_metrics_and_statistics():
    ds = _run()
    metrics = study.case_metrics(ds, {"kind": "irregular", "probe": "P1_left"})
    assert metrics["impacts_found"] == 5  # after the ramp, both probes
    assert metrics["impact_rate"] == pytest.approx(5 / (2 * (ds["time"].values[-1] - 5.0)))
    table = study.run_statistics(ds, {"kind": "irregular", "probe": "P1_left"})
    values = dict(zip(table["statistic"], table["value"], strict=True))
    after = [p + 100.0 for _, p in LEFT[1:] + RIGHT]
    assert values["impact_peak_median"] == pytest.approx(np.median(after), rel=1e-3)
    assert set(table["units"]) <= {"Pa", "Pa s", "s"}


def test_load_statistics_case_must_be_irregular():
    import yaml

    from study.config_check import StudyConfigError, validate_study_config

    config = yaml.safe_load(open("workflow/config/config.yaml", encoding="utf-8"))
    config["variants"]["quick"]["load_statistics"] = {"case": "dambreak"}
    with pytest.raises(StudyConfigError, match="load_statistics.case='dambreak'"):
        validate_study_config(config)


def test_sensor_faces_get_rows_of_their_own():
    """A run with sensor faces (outputs.sensor_faces) lists the face's impacts beside the point
    probe's, with ``variable`` sensor_pressure; the pooled peaks take one variable."""
    ds = _run()
    face = ds["pressure"].sel(probe=["P1_left"]).rename(probe="sensor") * 0.5
    ds = ds.assign(sensor_pressure=face)
    table = loads.run_impact_table(ds, IDENTITY)
    faces = table[table["variable"] == "sensor_pressure"]
    probes = table[table["variable"] == "pressure"]
    assert len(probes) == len(LEFT) + len(RIGHT)
    assert set(faces["probe"]) == {"P1_left"}
    # the face reads half the probe: the pulses whose half clears rho g h are its impacts
    expected = [p for _, p in LEFT if 0.5 * (p + 100.0) > RHO_G_H]
    assert faces["peak_pressure"].to_numpy() == pytest.approx(
        [0.5 * (p + 100) for p in expected], 1e-3
    )
    assert loads.pooled_peaks(table).size == len(LEFT) - 1 + len(RIGHT)
    assert loads.pooled_peaks(table, variable="sensor_pressure").size == int(
        faces["after_ramp"].sum()
    )


def test_group_statistics_alone_and_in_a_worker_process():
    """One method and spacing of the load_statistics rule: the identity columns (members,
    impacts, exposure, rate), identity only below 20 impacts, the fits and curves above; the
    same numbers from a worker process, as the rule runs the groups side by side."""
    from concurrent.futures import ProcessPoolExecutor

    table = loads.run_impact_table(_run(), IDENTITY)
    runs = pd.DataFrame({"end_time_s": [10.0], "ramp_end_s": [5.0], "probes": [2]})
    settings = {"families": ["gumbel"], "bootstrap": 20, "return_periods_h": [1]}
    few = loads.group_statistics("c", "stabilised", 14.0, runs, table, settings)
    assert few["points"] is None and few["lines"] is None
    (row,) = few["fits"].to_dict("records")
    assert row["impacts"] == len(LEFT) - 1 + len(RIGHT) and row["exposure_s"] == 10.0
    assert row["impact_rate_per_s"] == pytest.approx(row["impacts"] / 10.0)
    scaled = [
        table.assign(peak_pressure=table["peak_pressure"] * (1.0 + 0.03 * k)) for k in range(6)
    ]
    many = pd.concat(scaled, ignore_index=True)
    here = loads.group_statistics("c", "stabilised", 14.0, runs, many, settings)
    assert set(here["fits"]["family"]) == {"gumbel"} and (here["fits"]["impacts"] == 30).all()
    assert here["lines"]["method"].eq("stabilised").all() and len(here["points"]) == 30
    with ProcessPoolExecutor(max_workers=1) as pool:
        there = pool.submit(loads.group_statistics, "c", "stabilised", 14.0, runs, many, settings)
        there = there.result()
    pd.testing.assert_frame_equal(here["fits"], there["fits"])
    pd.testing.assert_frame_equal(here["lines"], there["lines"])
    assert here["log"] == there["log"]
