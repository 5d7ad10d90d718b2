"""One run path: a resolved scene to netCDF files, with checkpoints and resume.

:func:`run_to_files` is what ``python -m solver run`` (:mod:`solver.cli`) and the study
workflow's solver job (``workflow/scripts/simulate.py``) both call; neither orchestrates a run
itself.  It knows nothing of either caller: the command line maps its exceptions to exit codes,
the workflow lets them fail the job.
"""

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numba
import xarray as xr

from solver.output import read_checkpoint, split_snapshots, write_checkpoint, write_netcdf
from solver.scene import scene_json
from solver.schema import ConfigError
from solver.simulation import Simulation

#: what :func:`run_to_files` does with a checkpoint it cannot resume from
STALE_CHECKPOINT_RULES = ("refuse", "restart")


class CheckpointError(ConfigError):
    """A checkpoint refused under ``stale_checkpoint="refuse"``: unreadable or of another scene."""


class OutputError(OSError):
    """An output cannot be written; ``after_run`` is True when the run had been computed (the
    disk filled while writing), False when the check before the run found the folder unwritable."""

    def __init__(self, message, after_run):
        super().__init__(message)
        self.after_run = after_run


@dataclass(frozen=True)
class RunResult:
    """What :func:`run_to_files` computed and wrote."""

    dataset: xr.Dataset  #: the whole run: time series and, if any, the particle snapshots
    series: xr.Dataset  #: the time series alone (what ``out`` holds when ``particles`` is given)
    status: str  #: ``completed`` or ``unstable: <reason> at t=<s>``
    steps: int
    resumed_from: float | None  #: model time of the checkpoint resumed from; None: from t = 0
    written: tuple[Path, ...]  #: the netCDF files written, in order


def _check_writable(path):
    """Create the folder of ``path`` and a scratch file in it: fail before the run, not after."""
    folder = Path(path).parent
    folder.mkdir(parents=True, exist_ok=True)
    fd, scratch = tempfile.mkstemp(prefix=".write-test.", dir=folder)
    os.close(fd)
    os.unlink(scratch)


def _resumable(checkpoint, scene, stale_checkpoint, log):
    """The state held by ``checkpoint`` if a run of ``scene`` can resume from it, else None."""
    try:
        state = read_checkpoint(checkpoint)
        held = scene_json(state.scene)
    except Exception as error:  # truncated, or pickled by another version of the solver
        if stale_checkpoint == "refuse":
            raise CheckpointError(f"{checkpoint} cannot be read ({error})") from None
        log(f"checkpoint {checkpoint} unreadable ({error}); starting afresh")
        return None
    if held != scene_json(scene):
        if stale_checkpoint == "refuse":
            raise CheckpointError(
                f"{checkpoint} holds a run of a different scene (name {state.scene['name']!r})"
            )
        log(f"checkpoint {checkpoint} holds another scene; starting afresh")
        return None
    log(f"resuming from {checkpoint} at t = {state.loop.t:.4f} s")
    return state


def run_to_files(
    scene,
    out,
    particles=None,
    *,
    checkpoint=None,
    checkpoint_interval=60.0,
    resume=True,
    stale_checkpoint="refuse",
    memory_limit=None,
    threads=None,
    progress=None,
    log=None,
):
    """Run a resolved ``scene`` (:func:`solver.scene.load_scene`) and write its netCDF files.

    Files: with ``particles`` the particle snapshots go there and the time series to ``out``
    (an empty dataset with the run's attributes when the scene asks for no snapshot, so that
    both files always exist); without it ``out`` holds everything.  Each file is written
    atomically (:func:`solver.output.write_netcdf`); the folders are checked for writing before
    the run starts.

    Checkpoints: every ``checkpoint_interval`` seconds of wall time (0: never) the whole state is
    pickled atomically to ``checkpoint`` (default ``OUT.checkpoint``); it is removed once the
    files are written, and kept when the run is killed or a write fails.

    Resume rules (one set for every caller): with ``resume`` (the default) a run continues from
    ``checkpoint`` when that file exists, can be read and holds the same scene (equal
    :func:`solver.scene.scene_json`), and the result is bit for bit that of an uninterrupted run
    with the same number of threads.  A checkpoint that cannot be read (truncated, or written by
    another version) or that holds another scene is *stale*: ``stale_checkpoint="refuse"``
    (the default; the command line's ``--resume``) raises :class:`CheckpointError` before
    anything is computed and leaves the file alone, ``"restart"`` (the workflow, where a changed
    scene means Snakemake reruns the job) logs why and starts afresh, overwriting it at the first
    checkpoint.  Without ``resume`` an existing checkpoint is ignored and overwritten.

    ``memory_limit`` (bytes; None: what the machine has free) refuses a scene that would not fit
    with :class:`solver.cost.MemoryLimitError` (a fresh start only).  ``threads`` sets numba's
    thread count (capped at ``NUMBA_NUM_THREADS``; None or 0: leave it).  ``progress`` is passed to
    :meth:`solver.simulation.Simulation.run`; ``log(line)`` receives one line per decision
    (threads, resume or not, the final status).

    Raises :class:`solver.schema.ConfigError` (bad scene, memory, a refused checkpoint),
    :class:`OutputError` (an unwritable folder before the run, a failed write after it) and
    ``ValueError`` for a negative ``checkpoint_interval``.  Returns a :class:`RunResult`.
    """
    if not checkpoint_interval >= 0:  # NaN too
        raise ValueError(f"checkpoint_interval = {checkpoint_interval} is not allowed: >= 0")
    if stale_checkpoint not in STALE_CHECKPOINT_RULES:
        raise ValueError(
            f"stale_checkpoint = {stale_checkpoint!r} is not allowed: one of "
            f"{', '.join(STALE_CHECKPOINT_RULES)}"
        )
    log = log or (lambda line: None)
    checkpoint = Path(checkpoint or f"{out}.checkpoint")
    for target in [out, particles, checkpoint]:
        if target is None:
            continue
        try:
            _check_writable(target)
        except OSError as error:
            raise OutputError(f"cannot write {target}: {error}", after_run=False) from error

    if threads:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    log(f"numba threads {numba.get_num_threads()}")

    state = None
    if resume and checkpoint.exists():
        state = _resumable(checkpoint, scene, stale_checkpoint, log)
    resumed_from = None if state is None else float(state.loop.t)
    if state is None:
        state = Simulation(scene, memory_limit=memory_limit)
    recorder = state.run(
        progress=progress,
        checkpoint=(lambda sim: write_checkpoint(sim, checkpoint))
        if checkpoint_interval > 0
        else None,
        checkpoint_interval=checkpoint_interval,
    )
    dataset = recorder.to_dataset()
    series, snapshots = split_snapshots(dataset)
    if particles is None:
        files = [(dataset, Path(out))]
    else:
        if snapshots is None:  # no snapshot asked for: an empty file with the attributes
            snapshots = xr.Dataset(attrs=dict(series.attrs))
        files = [(snapshots, Path(particles)), (series, Path(out))]
    try:
        for ds, path in files:
            write_netcdf(ds, path)
    except OSError as error:
        raise OutputError(f"cannot write the output: {error}", after_run=True) from error
    checkpoint.unlink(missing_ok=True)
    status, steps = dataset.attrs["status"], int(dataset.attrs["steps"])
    log(f"status: {status}; {steps} steps")
    return RunResult(
        dataset=dataset,
        series=series,
        status=status,
        steps=steps,
        resumed_from=resumed_from,
        written=tuple(path for _, path in files),
    )
