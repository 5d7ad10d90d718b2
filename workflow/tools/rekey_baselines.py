"""Re-key the stored baseline fingerprints after a new scene key whose default leaves every run
unchanged (shown bit for bit with workflow/tools/bit_for_bit.py), instead of remaking the
baseline ensembles.

    python workflow/tools/rekey_baselines.py mps.source [more.keys ...]

For every (case, method, spacing) of the regression variants in workflow/config/config.yaml it
builds the scene as the study does, computes the fingerprint without the new keys (which must
be one stored in data/baselines/statistics.csv: the baseline was made from that scene) and with
them, and rewrites the stored fingerprint; a group already at the fingerprint with the keys (remade
after the change) is kept.  A stored group that no scene reproduces is an error, and the file
is left as it was.
"""

import sys
from pathlib import Path

import pandas as pd
import yaml

from solver.analysis.statistics import scene_fingerprint
from study.cases import build_scene

ROOT = Path(__file__).resolve().parents[2]
BASELINES = ROOT / "data" / "baselines" / "statistics.csv"


def _without(scene, dotted):
    scene = {**scene}
    *parents, last = dotted.split(".")
    node = scene
    for part in parents:
        node[part] = {**node[part]}
        node = node[part]
    node.pop(last, None)
    return scene


def main(keys):
    config = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
    mapping = {}
    for variant in config["variants"].values():
        regression = variant.get("regression") or {}
        for name, l0_mm in (regression.get("cases") or {}).items():
            case = variant["cases"][name]
            for method in variant["methods"]:
                scene = build_scene(case, method, float(l0_mm))
                old = scene
                for key in keys:
                    old = _without(old, key)
                current = scene_fingerprint(scene)
                mapping[(name, method, str(l0_mm), scene_fingerprint(old))] = current
                # a group remade with the new keys already has its new fingerprint: kept
                mapping[(name, method, str(l0_mm), current)] = current
    table = pd.read_csv(BASELINES, dtype=str, keep_default_na=False)
    new = []
    for row in table.itertuples(index=False):
        key = (row.case, row.method, row.l0_mm, row.fingerprint)
        if key not in mapping:
            sys.exit(f"no scene of the study reproduces the stored group {key}")
        new.append(mapping[key])
    groups = zip(map(tuple, table.iloc[:, :4].values), new, strict=True)
    for key, fingerprint in sorted(set(groups)):
        print(f"{' '.join(key)} -> {fingerprint}")
    text = BASELINES.read_text().splitlines(keepends=True)
    header, rows = text[0], text[1:]
    # rewrite only the fingerprint column, leaving every number as it was written
    out = [header]
    for line, fingerprint in zip(rows, new, strict=True):
        fields = line.split(",")
        fields[3] = fingerprint
        out.append(",".join(fields))
    BASELINES.write_text("".join(out))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    main(sys.argv[1:])
