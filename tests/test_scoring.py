"""The score against a measured trace (solver.analysis.scoring, issue 18) on hand-built curves
whose shift, impulse error and RMS are known, and the measured Hu et al. (2004) trace."""

import numpy as np
import pytest

from solver.analysis import scoring
from solver.analysis.experiments import find_measured_series


def impact(phase, centre=0.3, peak=1500.0, base=100.0):
    """A periodic impact-like curve: a Gaussian hump of width 0.03 periods on a base, Pa."""
    distance = (phase - centre + 0.5) % 1.0 - 0.5
    return base + peak * np.exp(-((distance / 0.03) ** 2))


def test_known_shift_impulse_and_rms():
    phase = (np.arange(200) + 0.5) / 200
    measured = impact(phase)
    # the simulation: 80 % of the measured curve, 37 bins later in phase
    simulated = np.roll(0.8 * measured, 37)
    score = scoring.score_curves(phase, simulated, measured)
    assert score.shift_bins == 37
    assert score.shift_phase == pytest.approx(37 / 200)
    np.testing.assert_allclose(score.simulated, 0.8 * measured, rtol=1e-12)
    assert score.impulse_error == pytest.approx(-0.2, abs=1e-12)
    assert score.rms_pa == pytest.approx(0.2 * np.sqrt(np.mean(measured**2)), rel=1e-12)


def test_a_negative_shift_wraps_into_half_a_period():
    phase = (np.arange(200) + 0.5) / 200
    measured = impact(phase)
    score = scoring.score_curves(phase, np.roll(measured, -30), measured)
    assert score.shift_bins == 170
    assert score.shift_phase == pytest.approx(-30 / 200)
    assert score.impulse_error == pytest.approx(0.0, abs=1e-12)
    assert score.rms_pa == pytest.approx(0.0, abs=1e-9)


def test_both_curves_are_clipped_at_2500_pa():
    phase = (np.arange(200) + 0.5) / 200
    measured = impact(phase, peak=3000.0)
    simulated = impact(phase, peak=6000.0)
    score = scoring.score_curves(phase, simulated, measured)
    assert score.simulated.max() == score.measured.max() == 2500.0
    # where both exceed the clip they agree; elsewhere the simulation is higher
    expected = np.minimum(simulated, 2500.0) - np.minimum(measured, 2500.0)
    assert score.rms_pa == pytest.approx(np.sqrt(np.mean(expected**2)), rel=1e-12)
    assert score.impulse_error > 0


def test_the_whole_procedure_on_a_time_series():
    """Periods 13-18 of a record whose every period is the measured curve delayed by 0.2 periods,
    and a measured trace given on 190 unevenly spaced phases: the shift is 40 bins and the
    errors are those of interpolating the trace onto the bins (computed here independently)."""
    period = 1.3
    rng = np.random.default_rng(5)
    measured_phase = np.sort(rng.uniform(0.0, 1.0, 190))
    time = np.arange(0.0, 18 * period + 1e-9, 5e-4)
    delayed = impact((time / period - 0.2) % 1.0)
    # periods 1-12 differ: they must not enter the score
    pressure = np.where(time < 11.9 * period, 5000.0, delayed)
    score = scoring.score_series(time, pressure, period, measured_phase, impact(measured_phase))
    assert score.shift_bins == 40
    bins = (np.arange(200) + 0.5) / 200
    trace = np.interp(bins, measured_phase, impact(measured_phase), period=1.0)
    np.testing.assert_allclose(score.measured, trace, rtol=1e-12)
    # the simulated phase average: per bin the mean of the curve over the sample phases in it
    # (13 samples of 0.5 ms per bin and period), computed here from the phases directly
    # t in [12 T, 18 T): the sample at 18 T is not in it
    scored = (time > 12 * period - 1e-6) & (time < 18 * period - 1e-6)
    index = np.floor(np.mod(time[scored] / period, 1.0) * 200).astype(int)
    raw = np.bincount(index, delayed[scored], 200) / np.bincount(index, minlength=200)
    expected = np.roll(raw, -40)  # aligned: the 0.2-period delay is 40 bins
    np.testing.assert_allclose(score.simulated, expected, rtol=1e-9)
    np.testing.assert_allclose(expected, impact(bins), rtol=0.01)  # and close to the curve
    expected_error = expected.mean() / trace.mean() - 1
    assert expected_error > 0.005  # the sparse trace misses part of the hump: a real test
    assert score.impulse_error == pytest.approx(expected_error, rel=1e-9)
    expected_rms = np.sqrt(np.mean((expected - trace) ** 2))
    assert score.rms_pa == pytest.approx(expected_rms, rel=1e-9)


def test_a_short_record_cannot_be_scored():
    period = 1.3
    time = np.arange(0.0, 12 * period, 1e-3)
    assert not scoring.scorable(time, period)
    with pytest.raises(ValueError, match="before 18 forcing periods"):
        scoring.score_series(time, np.zeros_like(time), period, [0.0, 0.5], [1.0, 2.0])
    assert scoring.scorable(np.arange(0.0, 18 * period + 1e-6, 1e-3), period)


def test_the_measured_trace_is_in_the_project():
    series = find_measured_series("sloshing_T1.3", "P1")
    assert series is not None and series.kind == "phase"
    assert series.abscissa.size == 190
    assert series.period == 1.3 and series.metadata["alignment"] == "unknown"
    # the facts its README keeps: clipped at 2500 Pa, peak 1.82-1.87 kPa, 80-100 Pa between impacts
    assert series.pressure.max() <= 2500.0
    assert 1800.0 <= series.pressure.max() <= 1900.0
    assert 70.0 <= np.median(series.pressure) <= 120.0
    assert find_measured_series("sloshing_T1.7", "P1") is None


def test_the_wet_phase_leaves_out_the_dry_offset():
    """A measured curve with a known dry offset (100 Pa on the dry bins, an impact of 1500 Pa
    peak on the wet ones) and a simulation equal to it on the wet bins and 0 on the dry bins:
    the wet-phase errors are 0, the whole-period impulse error is minus the dry share."""
    phase = (np.arange(200) + 0.5) / 200
    measured = impact(phase, peak=1500.0, base=0.0)
    wet = measured >= scoring.WET_THRESHOLD_PA
    measured = np.where(wet, measured, 100.0)
    simulated = np.where(wet, measured, 0.0)
    score = scoring.score_curves(phase, simulated, measured)
    assert score.shift_bins == 0
    assert score.wet_impulse_error == pytest.approx(0.0, abs=1e-12)
    assert score.wet_rms_pa == pytest.approx(0.0, abs=1e-9)
    dry = scoring.dry_phase_offset(measured)
    share = 100.0 * np.sum(~wet) / np.sum(measured)
    assert dry["share"] == pytest.approx(share, rel=1e-12)
    assert 0.1 < share < 0.9  # a real offset
    assert score.impulse_error == pytest.approx(-dry["share"], rel=1e-12)
    # whole period: the dry bins enter the RMS, the wet phase leaves them out
    assert score.rms_pa == pytest.approx(100.0 * np.sqrt(np.mean(~wet)), rel=1e-12)
    # the wet phase is scored on the alignment of the whole period: a shifted simulation is
    # aligned back first
    shifted = scoring.score_curves(phase, np.roll(simulated, 23), measured)
    assert shifted.shift_bins == 23
    assert shifted.wet_impulse_error == pytest.approx(0.0, abs=1e-12)
    # 80 % of the measured curve everywhere: -20 % on the wet phase as on the whole period
    scaled = scoring.score_curves(phase, 0.8 * measured, measured)
    assert scaled.wet_impulse_error == pytest.approx(-0.2, abs=1e-12)
    rms = 0.2 * np.sqrt(np.mean(measured[wet] ** 2))
    assert scaled.wet_rms_pa == pytest.approx(rms, rel=1e-12)


def test_dry_phase_offset_of_a_known_trace():
    # 6 dry bins at 50, 100, 50, 149.9 (just below the threshold), 50, 100 Pa and 4 wet ones
    # (150 exactly is wet)
    trace = np.array([50.0, 100.0, 150.0, 1000.0, 2000.0, 500.0, 50.0, 149.9, 50.0, 100.0])
    dry = scoring.dry_phase_offset(trace)
    dry_sum = 50.0 + 100.0 + 50.0 + 149.9 + 50.0 + 100.0
    assert dry["share"] == pytest.approx(dry_sum / trace.sum(), rel=1e-12)
    assert dry["level_pa"] == pytest.approx(dry_sum / 6, rel=1e-12)
    assert dry["wet_fraction"] == pytest.approx(0.4, abs=1e-12)
    # the threshold is an argument
    low = scoring.dry_phase_offset(trace, threshold=60.0)
    assert low["wet_fraction"] == pytest.approx(0.7, abs=1e-12)
    assert low["level_pa"] == pytest.approx(50.0, rel=1e-12)
    everything_wet = scoring.dry_phase_offset(trace, threshold=0.0)
    assert everything_wet["share"] == 0.0 and np.isnan(everything_wet["level_pa"])


def test_the_dry_share_of_the_measured_trace():
    """The measured trace on the score's bins: its dry phase (below 150 Pa) is about 10 % of its
    period mean (README: 80-100 Pa between impacts). Measured: share 9.69 %, dry level 75.5 Pa,
    wet fraction 0.45. The tolerance is that of the threshold, not a fit: anywhere in the gap
    between the highest reading between impacts (105 Pa) and the impacts' flanks, 120-250 Pa,
    the share is 9.2-11.5 % and the wet fraction 0.41-0.47."""
    series = find_measured_series("sloshing_T1.3", "P1")
    _, trace = scoring.measured_on_bins(series.abscissa, series.pressure)
    trace = np.minimum(trace, scoring.SCORE_CLIP_PA)
    dry = scoring.dry_phase_offset(trace)
    print(f"dry phase of the measured trace: {dry}")
    for threshold in (120.0, scoring.WET_THRESHOLD_PA, 200.0, 250.0):
        other = scoring.dry_phase_offset(trace, threshold)
        assert 0.085 <= other["share"] <= 0.12, (threshold, other)
        assert 0.40 <= other["wet_fraction"] <= 0.47, (threshold, other)
    assert 0.085 <= dry["share"] <= 0.12
    # the dry level: the trace's readings between impacts, 43-105 Pa on the bins
    assert 60.0 <= dry["level_pa"] <= 100.0
    # a simulation exact on the wet phase and dry elsewhere: -share over the whole period
    simulated = np.where(trace >= scoring.WET_THRESHOLD_PA, trace, 0.0)
    score = scoring.score_curves((np.arange(200) + 0.5) / 200, simulated, trace)
    assert score.shift_bins == 0
    assert score.impulse_error == pytest.approx(-dry["share"], rel=1e-12)
    assert score.wet_impulse_error == pytest.approx(0.0, abs=1e-12)


def synthetic_run(path, scene_name="sloshing_T1.3", periods=18):
    """A run file with the variables the score reads: P1 on both walls follows the measured
    curve of :func:`impact`, 90 % of it on the left wall, half a period later on the right."""
    import json

    import xarray as xr

    period = 1.3
    time = np.arange(0.0, periods * period + 1e-9, 1e-3)
    left = 0.9 * impact((time / period) % 1.0)
    right = impact((time / period + 0.5) % 1.0)
    scene = {
        "name": scene_name,
        "method": "original",
        "motion": {"period": period},
        "fluid": {"perturbation": 0.0, "seed": 0},
    }
    ds = xr.Dataset(
        {"pressure": (("time", "probe"), np.stack([left, right], axis=1))},
        coords={"time": time, "probe": ["P1_left", "P1_right"]},
        attrs={
            "scene_json": json.dumps(scene),
            "l0": 0.01,
            "method": "original",
            "status": "completed",
        },
    )
    ds.to_netcdf(path)
    return path


def test_score_run_and_the_command_line(tmp_path, capsys):
    import xarray as xr

    import study

    run = synthetic_run(tmp_path / "run.nc")
    with xr.open_dataset(run) as ds:
        series = scoring.score_run(ds, find_measured_series("sloshing_T1.3", "P1"))
        statistics = study.measured_scores(ds).set_index("statistic")["value"]
    assert [r["suffix"] for r in series] == ["_left", "_right"]
    # the same curve on both walls up to the factor 0.9 and the shift: the left wall's mean is
    # 0.9 of the right wall's
    ratio = (1 + series[0]["impulse_error"]) / (1 + series[1]["impulse_error"])
    assert ratio == pytest.approx(0.9, rel=1e-3)
    assert statistics["measured_impulse_error_left"] == series[0]["impulse_error"]
    assert statistics["measured_rms_pressure_right"] == series[1]["rms_pa"]
    # the wet-phase scores are run statistics too, one pair per wall
    assert statistics["measured_wet_impulse_error_left"] == series[0]["wet_impulse_error"]
    assert statistics["measured_wet_rms_pressure_right"] == series[1]["wet_rms_pa"]
    assert {
        f"measured_{q}{w}"
        for q in ("impulse_error", "rms_pressure", "wet_impulse_error", "wet_rms_pressure")
        for w in ("_left", "_right")
    } == set(statistics.index)
    with xr.open_dataset(run) as ds:
        units = study.measured_scores(ds).set_index("statistic")["units"]
    assert units["measured_wet_impulse_error_left"] == "1"
    assert units["measured_wet_rms_pressure_left"] == "Pa"
    assert scoring.main([str(run)]) == 0
    out = capsys.readouterr().out
    assert "P1_right" in out and "wet_impulse_error" in out and "wet_rms_pa" in out
    assert "dry phase of the measured sloshing_T1.3 P1 trace" in out
    short = synthetic_run(tmp_path / "short.nc", periods=12)
    assert scoring.main([str(short)]) == 1
    assert "does not cover 18 forcing periods" in capsys.readouterr().err
    other = synthetic_run(tmp_path / "t17.nc", scene_name="sloshing_T1.7")
    assert scoring.main([str(other)]) == 1
    assert "no measured series for sloshing_T1.7" in capsys.readouterr().err


def test_the_report_table_names_each_pressure_and_wall():
    import pandas as pd

    from study import report

    def row(method, statistic, median, members=1, spread=float("nan")):
        return {
            "case": "sloshing_T1.3_measured",
            "method": method,
            "l0_mm": 6.0,
            "statistic": statistic,
            "median": median,
            "completed": members,
            "spread": spread,
        }

    ensemble = pd.DataFrame(
        [
            row("original", "measured_impulse_error_left", -0.13),
            row("original", "measured_rms_pressure_left", 169.0),
            row("subflow", "measured_impulse_error_left", -0.30, members=3, spread=0.02),
            row("subflow", "measured_rms_pressure_left", 217.0, members=3, spread=9.0),
            row("subflow", "measured_impulse_error_right_mps", -0.10),
            row("subflow", "impulse_mean", 400.0),
        ]
    )
    table = report.measured_score_view(ensemble).set_index(["pressure", "wall"])
    assert len(table) == 3
    assert table.loc[("MPS (original run)", "left"), "impulse_error"] == "-13.0%"
    assert table.loc[("P_ALE (present)", "left"), "rms_pa"] == "217"
    assert table.loc[("P_ALE (present)", "left"), "impulse_spread"] == "2.0%"
    assert table.loc[("MPS pressure of the present run", "right"), "impulse_error"] == "-10.0%"
    published = report.published_scores()
    assert {"CIP-CSL3 (Hu et al. 2004)", "OpenFOAM interFoam (VOF)"} <= set(published["solver"])


def test_bin_means_need_a_sample_in_every_bin():
    period = 1.3
    time = np.arange(0.0, 18 * period + 1e-9, 0.01)  # 10 ms > T / 200 = 6.5 ms
    with pytest.raises(ValueError, match="phase bins hold no sample"):
        scoring.bin_average(time, np.ones_like(time), period)
    phase, mean = scoring.bin_average(np.arange(0.0, 18 * period, 1e-3), np.ones(23400), period)
    assert phase.size == 200 and np.all(mean == 1.0)


def test_fig6_draws_the_scored_curves_and_the_trace(tmp_path):
    import pandas as pd

    from study import plots

    run = synthetic_run(tmp_path / "run.nc")
    plots.fig6_measured([str(run)], tmp_path / "fig6", "Fig. 6", "sloshing_T1.3")
    assert (tmp_path / "fig6.png").stat().st_size > 0
    data = pd.read_csv(tmp_path / "fig6.csv")
    phase = data[data["panel"] == "phase average"]
    assert set(phase["series"]) == {"original MPS P1_left", "original MPS P1_right", "measured"}
    # the drawn curve is the scored one: aligned, clipped, on 200 bins
    left = phase[phase["series"] == "original MPS P1_left"]
    assert len(left) == 200 and left["pressure_pa"].max() <= 2500.0
