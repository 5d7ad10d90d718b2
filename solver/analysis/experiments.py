"""Loader for measured probe series kept under ``data/experiments/``.

Format (see ``data/experiments/README.md``): one CSV per series with columns
``time_s,pressure_pa`` or ``phase,pressure_pa`` (phase in [0, 1) of the forcing period), plus a
YAML file with the same stem holding the metadata keys ``source``, ``sensor``, ``case``,
``period_s``, ``phase_averaged``, ``alignment`` and ``units`` (``"Pa"``).

The project holds the measured P1 pressure of the Hu-Kashiwagi-Kishev (2004) experiment at
T = 1.3 s (phase-folded); none exists for T = 1.7 s, where :func:`find_measured_series` returns
``None``. Measured data must never be fabricated or digitised approximately without a cited
source.

It also reads the measured data of SPHERIC benchmark test 10 (lateral impact with water,
``data/experiments/spheric10_lateral_water/``, byte-exact copies of the benchmark's text files,
not in the CSV + YAML format): :func:`spheric10_measured_peaks` (the first four impact peaks at
sensor 1 in 102 repetitions) and :func:`spheric10_reference_record` (the S1 record of one).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

EXPERIMENTS_DIR = Path(files("solver.data") / "experiments")
"""Default folder searched for measured series."""

REQUIRED_METADATA_KEYS = (
    "source",
    "sensor",
    "case",
    "period_s",
    "phase_averaged",
    "alignment",
    "units",
)
"""Keys every metadata YAML must define."""

_TIME_COLUMNS = ["time_s", "pressure_pa"]
_PHASE_COLUMNS = ["phase", "pressure_pa"]


@dataclass(frozen=True)
class MeasuredSeries:
    """A measured pressure series and its metadata.

    ``abscissa`` is time in s (``kind == "time"``) or phase in [0, 1) of ``period_s``
    (``kind == "phase"``); ``pressure`` is gauge pressure in Pa.
    """

    abscissa: np.ndarray
    pressure: np.ndarray
    metadata: dict[str, Any]
    kind: str
    csv_path: Path | None = field(default=None, compare=False)

    @property
    def period(self) -> float:
        """Forcing period of the series, s (metadata ``period_s``)."""
        return float(self.metadata["period_s"])

    @property
    def time(self) -> np.ndarray:
        """Time in s; for a phase series, phase x period (one period starting at 0)."""
        if self.kind == "time":
            return self.abscissa
        return self.abscissa * self.period


def _validate_metadata(metadata: Any, where: Path) -> dict[str, Any]:
    if not isinstance(metadata, dict):
        raise ValueError(f"{where}: metadata must be a mapping of keys to values")
    for key in REQUIRED_METADATA_KEYS:
        if key not in metadata or metadata[key] is None or metadata[key] == "":
            raise ValueError(f"{where}: metadata key {key!r} is missing or empty")
    if metadata["units"] != "Pa":
        raise ValueError(f"{where}: metadata key 'units' must be 'Pa', got {metadata['units']!r}")
    if not isinstance(metadata["phase_averaged"], bool):
        raise ValueError(f"{where}: metadata key 'phase_averaged' must be true or false")
    period = metadata["period_s"]
    if isinstance(period, bool) or not isinstance(period, int | float) or not period > 0:
        raise ValueError(f"{where}: metadata key 'period_s' must be a number > 0, got {period!r}")
    return dict(metadata)


def load_measured_series(csv_path: str | Path) -> MeasuredSeries:
    """Load one measured series (CSV plus same-stem ``.yaml`` metadata) and validate it.

    Raises ValueError naming the offending key or column when the metadata lacks a required
    key, the units are not Pa, the columns are neither ``time_s,pressure_pa`` nor
    ``phase,pressure_pa``, values are not finite, the abscissa is not strictly increasing, or a
    phase lies outside [0, 1). FileNotFoundError when the metadata file is absent.
    """
    csv_path = Path(csv_path)
    meta_path = csv_path.with_suffix(".yaml")
    if not meta_path.exists():
        raise FileNotFoundError(f"metadata file {meta_path} for {csv_path} not found")
    with meta_path.open(encoding="utf-8") as stream:
        metadata = _validate_metadata(yaml.safe_load(stream), meta_path)

    table = pd.read_csv(csv_path)
    columns = [str(name).strip() for name in table.columns]
    if columns == _TIME_COLUMNS:
        kind = "time"
    elif columns == _PHASE_COLUMNS:
        kind = "phase"
    else:
        raise ValueError(
            f"{csv_path}: columns must be {_TIME_COLUMNS} or {_PHASE_COLUMNS}, found {columns}"
        )
    values = table.to_numpy(dtype=float)
    if values.shape[0] < 2 or not np.all(np.isfinite(values)):
        raise ValueError(f"{csv_path}: need at least 2 rows of finite values")
    abscissa, pressure = values[:, 0].copy(), values[:, 1].copy()
    if np.any(np.diff(abscissa) <= 0.0):
        raise ValueError(f"{csv_path}: column {columns[0]!r} must be strictly increasing")
    if kind == "phase" and (abscissa[0] < 0.0 or abscissa[-1] >= 1.0):
        raise ValueError(f"{csv_path}: column 'phase' must lie in [0, 1)")
    return MeasuredSeries(abscissa, pressure, metadata, kind, csv_path)


def find_measured_series(
    case: str, sensor: str = "P1", root: str | Path | None = None
) -> MeasuredSeries | None:
    """Find the measured series for ``case`` and ``sensor`` under ``root``.

    ``root`` defaults to ``data/experiments/``. Every ``*.yaml`` with a same-stem ``.csv``
    below ``root`` is examined; the one whose metadata ``case`` and ``sensor`` match is loaded
    with :func:`load_measured_series`. Returns ``None`` when there is none (T = 1.7 s);
    ValueError if several match.
    """
    root = EXPERIMENTS_DIR if root is None else Path(root)
    if not root.is_dir():
        return None
    matches = []
    for meta_path in sorted(root.rglob("*.yaml")):
        csv_path = meta_path.with_suffix(".csv")
        if not csv_path.exists():
            continue
        with meta_path.open(encoding="utf-8") as stream:
            metadata = yaml.safe_load(stream)
        if (
            isinstance(metadata, dict)
            and str(metadata.get("case")) == case
            and str(metadata.get("sensor")) == sensor
        ):
            matches.append(csv_path)
    if not matches:
        return None
    if len(matches) > 1:
        raise ValueError(f"several measured series for case {case!r}, sensor {sensor!r}: {matches}")
    return load_measured_series(matches[0])


#: folder of the measured data of SPHERIC benchmark test 10, lateral impact with water
SPHERIC10_DIR = EXPERIMENTS_DIR / "spheric10_lateral_water"
#: the peaks of the first four impacts at sensor 1, 102 repetitions, mbar
SPHERIC10_PEAKS_FILE = "Water_4first_peak_lateral_impact_tto_0_85_H93_B1X.txt"
#: the S1 record of the reference repetition (row 8 of the peaks file), Pa, (min, max) pairs
SPHERIC10_RECORD_FILE = "EXP_Pressure_SPHERIC_Benchmark#10.txt"
#: Pa per mbar
PA_PER_MBAR = 100.0
#: columns of :func:`spheric10_measured_peaks`
SPHERIC10_PEAK_COLUMNS = ["repetition", "impact", "peak_pa"]

_SPHERIC10_SOURCE = (
    "Souto-Iglesias & Botia-Vera, SPHERIC benchmark test 10, 'Sloshing in a rolling "
    "rectangular tank: impact pressure' (CEHINAV, UPM, 2011/2012)"
)


def spheric10_measured_peaks(path: str | Path | None = None) -> pd.DataFrame:
    """The measured peak pressure of the first four impacts at sensor 1 of SPHERIC benchmark
    test 10 (lateral impact with water, 93 mm fill) in each of its 102 repetitions.

    Source: Souto-Iglesias & Botia-Vera, SPHERIC benchmark test 10, "Sloshing in a rolling
    rectangular tank: impact pressure" (CEHINAV, Universidad Politecnica de Madrid,
    2011/2012); Souto-Iglesias, Botia-Vera & Bulian, ISOPE 2011. The file
    ``Water_4first_peak_lateral_impact_tto_0_85_H93_B1X.txt`` of
    ``data/experiments/spheric10_lateral_water/`` (provenance and statistics in its README) is
    tab-separated: line 1 ``Pressure in mBar``, line 2 the column names, then one row of four
    peaks (mbar) per repetition. ``path`` overrides the file.

    Returns a long-form table with the columns ``repetition`` (1 .. 102, the file's row),
    ``impact`` (1 .. 4) and ``peak_pa`` (Pa: 1 mbar = 100 Pa), sorted by repetition then
    impact; ``attrs["source"]`` names the source. Raises ValueError when line 1 does not give
    mbar, a row does not have four finite values, or the file has no rows.
    """
    path = Path(SPHERIC10_DIR / SPHERIC10_PEAKS_FILE if path is None else path)
    with path.open(encoding="utf-8") as stream:
        unit = stream.readline().strip()
    if unit.lower() != "pressure in mbar":
        raise ValueError(f"{path}: line 1 must be 'Pressure in mBar', got {unit!r}")
    table = pd.read_csv(path, sep="\t", skiprows=1)
    values = table.to_numpy(dtype=float)
    if values.ndim != 2 or values.shape[0] == 0 or values.shape[1] != 4:
        raise ValueError(f"{path}: expected rows of 4 peaks, got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{path}: every peak must be a finite number")
    repetitions, impacts = values.shape
    peaks = pd.DataFrame(
        {
            "repetition": np.repeat(np.arange(1, repetitions + 1), impacts),
            "impact": np.tile(np.arange(1, impacts + 1), repetitions),
            "peak_pa": values.ravel() * PA_PER_MBAR,
        }
    )
    peaks.attrs["source"] = _SPHERIC10_SOURCE
    return peaks


def spheric10_reference_record(path: str | Path | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The measured S1 pressure record of the reference repetition of SPHERIC benchmark test 10
    (lateral impact with water; row 8 of :func:`spheric10_measured_peaks`), sorted by time.

    Source: Souto-Iglesias & Botia-Vera, SPHERIC benchmark test 10, "Sloshing in a rolling
    rectangular tank: impact pressure" (CEHINAV, Universidad Politecnica de Madrid,
    2011/2012), as shipped with the DualSPHysics examples (``examples/main/05_SloshingTank``).
    The file ``EXP_Pressure_SPHERIC_Benchmark#10.txt`` of
    ``data/experiments/spheric10_lateral_water/`` (see its README): line 1 a URL, line 2
    ``time  Pressure(Pa)``, then the t = 0 sample and one (min, max) pair per 5 ms window of
    the 20 kHz record, min first, so the rows are *not* in time order. ``path`` overrides the
    file.

    Returns ``(time_s, pressure_pa)``: time in s (0 to 8.35 s, t = 0 the start of the roll
    record) strictly increasing, gauge pressure in Pa. Raises ValueError for a header that is
    not ``time, Pressure(Pa)``, non-finite values or a time that occurs twice.
    """
    path = Path(SPHERIC10_DIR / SPHERIC10_RECORD_FILE if path is None else path)
    table = pd.read_csv(path, sep="\t", skiprows=1)
    columns = [str(name).strip() for name in table.columns]
    if columns != ["time", "Pressure(Pa)"]:
        raise ValueError(f"{path}: columns must be ['time', 'Pressure(Pa)'], found {columns}")
    values = table.to_numpy(dtype=float)
    if values.shape[0] < 2 or not np.all(np.isfinite(values)):
        raise ValueError(f"{path}: need at least 2 rows of finite values")
    order = np.argsort(values[:, 0], kind="stable")
    time, pressure = values[order, 0], values[order, 1]
    if np.any(np.diff(time) <= 0.0):
        raise ValueError(f"{path}: a time occurs twice")
    return time, pressure
