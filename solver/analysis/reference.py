"""Published reference data the simulations are validated against.

Data live in ``data/reference/`` (one folder per source, each with a README.md giving the
provenance).

Sources
-------
* J. C. Martin and W. J. Moyce (1952), "Part IV. An experimental study of the collapse of liquid
  columns on a rigid horizontal plane", Phil. Trans. R. Soc. Lond. A 244, 312-324. Table 2
  (surge front, ``T = t sqrt(2 g / a)``, ``Z = x / a``) and Table 6 (residual column height at
  the back wall, ``tau = t sqrt(g / a)``, ``H = h / (n^2 a)``) for the column a = 2.25 in
  (0.05715 m), n^2 = 2, as transcribed for the project.
* Hu, Kashiwagi & Kishev (2004), RIAM, cited by Sueyoshi, Kisev & Kashiwagi as C. Hu,
  Z. Kishev, "Numerical Simulation of Violent Sloshing by CIP-CSL3 Method", Report of RIAM
  Symposium No. 15 ME-S7, 2004, pp. 39-43: set-up of the sloshing experiment (tank 0.60 m,
  depth 0.06 m, sway amplitude 0.06 m, periods 0.8/1.3/1.7 s, sensor P1 0.05 m above the floor
  on the end wall), as published by others who reproduced it.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from numpy.typing import ArrayLike

from solver.analysis.theory import STANDARD_GRAVITY, column_height_nondim, surge_front_nondim

REFERENCE_DIR = Path(files("solver.data") / "reference")
"""Folder holding the reference data sets (``data/reference/``, package data of ``solver.data``)."""

MARTIN_MOYCE_COLUMN_WIDTH = 0.05715
"""Martin & Moyce (1952) column width a = 2.25 in, in m."""

MARTIN_MOYCE_N_SQUARED = 2.0
"""Martin & Moyce (1952) column aspect ratio n^2 (initial height n^2 a = 2a)."""

_MARTIN_MOYCE_DIR = REFERENCE_DIR / "martin_moyce_1952"
_HU_KISHEV_SETUP = REFERENCE_DIR / "hu_kashiwagi_kishev_2004" / "setup.yaml"


def _read_table(path: Path, columns: list[str]) -> pd.DataFrame:
    table = pd.read_csv(path)
    if list(table.columns) != columns:
        raise ValueError(f"{path}: expected columns {columns}, found {list(table.columns)}")
    return table.astype(float)


def martin_moyce_surge_front() -> pd.DataFrame:
    """Martin & Moyce (1952) Table 2: surge front of the n^2 = 2 column (15 rows).

    Columns ``T`` = t sqrt(2 g / a) and ``Z`` = x / a (x the front position from the back
    wall, a = 0.05715 m). Phil. Trans. R. Soc. Lond. A 244, 312-324.
    """
    return _read_table(_MARTIN_MOYCE_DIR / "surge_front_table2.csv", ["T", "Z"])


def martin_moyce_column_height() -> pd.DataFrame:
    """Martin & Moyce (1952) Table 6: residual column height at the back wall (17 rows).

    Columns ``tau`` = t sqrt(g / a) and ``H`` = h / (n^2 a) (h the liquid height on the back
    wall, a = 0.05715 m, n^2 = 2). Phil. Trans. R. Soc. Lond. A 244, 312-324.
    """
    return _read_table(_MARTIN_MOYCE_DIR / "column_height_table6.csv", ["tau", "H"])


def hu_kishev_setup(with_sources: bool = False) -> dict[str, Any]:
    """Set-up of the Hu-Kashiwagi-Kishev (2004) sloshing experiment (SI units).

    Read from ``data/reference/hu_kashiwagi_kishev_2004/setup.yaml``. By default returns
    ``{fact: value}`` (e.g. ``tank_length`` 0.60 m, ``water_depth`` 0.06 m,
    ``sway_amplitude`` 0.06 m, ``forcing_periods`` [0.8, 1.3, 1.7] s,
    ``sensor_P1_height_above_floor`` 0.05 m, ``particle_spacing_l0`` 0.0025 m; ``None`` for
    facts not known, such as ``tank_height``). With ``with_sources=True`` returns
    ``{fact: {"value", "unit", "source"}}``.
    """
    with _HU_KISHEV_SETUP.open(encoding="utf-8") as stream:
        document = yaml.safe_load(stream)
    facts: dict[str, dict[str, Any]] = document["facts"]
    for name, record in facts.items():
        missing = {"value", "unit", "source"} - set(record)
        if missing:
            raise ValueError(f"{_HU_KISHEV_SETUP}: fact {name!r} lacks {sorted(missing)}")
    if with_sources:
        return {name: dict(record) for name, record in facts.items()}
    return {name: record["value"] for name, record in facts.items()}


def _rms_against_reference(
    sim_time: np.ndarray, sim_value: np.ndarray, ref_time: np.ndarray, ref_value: np.ndarray
) -> float:
    if sim_time.ndim != 1 or sim_time.shape != sim_value.shape:
        raise ValueError("simulated time and value must be 1D arrays of equal length")
    if sim_time.size < 2 or np.any(np.diff(sim_time) <= 0.0):
        raise ValueError("simulated time must be strictly increasing with at least 2 samples")
    inside = (ref_time >= sim_time[0]) & (ref_time <= sim_time[-1])
    if not np.any(inside):
        raise ValueError("no reference point lies inside the simulated time range")
    interpolated = np.interp(ref_time[inside], sim_time, sim_value)
    return float(np.sqrt(np.mean((interpolated - ref_value[inside]) ** 2)))


def surge_front_rms(
    t: ArrayLike, x_front: ArrayLike, column_width: float, gravity: float = STANDARD_GRAVITY
) -> float:
    """RMS difference in Z between a simulated surge front and Martin & Moyce Table 2.

    ``rms = sqrt(mean_i (Z_sim(T_i) - Z_i)^2)`` over the Table 2 points (T_i, Z_i), where
    ``Z_sim(T)`` is the simulated front ``x_front / a`` at ``T = t sqrt(2 g / a)``, linearly
    interpolated at each T_i. Points outside the simulated T range are skipped; ValueError if
    none overlap. t in s (increasing), x_front in m from the back wall, a = column_width in m.
    """
    sim_T, sim_Z = surge_front_nondim(t, x_front, column_width, gravity)
    table = martin_moyce_surge_front()
    return _rms_against_reference(sim_T, sim_Z, table["T"].to_numpy(), table["Z"].to_numpy())


def column_height_rms(
    t: ArrayLike,
    h: ArrayLike,
    column_width: float,
    n_squared: float,
    gravity: float = STANDARD_GRAVITY,
) -> float:
    """RMS difference in H between a simulated residual column and Martin & Moyce Table 6.

    ``rms = sqrt(mean_i (H_sim(tau_i) - H_i)^2)`` over the Table 6 points (tau_i, H_i), where
    ``H_sim(tau)`` is the simulated back-wall height ``h / (n^2 a)`` at ``tau = t sqrt(g / a)``,
    linearly interpolated at each tau_i. Points outside the simulated tau range are skipped;
    ValueError if none overlap. t in s (increasing), h in m, a = column_width in m.
    """
    sim_tau, sim_H = column_height_nondim(t, h, column_width, n_squared, gravity)
    table = martin_moyce_column_height()
    return _rms_against_reference(sim_tau, sim_H, table["tau"].to_numpy(), table["H"].to_numpy())
