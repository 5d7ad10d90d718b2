"""Reference data (Martin & Moyce 1952, Hu-Kashiwagi-Kishev 2004 set-up) and measured-series I/O."""

import math

import numpy as np
import pytest
import yaml

from solver.analysis.experiments import (
    REQUIRED_METADATA_KEYS,
    MeasuredSeries,
    find_measured_series,
    load_measured_series,
)
from solver.analysis.reference import (
    MARTIN_MOYCE_COLUMN_WIDTH,
    MARTIN_MOYCE_N_SQUARED,
    column_height_rms,
    hu_kishev_setup,
    martin_moyce_column_height,
    martin_moyce_surge_front,
    surge_front_rms,
)

# Martin & Moyce (1952), Table 2 and Table 6, as given to the project.
TABLE_2 = [
    (0.41, 1.11), (0.84, 1.22), (1.19, 1.44), (1.43, 1.67), (1.63, 1.89),
    (1.83, 2.11), (1.98, 2.33), (2.20, 2.56), (2.32, 2.78), (2.51, 3.00),
    (2.65, 3.22), (2.83, 3.44), (2.98, 3.67), (3.11, 3.89), (3.33, 4.11),
]  # fmt: skip
TABLE_6 = [
    (0.56, 0.94), (0.77, 0.89), (0.93, 0.83), (1.08, 0.78), (1.28, 0.72), (1.46, 0.67),
    (1.66, 0.61), (1.84, 0.56), (2.00, 0.50), (2.21, 0.44), (2.45, 0.39), (2.70, 0.33),
    (3.06, 0.28), (3.44, 0.22), (4.20, 0.17), (5.25, 0.11), (7.40, 0.06),
]  # fmt: skip

A = MARTIN_MOYCE_COLUMN_WIDTH
G = 9.81


def test_martin_moyce_constants():
    assert A == pytest.approx(2.25 * 0.0254, rel=1e-12)
    assert MARTIN_MOYCE_N_SQUARED == 2.0


def test_surge_front_table_contents():
    table = martin_moyce_surge_front()
    assert list(table.columns) == ["T", "Z"]
    assert len(table) == 15
    np.testing.assert_array_equal(table.to_numpy(), np.array(TABLE_2))
    assert np.all(np.diff(table["T"]) > 0) and np.all(np.diff(table["Z"]) > 0)


def test_column_height_table_contents():
    table = martin_moyce_column_height()
    assert list(table.columns) == ["tau", "H"]
    assert len(table) == 17
    np.testing.assert_array_equal(table.to_numpy(), np.array(TABLE_6))
    assert np.all(np.diff(table["tau"]) > 0) and np.all(np.diff(table["H"]) < 0)


def surge_reference_dimensional():
    table = martin_moyce_surge_front()
    return table["T"].to_numpy() / math.sqrt(2 * G / A), table["Z"].to_numpy() * A


def test_surge_front_rms_of_the_reference_itself_is_zero():
    t, x = surge_reference_dimensional()
    assert surge_front_rms(t, x, A, G) == pytest.approx(0.0, abs=1e-12)


def test_surge_front_rms_of_a_shifted_front():
    t, x = surge_reference_dimensional()
    assert surge_front_rms(t, x + 0.1 * A, A, G) == pytest.approx(0.1, rel=1e-10)


def test_surge_front_rms_skips_points_outside_the_simulation():
    # Z_sim = Z_ref + c T on the nodes T <= 1.98 (7 points): rms = c sqrt(mean T_i^2)
    t, x = surge_reference_dimensional()
    T = np.array(TABLE_2)[:, 0]
    keep = T <= 1.98
    c = 0.2
    rms = surge_front_rms(t[keep], x[keep] + c * T[keep] * A, A, G)
    assert rms == pytest.approx(c * math.sqrt(np.mean(T[keep] ** 2)), rel=1e-10)
    # a finely sampled straight line between nodes: Z = 1 + T, no interpolation error
    t_fine = np.linspace(0.0, 3.5, 500) / math.sqrt(2 * G / A)
    x_fine = (1.0 + t_fine * math.sqrt(2 * G / A)) * A
    reference = np.array(TABLE_2)
    expected = math.sqrt(np.mean((1.0 + reference[:, 0] - reference[:, 1]) ** 2))
    assert surge_front_rms(t_fine, x_fine, A, G) == pytest.approx(expected, rel=1e-10)


def test_surge_front_rms_without_overlap_raises():
    with pytest.raises(ValueError, match="no reference point"):
        surge_front_rms(np.array([10.0, 11.0]), np.array([0.5, 0.6]), A, G)


def test_column_height_rms():
    table = martin_moyce_column_height()
    t = table["tau"].to_numpy() / math.sqrt(G / A)
    h = table["H"].to_numpy() * MARTIN_MOYCE_N_SQUARED * A
    assert column_height_rms(t, h, A, MARTIN_MOYCE_N_SQUARED, G) == pytest.approx(0.0, abs=1e-12)
    shifted = h - 0.05 * MARTIN_MOYCE_N_SQUARED * A
    assert column_height_rms(t, shifted, A, MARTIN_MOYCE_N_SQUARED, G) == pytest.approx(
        0.05, rel=1e-10
    )


def test_hu_kishev_setup_values_and_sources():
    setup = hu_kishev_setup()
    assert setup["tank_length"] == 0.60
    assert setup["water_depth"] == 0.06
    assert setup["sway_amplitude"] == 0.06
    assert setup["forcing_periods"] == [0.8, 1.3, 1.7]
    assert setup["sensor_P1_height_above_floor"] == 0.05
    assert setup["particle_spacing_l0"] == 0.0025
    assert setup["tank_height"] is None
    assert setup["measured_series_time_origin"] is None
    detailed = hu_kishev_setup(with_sources=True)
    assert set(detailed) == set(setup)
    assert all(isinstance(fact["source"], str) and fact["source"] for fact in detailed.values())


# ----------------------------------------------------------------------- measured series


def write_series(folder, stem, header, rows, **metadata_overrides):
    """A synthetic test series in a temporary folder (not measured data)."""
    metadata = {
        "source": "synthetic series written by the test suite",
        "sensor": "P1",
        "case": "sloshing_T1.3",
        "period_s": 1.3,
        "phase_averaged": False,
        "alignment": "unknown",
        "units": "Pa",
    } | metadata_overrides
    metadata = {key: value for key, value in metadata.items() if value is not None}
    csv_path = folder / f"{stem}.csv"
    csv_path.write_text(header + "\n" + "".join(f"{a},{b}\n" for a, b in rows))
    (folder / f"{stem}.yaml").write_text(yaml.safe_dump(metadata))
    return csv_path


def test_no_measured_series_gives_none(tmp_path):
    assert find_measured_series("sloshing_T1.3", root=tmp_path) is None
    assert find_measured_series("sloshing_T1.3", root=tmp_path / "absent") is None
    assert find_measured_series("no_such_case") is None


def test_example_time_series_loads_and_is_found(tmp_path):
    rows = [(0.0, 98.1), (0.001, 99.0), (0.002, 150.5)]
    csv_path = write_series(tmp_path, "example", "time_s,pressure_pa", rows)
    series = load_measured_series(csv_path)
    assert isinstance(series, MeasuredSeries)
    assert series.kind == "time"
    np.testing.assert_array_equal(series.time, [0.0, 0.001, 0.002])
    np.testing.assert_array_equal(series.pressure, [98.1, 99.0, 150.5])
    assert series.metadata["sensor"] == "P1" and series.period == 1.3
    found = find_measured_series("sloshing_T1.3", sensor="P1", root=tmp_path)
    np.testing.assert_array_equal(found.pressure, series.pressure)
    assert find_measured_series("sloshing_T1.3", sensor="P2", root=tmp_path) is None
    assert find_measured_series("sloshing_T1.7", root=tmp_path) is None


def test_example_phase_series_loads(tmp_path):
    rows = [(0.0, 100.0), (0.5, 300.0), (0.75, 200.0)]
    csv_path = write_series(tmp_path, "phase", "phase,pressure_pa", rows, phase_averaged=True)
    series = load_measured_series(csv_path)
    assert series.kind == "phase"
    np.testing.assert_allclose(series.time, [0.0, 0.65, 0.975])


@pytest.mark.parametrize("key", REQUIRED_METADATA_KEYS)
def test_missing_metadata_key_is_named(tmp_path, key):
    csv_path = write_series(tmp_path, "bad", "time_s,pressure_pa", [(0, 1), (1, 2)], **{key: None})
    with pytest.raises(ValueError, match=key):
        load_measured_series(csv_path)


@pytest.mark.parametrize(
    ("header", "rows", "overrides", "message"),
    [
        ("time_s,pressure_pa", [(0, 1), (1, 2)], {"units": "kPa"}, "units"),
        ("time_s,pressure_pa", [(0, 1), (1, 2)], {"period_s": -1.0}, "period_s"),
        ("time_s,pressure_pa", [(0, 1), (1, 2)], {"phase_averaged": "yes"}, "phase_averaged"),
        ("time,p", [(0, 1), (1, 2)], {}, "columns"),
        ("time_s,pressure_pa", [(1, 1), (0, 2)], {}, "increasing"),
        ("phase,pressure_pa", [(0.5, 1), (1.0, 2)], {}, "phase"),
    ],
)
def test_invalid_series_are_rejected(tmp_path, header, rows, overrides, message):
    csv_path = write_series(tmp_path, "bad", header, rows, **overrides)
    with pytest.raises(ValueError, match=message):
        load_measured_series(csv_path)
