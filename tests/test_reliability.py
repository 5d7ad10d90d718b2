"""Reliability: checkpoint and resume, kill safety, determinism, memory guard, unwritable output.

Bit-for-bit claims are made with one numba thread (the parallel reductions of two threads are
deterministic too on a fixed machine, which :func:`test_same_scene_gives_identical_output`
checks with the default thread count).
"""

import os
import pickle
import signal
import subprocess
import sys
import time
import tracemalloc

import numba
import numpy as np
import pytest
import xarray as xr

import solver
from solver.bench import array_bytes
from solver.cli import EXIT_BAD_INPUT, EXIT_OK, EXIT_OUTPUT, main
from solver.cost import BASE_BYTES, MemoryLimitError, estimate_bytes, particle_count
from solver.scene import load_scene
from solver.simulation import Simulation

TINY = ["resolution.l0=0.012", "time.end=0.12", "time.output_interval=0.005", "snapshots=[0.1]"]


def _tiny(method="original"):
    return load_scene("dambreak", [*TINY, f"method={method}"])


class _Killed(Exception):
    pass


@pytest.fixture
def one_thread():
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(threads)


def _identical(a, b):
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.mark.parametrize("method", ["original", "subflow", "stabilised"])
def test_resumed_run_is_bit_identical(one_thread, method):
    straight = Simulation(_tiny(method)).run().to_dataset()
    saved = {}

    def checkpoint(state):
        saved["calls"] = saved.get("calls", 0) + 1
        if saved["calls"] == 40:  # mid-run, between output samples
            saved["state"] = pickle.dumps(state)
            raise _Killed

    with pytest.raises(_Killed):
        Simulation(_tiny(method)).run(checkpoint=checkpoint, checkpoint_interval=0.0)
    resumed = pickle.loads(saved["state"]).run().to_dataset()
    assert resumed.attrs["steps"] == straight.attrs["steps"]
    _identical(straight, resumed)


def test_same_scene_gives_identical_output():
    first = solver.run(_tiny())
    second = solver.run(_tiny())
    _identical(first, second)


def test_kill_9_and_resume_from_the_cli(tmp_path):
    """A killed run leaves its checkpoint (never a truncated output); --resume finishes it."""
    scene = ["--set", "resolution.l0=0.008", "--set", "time.end=0.3", "--set", "snapshots=[]"]
    common = ["-m", "solver", "run", "dambreak", *scene, "--threads", "1", "--quiet"]
    reference = tmp_path / "straight.nc"
    assert main(common[2:] + ["--out", str(reference), "--checkpoint-interval", "0"]) == EXIT_OK
    out = tmp_path / "killed.nc"
    checkpoint = tmp_path / "killed.nc.checkpoint"
    job = subprocess.Popen(
        [sys.executable, *common, "--out", str(out), "--checkpoint-interval", "0.2"],
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while not checkpoint.exists() and job.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert job.poll() is None, "the run ended before its first checkpoint; make it longer"
    time.sleep(0.3)
    os.kill(job.pid, signal.SIGKILL)
    job.wait()
    assert not out.exists()  # no output, truncated or otherwise
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp") and "killed" in p.name]
    assert checkpoint.exists()
    assert main(common[2:] + ["--out", str(out), "--resume"]) == EXIT_OK
    assert not checkpoint.exists()
    with xr.open_dataset(reference) as a, xr.open_dataset(out) as b:
        assert b.attrs["status"] == "completed"
        _identical(a.load(), b.load())


def test_resume_refuses_a_checkpoint_of_another_scene(tmp_path, capsys):
    out = tmp_path / "run.nc"
    sim = Simulation(_tiny())
    with open(f"{out}.checkpoint", "wb") as stream:
        pickle.dump(sim, stream)
    args = ["run", "dambreak", *sum((["--set", s] for s in TINY), []), "--set", "time.end=0.11"]
    assert main([*args, "--out", str(out), "--resume", "--quiet"]) == EXIT_BAD_INPUT
    assert "different scene" in capsys.readouterr().err
    assert not out.exists()


def test_memory_estimate_bounds_the_particle_count():
    scene = load_scene("dambreak")
    particles, fluid = particle_count(scene)
    built = Simulation(scene).kind
    assert len(built) <= particles <= 1.05 * len(built)
    assert fluid >= int((built == 0).sum())


@pytest.mark.parametrize("method", ["original", "subflow", "stabilised"])
def test_memory_estimate_covers_the_measured_peak(method):
    # what numpy allocates during a short run (tracemalloc sees numpy arrays, not numba's
    # internal temporaries) stays below the estimate without its fixed interpreter share
    scene = load_scene(
        "dambreak", ["resolution.l0=0.004", "time.end=0.02", f"method={method}", "snapshots=[]"]
    )
    Simulation(scene).run()  # compile outside the trace
    tracemalloc.start()
    try:
        Simulation(scene).run()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < estimate_bytes(scene) - BASE_BYTES


def test_dam_break_impact_keeps_the_matrix_in_place_and_within_the_memory_target():
    # through the first impact (t = 0.3 s) some rows have no room for their A Z entries
    # (measured: up to 30 at l0 = 5 mm); they must move to the spare tail of the matrix arrays,
    # never send the set-up to a full copy, and the arrays (which only grow, so the end value is
    # the peak) stay under issue 6's 1.5 kB per particle (measured: 0.99 kB)
    scene = load_scene("dambreak", ["resolution.l0=0.005", "time.end=0.45", "snapshots=[]"])
    sim = Simulation(scene)
    sim.run()
    assert sim.method.poisson.most_overflow_rows > 0 and sim.method.poisson.full_copies == 0
    assert array_bytes(sim) / len(sim.kind) < 1500


def test_memory_guard_refuses_before_allocating(capsys, tmp_path):
    scene = load_scene("dambreak", ["resolution.l0=0.00002"])  # about 1e8 particles
    with pytest.raises(MemoryLimitError, match="resolution.l0"):
        Simulation(scene, memory_limit=2**30)
    out = tmp_path / "big.nc"
    code = main(["run", "dambreak", "--set", "resolution.l0=0.00002", "--out", str(out)])
    assert code == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "memory limit" in err[0] and "resolution.l0" in err[0]
    assert not out.exists()
    limited = ["run", "dambreak", "--memory-limit", "50", "--out", str(out), "--quiet"]
    assert main(limited) == EXIT_BAD_INPUT
    assert not out.exists()


def test_unwritable_output_folder_fails_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code = main(["run", "dambreak", "--out", str(blocker / "run.nc"), "--quiet"])
    assert code == EXIT_OUTPUT
    assert "cannot write" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [blocker]


def test_disk_full_leaves_no_partial_file(tmp_path, capsys, monkeypatch):
    def full(self, path, *args, **kwargs):
        with open(path, "wb") as stream:
            stream.write(b"CDF partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    out = tmp_path / "run.nc"
    args = ["run", "dambreak", *sum((["--set", s] for s in TINY), []), "--out", str(out)]
    assert main([*args, "--quiet"]) == EXIT_OUTPUT
    assert "No space left on device" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_output_interval_shorter_than_a_step():
    """Several output samples inside one step share the step's diagnostics (no crash)."""
    scene = load_scene(
        "sloshing_T1.3",
        ["resolution.l0=0.01", "time.end=0.05", "time.output_interval=0.0002", "snapshots=[]"],
    )
    ds = solver.run(scene)
    assert ds.attrs["status"] == "completed"
    assert ds.sizes["time"] == 251
    assert np.isfinite(ds.pressure_iterations[1:]).all()
    assert float(ds.dt.max()) > 0.0002  # the case really has several samples per step


def test_subflow_guard_catches_its_own_blow_up():
    from solver import guards

    kind = np.zeros(3, np.int8)
    velocity = np.zeros((3, 2))
    pressure = np.zeros(3)
    assert guards.check_subflow(velocity, pressure, kind, 10.0, 1e6)[0] == guards.OK
    velocity[1] = [20.0, 0.0]
    assert guards.check_subflow(velocity, pressure, kind, 10.0, 1e6) == (
        guards.SUBFLOW_TOO_FAST,
        1,
    )
    velocity[1] = 0.0
    pressure[2] = -2e6
    assert guards.check_subflow(velocity, pressure, kind, 10.0, 1e6)[0] == guards.SUBFLOW_PRESSURE
    assert guards.pressure_bound(1000.0, 10.0, -9.81, 0.3) == pytest.approx(100e3 * (100 + 2.943))
