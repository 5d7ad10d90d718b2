"""Compare the regression cases' ensemble statistics with the baseline bands (writes the table)."""

from pathlib import Path

import pandas as pd

from solver.analysis import statistics

sm = snakemake  # noqa: F821
baseline_path = Path(sm.params.baseline)
ensemble = pd.read_csv(sm.input.ensemble, dtype={"fingerprint": str})
checked = pd.concat(
    [
        ensemble[(ensemble["case"] == case) & (ensemble["l0_mm"].astype(float) == float(l0))]
        for case, l0 in sm.params.cases.items()
    ],
    ignore_index=True,
)
baseline = (
    pd.read_csv(baseline_path, dtype={"fingerprint": str})
    if baseline_path.exists()
    else pd.DataFrame(columns=statistics.ENSEMBLE_COLUMNS)
)
table = statistics.compare_bands(
    checked, baseline, sm.params.k, dict(sm.params.floors), list(sm.params.statistics)
)
table.to_csv(sm.output[0], index=False)
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"compared with {baseline_path}: {int(table['moved'].sum())} moved", file=log)
