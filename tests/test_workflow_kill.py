"""Slow tier (about 2.5 min): kill safety under Snakemake itself (issue 7, item 2).  CI keeps the
solver's own kill and resume test (tests/test_reliability.py::test_kill_9_and_resume_from_the_cli).

A solver job of the workflow (`snakemake -j2`) is killed with SIGKILL while it runs; Snakemake
reports the job as failed and leaves no output behind; the rerun resumes from the job's
checkpoint (losing at most one checkpoint interval) and writes the same probe series, bit for
bit (one thread), as a run straight through.  The job is a hydrostatic column at l0 = 10 mm for
3 s (about 20 s of wall time), checkpointed every second; its case has a name of its own and its
results folder is removed afterwards.  The job runs through solver.runner.run_to_files, the run path
the command line shares (its resume rules: tests/test_run.py).
"""

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numba
import numpy as np
import pytest
import xarray as xr
import yaml

import solver
import study
from solver.output import read_checkpoint
from solver.scene import load_scene

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = shutil.which("snakemake")
CASE = "kill_safety_test"
INTERVAL = 1.0
CASE_SPEC = {
    "scene": "hydrostatic",
    "kind": "hydrostatic",
    "probe": "d250",
    "spacings_mm": [10],
    "end": 3.0,
    "output_interval": 0.01,
}


def _children(pid):
    """All descendants of ``pid`` (from /proc, Linux)."""
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        children = (task / "children").read_text().split()
        for child in map(int, children):
            found += [child, *_children(child)]
    return found


def _command(config):
    target = f"results/{CASE}/original/l0_10/run.nc"
    return [
        SNAKEMAKE,
        "-j2",
        target,
        "--configfile",
        str(config),
        "--config",
        "study=killtest",
        "--nolock",
    ]


@pytest.fixture
def workflow_config(tmp_path):
    # the quick variant (the figure rules need its cases) plus the case of this test
    config = yaml.safe_load((ROOT / "workflow" / "config" / "config.yaml").read_text())
    variant = config["variants"]["quick"]
    variant["cases"][CASE] = CASE_SPEC
    path = tmp_path / "killtest.yaml"
    path.write_text(yaml.safe_dump({"variants": {"killtest": variant}, "checkpoint_interval": 1}))
    yield path
    shutil.rmtree(ROOT / "results" / CASE, ignore_errors=True)


def test_sigkill_of_a_solver_job_then_rerun_resumes_from_its_checkpoint(workflow_config):
    assert SNAKEMAKE, "snakemake is pinned in environment.txt"
    folder = ROOT / "results" / CASE / "original" / "l0_10"
    shutil.rmtree(ROOT / "results" / CASE, ignore_errors=True)
    checkpoint = folder / "run.nc.checkpoint"
    first = subprocess.Popen(
        _command(workflow_config), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    deadline = time.time() + 120
    while not checkpoint.exists() and time.time() < deadline and first.poll() is None:
        time.sleep(0.2)
    assert checkpoint.exists(), "the job wrote no checkpoint"
    time.sleep(2.5 * INTERVAL)  # a few more checkpoints
    jobs = [
        pid for pid in _children(first.pid) if "python" in Path(f"/proc/{pid}/comm").read_text()
    ]
    assert jobs, "no solver process under snakemake"
    killed_at = time.time()
    for pid in jobs:
        os.kill(pid, signal.SIGKILL)
    output = first.communicate(timeout=60)[0].decode(errors="replace")
    assert first.returncode != 0, output
    assert not (folder / "run.nc").exists() and not (folder / "summary.json").exists()
    # the last checkpoint is at most one interval (plus the step that wrote it) old
    assert killed_at - checkpoint.stat().st_mtime <= INTERVAL + 1.0
    resumed_from = read_checkpoint(checkpoint).loop.t
    assert 0.0 < resumed_from < CASE_SPEC["end"]

    second = subprocess.run(
        [*_command(workflow_config), "--rerun-incomplete"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert second.returncode == 0, second.stdout + second.stderr
    log = (folder / "solver.log").read_text()
    assert f"resuming from {checkpoint.relative_to(ROOT)} at t = {resumed_from:.4f} s" in log
    assert not checkpoint.exists()
    with xr.open_dataset(folder / "run.nc") as resumed:
        assert resumed.attrs["status"] == "completed"
        overrides = study.run_overrides(CASE_SPEC, "original", 10.0)
        threads = numba.get_num_threads()
        numba.set_num_threads(1)  # as the job ran (variant threads: 1)
        try:
            straight = solver.run(load_scene("hydrostatic", overrides))
        finally:
            numba.set_num_threads(threads)
        assert np.array_equal(resumed.pressure.values, straight.pressure.values)
