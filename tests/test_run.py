"""The one run path (solver.runner.run_to_files): files, checkpoints and its resume rules.

Bit-for-bit claims are made with one numba thread, as in tests/test_reliability.py.
"""

import pickle
import re

import numba
import numpy as np
import pytest
import xarray as xr

import solver.runner
from solver.runner import CheckpointError, OutputError, run_to_files
from solver.scene import load_scene
from solver.simulation import Simulation

TINY = ["resolution.l0=0.02", "time.end=0.1", "time.output_interval=0.005", "snapshots=[]"]


def _scene(*extra):
    return load_scene("dambreak", [*TINY, *extra])


class _Killed(Exception):
    pass


@pytest.fixture
def one_thread():
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(threads)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """The uninterrupted run (one thread), read back from its file."""
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        out = tmp_path_factory.mktemp("straight") / "run.nc"
        run_to_files(_scene(), out, checkpoint_interval=0)
    finally:
        numba.set_num_threads(threads)
    with xr.open_dataset(out) as ds:
        return ds.load()


def _same_as(reference, path):
    with xr.open_dataset(path) as ds:
        assert ds.attrs["status"] == "completed"
        assert set(ds.data_vars) == set(reference.data_vars)
        for name in reference.data_vars:
            np.testing.assert_array_equal(ds[name].values, reference[name].values, err_msg=name)


def _kill_at_checkpoint(monkeypatch, calls):
    """Make the ``calls``-th checkpoint the last thing the run does (as if killed after it)."""
    write = solver.runner.write_checkpoint
    count = {"calls": 0}

    def write_then_die(state, path):
        write(state, path)
        count["calls"] += 1
        if count["calls"] == calls:
            raise _Killed

    monkeypatch.setattr(solver.runner, "write_checkpoint", write_then_die)


def test_killed_run_resumed_is_bit_identical(one_thread, straight, tmp_path, monkeypatch):
    out = tmp_path / "run.nc"
    checkpoint = tmp_path / "run.nc.checkpoint"
    _kill_at_checkpoint(monkeypatch, calls=20)
    with pytest.raises(_Killed):
        run_to_files(_scene(), out, checkpoint_interval=1e-9)
    monkeypatch.undo()
    assert checkpoint.exists() and not out.exists()
    lines = []
    result = run_to_files(_scene(), out, checkpoint_interval=0, log=lines.append)
    assert 0.0 < result.resumed_from < 0.1
    assert f"resuming from {checkpoint} at t = {result.resumed_from:.4f} s" in lines
    assert lines[-1] == f"status: completed; {result.steps} steps"
    assert result.steps == straight.attrs["steps"]
    assert not checkpoint.exists()
    _same_as(straight, out)


def test_without_resume_an_existing_checkpoint_is_ignored(one_thread, straight, tmp_path):
    out = tmp_path / "run.nc"
    other = Simulation(_scene("time.end=0.05"))
    with open(f"{out}.checkpoint", "wb") as stream:
        pickle.dump(other, stream)
    result = run_to_files(_scene(), out, resume=False, checkpoint_interval=0)
    assert result.resumed_from is None
    assert not (tmp_path / "run.nc.checkpoint").exists()
    _same_as(straight, out)


@pytest.mark.parametrize("stale", ["unreadable", "another scene"])
def test_stale_checkpoint_refused(tmp_path, stale):
    out = tmp_path / "run.nc"
    checkpoint = tmp_path / "run.nc.checkpoint"
    if stale == "unreadable":
        checkpoint.write_bytes(b"not a pickle")  # truncated, or of another version
        message = "cannot be read"
    else:
        with open(checkpoint, "wb") as stream:
            pickle.dump(Simulation(_scene("time.end=0.05")), stream)
        message = "holds a run of a different scene (name 'dambreak')"
    before = checkpoint.read_bytes()
    with pytest.raises(CheckpointError, match=re.escape(message)) as raised:
        run_to_files(_scene(), out, stale_checkpoint="refuse")
    assert str(checkpoint) in str(raised.value) and len(str(raised.value).splitlines()) == 1
    assert checkpoint.read_bytes() == before  # left alone
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc.checkpoint"]


@pytest.mark.parametrize("stale", ["unreadable", "another scene"])
def test_stale_checkpoint_restarted(one_thread, straight, tmp_path, stale):
    out = tmp_path / "run.nc"
    checkpoint = tmp_path / "run.nc.checkpoint"
    if stale == "unreadable":
        checkpoint.write_bytes(b"not a pickle")
        expected = f"checkpoint {checkpoint} unreadable ("
    else:
        with open(checkpoint, "wb") as stream:
            pickle.dump(Simulation(_scene("time.end=0.05")), stream)
        expected = f"checkpoint {checkpoint} holds another scene; starting afresh"
    lines = []
    result = run_to_files(
        _scene(), out, stale_checkpoint="restart", checkpoint_interval=0, log=lines.append
    )
    assert result.resumed_from is None
    assert any(line.startswith(expected) for line in lines), lines
    assert not any(line.startswith("resuming") for line in lines)
    assert not checkpoint.exists()
    _same_as(straight, out)


def test_files_with_and_without_a_particles_file(tmp_path):
    with_snapshot = _scene("snapshots=[0.05]")
    alone = tmp_path / "alone.nc"
    run_to_files(with_snapshot, alone, checkpoint_interval=0)
    with xr.open_dataset(alone) as ds:
        assert "particle_x" in ds and "pressure" in ds
    series, snapshots = tmp_path / "series.nc", tmp_path / "snapshots.nc"
    result = run_to_files(with_snapshot, series, snapshots, checkpoint_interval=0)
    assert result.written == (snapshots, series)
    with xr.open_dataset(series) as ds, xr.open_dataset(snapshots) as sn:
        assert "particle_x" not in ds and sn.particle_x.dims == ("snapshot", "particle")
        assert sn.attrs["scene_json"] == ds.attrs["scene_json"]
    # no snapshot asked for: the particles file still exists, empty, with the run's attributes
    empty = tmp_path / "empty.nc"
    run_to_files(_scene("snapshots=[]"), tmp_path / "run.nc", empty, checkpoint_interval=0)
    with xr.open_dataset(empty) as sn:
        assert not sn.data_vars and sn.attrs["status"] == "completed"
    assert not list(tmp_path.glob("*.checkpoint")) and not list(tmp_path.glob("*.tmp"))


def test_unwritable_folder_fails_before_the_run(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OutputError, match="cannot write") as raised:
        run_to_files(_scene(), blocker / "run.nc")
    assert raised.value.after_run is False
    with pytest.raises(ValueError, match="checkpoint_interval"):
        run_to_files(_scene(), tmp_path / "run.nc", checkpoint_interval=-1.0)
    with pytest.raises(ValueError, match="stale_checkpoint"):
        run_to_files(_scene(), tmp_path / "run.nc", stale_checkpoint="ignore")
