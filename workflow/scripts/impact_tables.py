"""Every impact of every study run (study.loads.run_impact_table): one CSV per run,
reports/data/impact_tables/<case>/<method>/l0_<mm>.csv (a member's case is its own name), one
per ensemble, .../<ensemble>/<method>/l0_<mm>_ensemble.csv (its members pooled, with the column
``member``), and an index of the runs with their end time and number of impacts."""

from pathlib import Path

import pandas as pd
import xarray as xr

from study import loads, metrics

sm = snakemake  # noqa: F821
folder = Path(sm.output.tables)
folder.mkdir(parents=True, exist_ok=True)
rows, per_ensemble = [], {}
for path, (case, ensemble, member, method, l0) in zip(
    sm.input.runs, sm.params.identities, strict=True
):
    identity = {
        "case": case,
        "ensemble": ensemble,
        "member": member,
        "method": method,
        "l0_mm": float(l0),
    }
    with xr.open_dataset(path) as ds:
        table = loads.run_impact_table(ds, identity, float(sm.params.declustering_periods))
        end = float(ds["time"].values[-1]) if ds.sizes.get("time", 0) else 0.0
        probes = int(ds.sizes.get("probe", 0))
        status = str(ds.attrs.get("status", ""))
        ramp = loads.ramp_end(metrics._scene_of(ds))
    out = folder / case / method / f"l0_{l0}.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, float_format="%.6g")
    per_ensemble.setdefault((ensemble, method, l0), []).append(table)
    rows.append(
        {
            **identity,
            "end_time_s": end,
            "ramp_end_s": ramp,
            "probes": probes,
            "impacts": len(table),
            "impacts_after_ramp": int(table["after_ramp"].sum()) if len(table) else 0,
            "status": status,
            "table": str(out.relative_to(folder.parent)),
        }
    )
for (ensemble, method, l0), tables in per_ensemble.items():
    out = folder / ensemble / method / f"l0_{l0}_ensemble.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    frames = [t for t in tables if len(t)]
    pooled = pd.concat(frames, ignore_index=True) if frames else tables[0]
    pooled.to_csv(out, index=False, float_format="%.6g")
pd.DataFrame(rows).to_csv(sm.output.index, index=False)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(rows)} runs, {len(per_ensemble)} ensembles -> {folder}", file=log)
