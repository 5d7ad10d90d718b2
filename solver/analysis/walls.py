"""Walls that hold (issue 24): per run, how deep fluid particles got beyond the wall surface.

``python -m solver.analysis.walls RUN.nc ...`` prints one row per run (status, the deepest
penetration in l0, how many particle-steps the wall condition put back, removed particles, the
first-impact statistics of the dam break) and, per scene, method and spacing, the median and
spread of the impact impulse and of the surge front over the runs given (the members of an
ensemble).  docs/walls.md gives the commands that made its tables.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np
import pandas as pd
import xarray as xr

from solver.analysis.statistics import impact_statistics, spread

#: Martin & Moyce time T = t sqrt(2 g / a) = 2 of the dam break (a = 0.146 m): the surge front
#: is compared there, half way to the far wall
FRONT_TIME = 0.1725


def wall_record(ds: xr.Dataset) -> dict:
    """What a run says about its walls and, for a dam break, its first impact and surge front."""
    scene = json.loads(ds.attrs["scene_json"])
    l0 = float(ds.attrs["l0"])
    record = {
        "scene": scene["name"],
        "method": scene["method"],
        "l0_mm": round(l0 * 1e3, 3),
        "seed": scene["fluid"]["seed"] if scene["fluid"]["perturbation"] > 0 else -1,
        "threads": int(ds.attrs.get("numba_threads", -1)),
        "status": ds.attrs["status"],
        "end_s": float(ds.time[-1]),
        "deepest_l0": float(ds.wall_penetration.max()) / l0
        if "wall_penetration" in ds
        else math.nan,
        "corrected": int(ds.wall_corrected_particles.sum()) if "wall_penetration" in ds else -1,
        "removed": int(ds.attrs.get("removed_particles", 0)),
    }
    if "P1" in ds.probe.values:
        impact = impact_statistics(ds.time.values, ds.pressure.sel(probe="P1").values)
        record.update(zip(impact["statistic"], impact["value"], strict=True))
    if "surge_front" in ds and float(ds.time[-1]) >= FRONT_TIME:
        record["surge_front_m"] = float(ds.surge_front.interp(time=FRONT_TIME))
    return record


def wall_table(paths) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(runs, ensembles)``: a row per run, and per scene/method/spacing the members' median and
    spread (RMS deviation from the median) of the impact impulse and the surge front."""
    runs = pd.DataFrame([wall_record(xr.open_dataset(path)) for path in paths])
    rows = []
    for key, group in runs.groupby(["scene", "method", "l0_mm"], sort=True):
        row = dict(zip(("scene", "method", "l0_mm"), key, strict=True))
        row["members"] = len(group)
        row["completed"] = int((group.status == "completed").sum())
        row["deepest_l0"] = float(group.deepest_l0.max())
        for column in ("impact_impulse", "surge_front_m"):
            if column in group:
                values = group[column].dropna().to_numpy()
                row[f"{column}_median"] = float(np.median(values)) if values.size else math.nan
                row[f"{column}_spread"] = float(spread(values)) if values.size > 1 else math.nan
        rows.append(row)
    return runs, pd.DataFrame(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run.nc files of python -m solver run")
    args = parser.parse_args(argv)
    runs, ensembles = wall_table(args.runs)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(runs.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        print()
        print(ensembles.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
