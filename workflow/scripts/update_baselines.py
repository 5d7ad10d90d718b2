"""Write the baseline ensembles into data/baselines/statistics.csv: the rows of the same
(case, method, l0_mm) are replaced, every other row is kept."""

from pathlib import Path

import pandas as pd

from solver.analysis import statistics

sm = snakemake  # noqa: F821
path = Path(sm.params.baseline)
new = pd.read_csv(sm.input[0], dtype={"fingerprint": str})
keys = ["case", "method", "l0_mm"]
if path.exists():
    old = pd.read_csv(path, dtype={"fingerprint": str})
    replaced = old.set_index(keys).index.isin(new.set_index(keys).index)
    new = pd.concat([old[~replaced], new], ignore_index=True)
new = new.sort_values([*keys, "statistic"])[statistics.ENSEMBLE_COLUMNS]
new.to_csv(path, index=False, float_format="%.6g")
with open(sm.log[0], "w", encoding="utf-8") as log:
    print(f"{len(new)} baseline statistics written to {path}", file=log)
