"""Bit-for-bit comparison of two revisions' results (the behaviour-preserving refactor check).

    python workflow/tools/bit_for_bit.py compare BEFORE_DIR AFTER_DIR [NEW.KEY ...]
    python workflow/tools/bit_for_bit.py scenes OUT_DIR      # a fast set of short runs
    python workflow/tools/bit_for_bit.py study REV_BEFORE REV_AFTER WORK_DIR [NEW.KEY ...]

``compare`` opens every ``*.nc`` under BEFORE_DIR, finds the same relative path under AFTER_DIR
and compares every variable and coordinate with ``numpy.array_equal`` (NaN equal to NaN); the
attributes are compared too, except those that are timings or versions (``IGNORED_ATTRS``).
Exit status 1 if anything differs or a file is missing on either side.  ``NEW.KEY``: scene keys
that the after revision added with a default that leaves the run unchanged; the ``scene_json``
attributes are compared with those keys left out of the after scene (they must be there).

``scenes`` runs a fixed set of short scenes (both methods, every sub-flow relaxation, each
pressure solver, the three motion kinds, snapshots and wall forces) through ``solver.run`` and
writes one netCDF per scene: the fast check between refactor steps.

``study`` checks out both revisions into WORK_DIR (``git worktree``), installs each into its
own virtual environment, runs the quick study (``snakemake -j2 --config study=quick``) in each
and compares their ``results/`` trees.
"""

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

#: attributes that record how long or with what a run was made, not what it computed
IGNORED_ATTRS = {"wall_time_s", "solver_version", "particle_steps_per_s"}


def _ignored(name):
    """A timing (``time_<part>_s``, the wall time, the throughput) or the version."""
    return name in IGNORED_ATTRS or (name.startswith("time_") and name.endswith("_s"))


#: the fast set of ``scenes``: name -> (built-in scene, overrides)
SCENES = {
    "dambreak_original": ("dambreak", ["resolution.l0=0.02", "time.end=0.3", "snapshots=[0.2]"]),
    "dambreak_subflow": (
        "dambreak",
        ["resolution.l0=0.02", "time.end=0.3", "method=subflow", "snapshots=[0.2]"],
    ),
    "sloshing_original": (
        "sloshing_T1.3",
        ["resolution.l0=0.015", "time.end=1.5", "snapshots=[1.0]"],
    ),
    "sloshing_subflow": (
        "sloshing_T1.3",
        ["resolution.l0=0.015", "time.end=1.5", "snapshots=[1.0]", "method=subflow"],
    ),
    "sloshing_subflow_velocity": (
        "sloshing_T1.3",
        [
            "resolution.l0=0.015",
            "time.end=1.0",
            "snapshots=[]",
            "method=subflow",
            "subflow.relaxation_time=0.05",
            "subflow.relaxation=velocity",
        ],
    ),
    "sloshing_subflow_momentum": (
        "sloshing_T1.3",
        [
            "resolution.l0=0.015",
            "time.end=1.0",
            "snapshots=[]",
            "method=subflow",
            "subflow.relaxation_time=0.05",
            "subflow.relaxation=momentum",
        ],
    ),
    "sloshing_subflow_smoothed": (
        "sloshing_T1.3",
        [
            "resolution.l0=0.015",
            "time.end=1.0",
            "snapshots=[]",
            "method=subflow",
            "subflow.relaxation_time=0.05",
            "subflow.relaxation=smoothed",
            "subflow.resync_interval=50",
        ],
    ),
    "hydrostatic_original": ("hydrostatic", ["resolution.l0=0.03", "time.end=0.5"]),
    "hydrostatic_subflow": (
        "hydrostatic",
        ["resolution.l0=0.03", "time.end=0.5", "method=subflow"],
    ),
    "lobovsky_subflow": (
        "dambreak_lobovsky",
        ["resolution.l0=0.03", "time.end=0.4", "method=subflow"],
    ),
}


#: solvers left out of ``scenes``: not bit-reproducible between two runs of one revision
#: (amg_cg: the kinetic energy of the 25 mm dam break to 0.15 s differed by 1e-11 J/m, the
#: probe pressures not, from pyamg's set-up)
IRREPRODUCIBLE_SOLVERS = {"amg_cg"}


def _solvers():
    """The pressure solvers the scene schema allows, each run on a short dam break."""
    from solver.scene import SCENE_SCHEMA

    methods = SCENE_SCHEMA["properties"]["pressure_solver"]["properties"]["method"]["enum"]
    return {
        f"dambreak_{method}": (
            "dambreak",
            [
                "resolution.l0=0.025",
                "time.end=0.15",
                "snapshots=[]",
                f"pressure_solver.method={method}",
            ],
        )
        for method in methods
        if method not in IRREPRODUCIBLE_SOLVERS
    }


def _equal(a, b):
    if a.dtype.kind in "fc" and b.dtype.kind in "fc":
        return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    return a.shape == b.shape and np.array_equal(a, b)


def _scene_without(text, new_keys):
    """The scene of a ``scene_json`` attribute without ``new_keys`` (dotted); None if one of
    them is missing."""
    scene = json.loads(text)
    for dotted in new_keys:
        *parents, last = dotted.split(".")
        node = scene
        for part in parents:
            node = node.get(part, {})
        if last not in node:
            return None
        del node[last]
    return scene


def _attrs_differ(a, b, new_keys=()):
    keys = {k for k in set(a) | set(b) if not _ignored(k)}
    differ = []
    for k in sorted(keys):
        if k == "scene_json" and new_keys and k in a and k in b:
            if json.loads(str(a[k])) != _scene_without(str(b[k]), new_keys):
                differ.append(k)
        elif str(a.get(k)) != str(b.get(k)):
            differ.append(k)
    return differ


def compare_files(before, after, new_keys=()):
    """Names of the variables, coordinates and attributes that differ between two files."""
    problems = []
    with xr.open_dataset(before) as x, xr.open_dataset(after) as y:
        names = set(x.variables) | set(y.variables)
        for name in sorted(names):
            if name not in x.variables or name not in y.variables:
                problems.append(f"{name}: only in {'after' if name in y.variables else 'before'}")
                continue
            if not _equal(x[name].values, y[name].values):
                problems.append(f"{name}: values differ")
            bad = _attrs_differ(x[name].attrs, y[name].attrs, new_keys)
            if bad:
                problems.append(f"{name}: attributes {bad} differ")
        bad = _attrs_differ(x.attrs, y.attrs, new_keys)
        if bad:
            problems.append(f"attributes {bad} differ")
    return problems


def compare(before_dir, after_dir, *new_keys):
    before_dir, after_dir = Path(before_dir), Path(after_dir)
    before = {p.relative_to(before_dir) for p in before_dir.rglob("*.nc")}
    after = {p.relative_to(after_dir) for p in after_dir.rglob("*.nc")}
    failed = 0
    for rel in sorted(before ^ after):
        print(f"MISSING {rel} ({'after' if rel in before else 'before'} lacks it)")
        failed += 1
    for rel in sorted(before & after):
        problems = compare_files(before_dir / rel, after_dir / rel, new_keys)
        if problems:
            failed += 1
            print(f"DIFFERS {rel}: " + "; ".join(problems))
    print(f"{len(before & after)} files compared, {failed} differ or are missing")
    return 1 if failed else 0


def scenes(out_dir):
    import solver
    from solver.output import write_netcdf

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    # a table motion: the first second of a 20 mm sway at T = 1.3 s, as a CSV
    t = np.linspace(0.0, 1.0, 201)
    # at a fixed path: the path is part of the scene, so of every file's scene_json
    table = Path(tempfile.gettempdir()) / "bit_for_bit_table_motion.csv"
    x = 0.02 * np.sin(2.0 * np.pi * t / 1.3) * np.minimum(t, 1.0)
    rows = "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(t, x, strict=True))
    table.write_text("t,x\n" + rows)
    table_scene = (
        "sloshing_T1.3",
        [
            "resolution.l0=0.015",
            "time.end=1.0",
            "snapshots=[]",
            "motion={kind: table, file: " + str(table) + "}",
        ],
    )
    for name, (scene, overrides) in (SCENES | _solvers() | {"table_motion": table_scene}).items():
        if (out_dir / f"{name}.nc").exists():  # done by an earlier, interrupted call
            continue
        ds = solver.run(solver.load_scene(scene, overrides))
        write_netcdf(ds, out_dir / f"{name}.nc")
        print(f"{name}: {ds.attrs.get('status')}", flush=True)
    return 0


def study(rev_before, rev_after, work_dir, *new_keys):
    """The quick study at two revisions, each in its own worktree and virtual environment (the
    revision installed editable over the system's packages, so that its own solver, study
    package and packaged data are the ones imported), then :func:`compare` of the results."""
    work_dir = Path(work_dir).resolve()
    repo = Path(__file__).resolve().parents[2]
    for label, rev in (("before", rev_before), ("after", rev_after)):
        tree = work_dir / label
        if not tree.exists():
            subprocess.run(
                ["git", "-C", str(repo), "worktree", "add", "--detach", str(tree), rev], check=True
            )
        venv = tree / ".venv-bit-for-bit"
        python = venv / "bin" / "python"
        if not python.exists():
            subprocess.run(
                [sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True
            )
            subprocess.run(
                [str(python), "-m", "pip", "install", "-q", "--no-deps", "-e", str(tree)],
                check=True,
            )
        subprocess.run(
            [str(python), "-m", "snakemake", "-j2", "--config", "study=quick"], cwd=tree, check=True
        )
    return compare(work_dir / "before" / "results", work_dir / "after" / "results", *new_keys)


if __name__ == "__main__":
    command, *args = sys.argv[1:] or ["help"]
    commands = {"compare": compare, "scenes": scenes, "study": study}
    if command not in commands:
        print(__doc__)
        sys.exit(2)
    sys.exit(commands[command](*args))
