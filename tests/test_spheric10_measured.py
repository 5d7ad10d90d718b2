"""The measured data of SPHERIC benchmark test 10 (lateral impact with water,
data/experiments/spheric10_lateral_water/): the loaders of solver.analysis.experiments against
the statistics stated in the data's README, and solver.analysis.impacts.measured_comparison on
a sample with a known answer."""

import subprocess

import numpy as np
import pandas as pd
import pytest

from solver.analysis import experiments, impacts

#: git blob of each file (data/experiments/spheric10_lateral_water/README.md)
BLOBS = {
    experiments.SPHERIC10_PEAKS_FILE: "d8dc1c58fbf4ea9befef9962817e82b168a7ab14",
    experiments.SPHERIC10_RECORD_FILE: "0949431721cbc26d36527748a14fb8c177afe73d",
}
#: mean and std (ddof = 1) per impact, mbar, as the README states them (2 decimals)
README_STATISTICS = {1: (37.10, 7.32), 2: (48.16, 15.01), 3: (46.91, 17.06), 4: (46.42, 13.23)}
#: repetition 8, the reference repetition, mbar (the file's values)
REPETITION_8 = (36.787, 38.852, 26.581, 71.429)
#: the impact times of the reference record (README), s
RECORD_PEAK_TIMES = (2.375, 4.067, 5.672, 7.303)


def _blob(data: bytes) -> str:
    import hashlib

    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


@pytest.mark.parametrize("name", sorted(BLOBS))
def test_files_are_the_byte_exact_blobs(name):
    path = experiments.SPHERIC10_DIR / name
    assert _blob(path.read_bytes()) == BLOBS[name]
    git = subprocess.run(["git", "hash-object", str(path)], capture_output=True, text=True)
    if git.returncode == 0:  # the same hash by git itself, where git is there
        assert git.stdout.strip() == BLOBS[name]


def test_measured_peaks_long_form_in_pa():
    peaks = experiments.spheric10_measured_peaks()
    assert list(peaks.columns) == experiments.SPHERIC10_PEAK_COLUMNS
    assert len(peaks) == 102 * 4
    assert sorted(peaks["repetition"].unique()) == list(range(1, 103))
    assert sorted(peaks["impact"].unique()) == [1, 2, 3, 4]
    assert not peaks.duplicated(["repetition", "impact"]).any()
    assert "Souto-Iglesias" in peaks.attrs["source"]
    mbar = peaks.assign(peak=peaks["peak_pa"] / 100.0).groupby("impact")["peak"]
    for impact, (mean, std) in README_STATISTICS.items():
        assert round(mbar.mean()[impact], 2) == mean
        assert round(mbar.std(ddof=1)[impact], 2) == std
    eight = peaks[peaks["repetition"] == 8].sort_values("impact")["peak_pa"].to_numpy()
    np.testing.assert_allclose(eight, np.array(REPETITION_8) * 100.0, rtol=0, atol=1e-9)


def test_measured_peaks_refuses_a_file_not_in_mbar(tmp_path):
    path = tmp_path / "peaks.txt"
    path.write_text("Pressure in Pa\na\tb\tc\td\n1\t2\t3\t4\n", encoding="utf-8")
    with pytest.raises(ValueError, match="mBar"):
        experiments.spheric10_measured_peaks(path)


def test_reference_record_sorted_span_and_impacts():
    time, pressure = experiments.spheric10_reference_record()
    assert time.shape == pressure.shape and time.size == 3341
    assert np.all(np.diff(time) > 0.0)
    assert time[0] == 0.0 and time[-1] == pytest.approx(8.35)
    # the four largest maxima at least 0.5 s apart (one per impact; the record is a 5 ms envelope)
    chosen: list[int] = []
    for i in np.argsort(pressure)[::-1]:
        if all(abs(time[i] - time[j]) > 0.5 for j in chosen):
            chosen.append(int(i))
        if len(chosen) == 4:
            break
    chosen.sort(key=lambda i: time[i])
    np.testing.assert_allclose(time[chosen], RECORD_PEAK_TIMES, atol=2e-3)
    # this is repetition 8: its maxima are that row's peaks (within a 5 Pa offset of the record)
    np.testing.assert_allclose(pressure[chosen], np.array(REPETITION_8) * 100.0, atol=10.0)


def test_reference_record_refuses_other_columns(tmp_path):
    path = tmp_path / "record.txt"
    path.write_text("url\nt\tp\n0\t1\n1\t2\n", encoding="utf-8")
    with pytest.raises(ValueError, match="columns"):
        experiments.spheric10_reference_record(path)


def _measured_sample() -> pd.DataFrame:
    """Impact 1: the 10 values 100, 200, ..., 1000 Pa; impact 2: 20 values 1, 2, ..., 20 Pa."""
    one = pd.DataFrame(
        {"repetition": range(1, 11), "impact": 1, "peak_pa": np.arange(1, 11) * 100.0}
    )
    two = pd.DataFrame({"repetition": range(1, 21), "impact": 2, "peak_pa": np.arange(1.0, 21.0)})
    return pd.concat([one, two], ignore_index=True)


def _simulated_sample() -> pd.DataFrame:
    rows = [
        # method, l0_mm, member, impact, peak_pa, impulse_pa_s
        ("original", 10.0, 0, 1, 300.0, 2.0),
        ("original", 10.0, 1, 1, 500.0, 4.0),
        ("original", 10.0, 2, 1, 1000.0, 9.0),
        ("original", 10.0, 0, 2, 5.0, 1.0),
        ("original", 10.0, 1, 2, np.nan, np.nan),
        ("subflow", 10.0, 0, 1, 1200.0, 3.0),
        ("subflow", 5.0, 0, 1, 50.0, 1.5),
        ("subflow", 5.0, 0, 3, 700.0, 5.0),
    ]
    columns = ["method", "l0_mm", "member", "impact", "peak_pa", "impulse_pa_s"]
    return pd.DataFrame(rows, columns=columns)


def test_measured_comparison_known_values():
    table = impacts.measured_comparison(_simulated_sample(), _measured_sample())
    assert list(table.columns) == impacts.MEASURED_COMPARISON_COLUMNS
    keys = list(zip(table["method"], table["l0_mm"], table["impact"], strict=True))
    # method, then spacing coarse to fine, then impact
    assert keys == [
        ("original", 10.0, 1),
        ("original", 10.0, 2),
        ("subflow", 10.0, 1),
        ("subflow", 5.0, 1),
        ("subflow", 5.0, 3),
    ]
    row = table.iloc[0]
    assert row["members"] == 3 and row["repetitions"] == 10
    assert row["sim_peak_median_pa"] == 500.0
    assert row["sim_peak_mean_pa"] == pytest.approx(600.0)
    assert row["sim_impulse_median_pa_s"] == 4.0 and row["sim_impulse_mean_pa_s"] == 5.0
    assert row["measured_median_pa"] == 550.0 and row["measured_mean_pa"] == 550.0
    assert row["measured_std_pa"] == pytest.approx(np.std(np.arange(1, 11) * 100.0, ddof=1))
    assert row["measured_p5_pa"] == pytest.approx(145.0)  # 100 + 0.45 x 100 (linear)
    assert row["measured_p95_pa"] == pytest.approx(955.0)
    assert row["median_ratio"] == pytest.approx(500.0 / 550.0)
    assert row["measured_fraction_below"] == 0.4  # 100 .. 400 below 500; a tie is not below
    # the NaN member is left out: one member, impact 2: 5 Pa against 1 .. 20 Pa
    row = table.iloc[1]
    assert row["members"] == 1 and row["sim_peak_median_pa"] == 5.0
    assert row["median_ratio"] == pytest.approx(5.0 / 10.5)
    assert row["measured_fraction_below"] == 0.2  # 1 .. 4 of 20
    assert table.iloc[2]["measured_fraction_below"] == 1.0  # above every repetition
    assert table.iloc[3]["measured_fraction_below"] == 0.0  # below every repetition
    # an impact the benchmark does not publish: the measured columns are NaN
    row = table.iloc[4]
    assert row["repetitions"] == 0 and row["sim_peak_median_pa"] == 700.0
    assert np.isnan(
        row[["measured_median_pa", "median_ratio", "measured_fraction_below"]].astype(float)
    ).all()


def test_measured_comparison_without_impulse_and_with_the_real_sample():
    simulated = _simulated_sample().drop(columns="impulse_pa_s")
    table = impacts.measured_comparison(simulated, experiments.spheric10_measured_peaks())
    assert table["sim_impulse_median_pa_s"].isna().all()
    first = table.iloc[0]
    assert first["repetitions"] == 102
    assert first["measured_median_pa"] == pytest.approx(3632.75)
    assert first["measured_mean_pa"] == pytest.approx(3709.88, abs=0.01)
    assert first["measured_std_pa"] == pytest.approx(731.71, abs=0.01)


def test_measured_comparison_refuses_bad_input():
    with pytest.raises(ValueError, match="lacks the columns"):
        impacts.measured_comparison(_simulated_sample().drop(columns="member"), _measured_sample())
    twice = pd.concat([_simulated_sample().iloc[:1]] * 2, ignore_index=True)
    with pytest.raises(ValueError, match="appears twice"):
        impacts.measured_comparison(twice, _measured_sample())


def test_member_impacts_from_the_member_table():
    rows = []
    for member, completed in ((0, True), (1, True), (2, False)):
        for k in (1, 2):
            rows += [
                ("spheric10", "original", 10, member, completed, f"impact{k}_pressure", 1e3 * k),
                ("spheric10", "original", 10, member, completed, f"impact{k}_time", 1.6 * k),
                ("spheric10", "original", 10, member, completed, f"impact{k}_impulse", 5.0 * k),
            ]
        rows.append(("spheric10", "original", 10, member, completed, "run_up_max", 0.3))
    rows.append(("dambreak", "original", 10, 0, True, "impact1_pressure", 1.0))
    members = pd.DataFrame(
        rows, columns=["case", "method", "l0_mm", "member", "completed", "statistic", "value"]
    )
    table = impacts.member_impacts(members, "spheric10")
    assert list(table.columns) == impacts.MEMBER_IMPACT_COLUMNS
    assert len(table) == 4  # members 0 and 1 (member 2 did not complete) x 2 impacts
    assert table["peak_pa"].tolist() == [1e3, 2e3, 1e3, 2e3]
    assert table["impulse_pa_s"].tolist() == [5.0, 10.0, 5.0, 10.0]
    assert len(impacts.member_impacts(members)) == 5
    assert impacts.member_impacts(members, "none").empty
