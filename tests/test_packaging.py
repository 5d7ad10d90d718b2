"""The project installs as a package, editable or not: every package folder is declared, the
data (built-in scenes, reference data, measured series, the study schema) is found as package
data, and an installed copy runs a scene from a folder outside the checkout.

The install tests copy the package sources into a temporary folder (so no build output lands in
the checkout), install them into a fresh venv that sees the packages of the environment running
the tests (:func:`_see_the_running_environment`: the system site, or the virtual environment
pytest runs in) and run Python there with the checkout off the path. Both take about 15 s (the
tiny run with the kernels in plain Python, numba's JIT off).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]
#: what an install needs of the checkout
SOURCES = ("pyproject.toml", "solver", "data", "workflow/study")

#: run with the installed interpreter from a folder outside the checkout: the built-in scene,
#: a tiny hydrostatic run through the command line, a reference table, the measured series
#: and the study schema, each from the installed package
CHECK = """
import os, subprocess, sys
from pathlib import Path

import xarray as xr

import solver, study
from solver.analysis import experiments, reference
from solver.scene import builtin_scenes, load_scene
from study.config_check import SCHEMA

home = Path(sys.argv[2]).resolve()
for module in (solver, study):
    assert home in Path(module.__file__).resolve().parents, module.__file__
assert "hydrostatic" in builtin_scenes(), builtin_scenes()
assert load_scene("dambreak")["name"] == "dambreak"
assert len(reference.martin_moyce_surge_front()) > 5
measured = experiments.find_measured_series("sloshing_T1.3", "P1")
assert measured is not None and measured.pressure.size > 100
assert Path(SCHEMA).is_file(), SCHEMA
if sys.argv[1] == "run":
    overrides = ["resolution.l0=0.05", "time.end=0.01", "time.output_interval=0.005"]
    command = [sys.executable, "-m", "solver", "run", "hydrostatic", "--out", "hs.nc", "--quiet"]
    for override in overrides:
        command += ["--set", override]
    # the kernels in plain Python: the run path is under test here, and compiling the whole
    # solver anew for the installed copy would cost this test half a minute
    subprocess.run(command, check=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    with xr.open_dataset("hs.nc") as ds:
        assert ds.attrs["status"] == "completed", ds.attrs["status"]
        assert int(ds.attrs["steps"]) > 0 and ds["pressure"].size > 0
print("installed package works")
"""


def _package_folders() -> set[str]:
    """Every folder of solver/ and workflow/study/ holding Python modules, as a package name."""
    names = set()
    for root, name in ((ROOT / "solver", "solver"), (ROOT / "workflow" / "study", "study")):
        for module in root.rglob("*.py"):
            parts = module.parent.relative_to(root).parts
            if "__pycache__" not in parts:
                names.add(".".join((name, *parts)))
    return names


def test_every_package_folder_is_declared():
    declared = set(SETUPTOOLS["packages"])
    missing = _package_folders() - declared
    assert not missing, f"add {sorted(missing)} to [tool.setuptools] packages in pyproject.toml"
    for package, folder in SETUPTOOLS["package-dir"].items():
        assert package in declared and (ROOT / folder).is_dir(), (package, folder)
    assert (ROOT / "data" / "__init__.py").is_file()


def test_the_solver_does_not_import_the_study():
    offenders = [
        str(path.relative_to(ROOT))
        for path in (ROOT / "solver").rglob("*.py")
        if any(
            line.lstrip().startswith(("import study", "from study"))
            for line in path.read_text(encoding="utf-8").splitlines()
        )
    ]
    assert not offenders, offenders


def _can_build_without_isolation() -> bool:
    """Whether the installed setuptools builds a wheel by itself (>= 70.1, or with wheel)."""
    return any(
        importlib.util.find_spec(name) is not None
        for name in ("setuptools.command.bdist_wheel", "wheel")
    )


def _see_the_running_environment(venv: Path) -> list[str]:
    """Make a new venv see the pinned requirements of the interpreter running the tests.

    ``venv --system-site-packages`` would see the *base* interpreter's site only: run from inside
    a virtual environment (the way most users install), the new venv would not see that
    environment's packages. So the running interpreter's site folders (the system's, or the
    virtual environment's) go into a ``.pth`` file of the new venv. Its own site comes first
    on the path, so the copy installed there shadows the running environment's (editable)
    install of the project; a ``.pth`` line only adds its folder, it does not run the ``.pth``
    files in it (the editable finder among them). Returns the folders added."""
    import site

    folders = [f for f in site.getsitepackages() if Path(f).is_dir()]
    python = venv / "bin" / "python"
    own = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    (Path(own) / "_running_environment.pth").write_text(
        "".join(f"{folder}\n" for folder in folders), encoding="utf-8"
    )
    return folders


def _install(tmp_path: Path, editable: bool) -> tuple[Path, Path, dict]:
    source = tmp_path / "src"
    for item in SOURCES:
        target = source / item
        if (ROOT / item).is_dir():
            shutil.copytree(
                ROOT / item, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
            )
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / item, target)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    _see_the_running_environment(venv)
    python = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    command = [str(python), "-m", "pip", "install", "--no-deps", "--quiet"]
    # without a wheel-building setuptools here, pip's isolated build fetches one (as the
    # editable install of environment.txt does)
    if _can_build_without_isolation():
        command.append("--no-build-isolation")
    command += ["-e", str(source)] if editable else [str(source)]
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return python, source if editable else venv, env


@pytest.mark.parametrize("editable", [False, True], ids=["installed", "editable"])
def test_an_install_finds_its_data_and_runs_a_scene(tmp_path, editable):
    python, home, env = _install(tmp_path, editable)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    result = subprocess.run(
        [str(python), "-c", CHECK, "check" if editable else "run", str(home)],
        cwd=outside,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "installed package works" in result.stdout
