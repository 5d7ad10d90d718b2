"""Compare the sloshing peaks with the committed baselines (writes the comparison table)."""

from pathlib import Path

import pandas as pd

from solver.analysis import study

sm = snakemake  # noqa: F821
baseline_path = Path(sm.params.baseline)
current = pd.read_csv(sm.input.peaks)
with open(sm.log[0], "w", encoding="utf-8") as log:
    if baseline_path.exists():
        baseline = pd.read_csv(baseline_path)
        table = study.compare_peaks(
            current, baseline, sm.params.phase_tolerance, sm.params.pressure_tolerance
        )
        print(f"compared with {baseline_path}: {int(table['moved'].sum())} moved", file=log)
    else:
        table = pd.DataFrame(columns=study.REGRESSION_COLUMNS)
        print(f"no baseline file {baseline_path}: nothing compared", file=log)
    table.attrs["baseline"] = str(baseline_path)
    table.to_csv(sm.output[0], index=False)
