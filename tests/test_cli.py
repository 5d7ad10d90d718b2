"""The command line: run round trip, bad input (exit 2, no file), unstable runs (exit 3)."""

import subprocess
import sys

import pytest
import xarray as xr

TINY = [
    "--set",
    "resolution.l0=0.012",
    "--set",
    "time.end=0.03",
    "--set",
    "time.output_interval=0.01",
    "--set",
    "snapshots=[0.02]",
]


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "solver", *args], capture_output=True, text=True, cwd=cwd
    )


def test_run_round_trip(tmp_path):
    out, snaps = tmp_path / "run.nc", tmp_path / "snap.nc"
    result = _cli("run", "dambreak", "--out", str(out), "--particles", str(snaps), "--quiet", *TINY)
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"] == "completed"
        assert ds.attrs["method"] == "original" and ds.attrs["l0"] == 0.012
        for key in ("scene", "scene_json", "solver_version", "steps", "wall_time_s"):
            assert key in ds.attrs
        assert ds.pressure.dims == ("time", "probe")
        assert list(ds.probe.values) == ["P1"]
        for name in ds.variables:
            if name not in ("probe", "gauge"):
                assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
        assert "particle_x" not in ds
        assert ds.sizes["time"] == 4
    with xr.open_dataset(snaps) as sn:
        assert sn.particle_x.dims == ("snapshot", "particle")
        assert sn.particle_pressure.attrs["units"] == "Pa"
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize(
    "override, key",
    [
        ("tank.lenght=0.5", "tank.lenght"),
        ("resolution.l0=-0.001", "resolution.l0"),
        ("resolution.l0=0", "resolution.l0"),
        ("resolution.l0=abc", "resolution.l0"),
        ("time.end=0", "time.end"),
        ("time.cfl=1.5", "time.cfl"),
        ("time.cfl=0", "time.cfl"),
        ("fluid.blocks.0.x1=0.7", "fluid.blocks.0"),
        ("fluid.blocks.0.x1=0.01", "fluid.blocks.0.x1"),
        ("probes.P1.x=0.9", "probes.P1"),
        ("method=exotic", "method"),
        ("gravity=.nan", "gravity"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_file(tmp_path, override, key):
    out = tmp_path / "run.nc"
    result = _cli("run", "dambreak", "--out", str(out), "--quiet", "--set", override)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0], result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists() and not list(tmp_path.iterdir())


def test_missing_scene_file_exits_2(tmp_path):
    result = _cli("run", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "x.nc"))
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1


def test_unstable_run_exits_3_and_keeps_what_it_computed(tmp_path):
    out = tmp_path / "run.nc"
    # a speed bound below the free-fall speed trips the guard once the column has collapsed
    result = _cli(
        "run", "dambreak", "--out", str(out), "--quiet", *TINY, "--set", "guards.max_speed=0.3"
    )
    assert result.returncode == 3, result.stderr
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"].startswith("unstable: a particle exceeded the speed bound at t=")
        assert 1 <= ds.sizes["time"] < 4
        assert float(ds.time[-1]) < 0.03


def test_resume_refuses_an_unreadable_checkpoint_with_one_line(tmp_path):
    out = tmp_path / "run.nc"
    checkpoint = tmp_path / "run.nc.checkpoint"
    checkpoint.write_bytes(b"truncated")
    result = _cli("run", "dambreak", "--out", str(out), "--quiet", "--resume", *TINY)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot be read" in lines[0] and str(checkpoint) in lines[0]
    assert "Traceback" not in result.stderr
    assert not out.exists() and checkpoint.read_bytes() == b"truncated"


def test_without_resume_a_stale_checkpoint_is_overwritten(tmp_path):
    out, snaps = tmp_path / "run.nc", tmp_path / "snap.nc"
    (tmp_path / "run.nc.checkpoint").write_bytes(b"truncated")
    no_snapshots = [*TINY, "--set", "snapshots=[]"]
    result = _cli("run", "dambreak", "--out", str(out), "--particles", str(snaps), *no_snapshots)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc", "snap.nc"]
    with xr.open_dataset(snaps) as sn:  # no snapshot asked for: empty, with the run's attributes
        assert not sn.data_vars and sn.attrs["status"] == "completed"
