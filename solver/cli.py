"""Command line: ``python -m solver run SCENE --out RUN.nc``, ``python -m solver bench`` and
``python -m solver export FILE (--vtk DIR | --csv FILE)``.

Exit codes: 0 completed, 2 bad input (one line on stderr naming the key, the value and what is
allowed; no output file; a scene that would not fit the memory limit counts as bad input), 3 the
run went unstable (everything computed up to then is written, ``status`` says why and when),
4 the output could not be written (unwritable folder, disk full: one line on stderr, no partial
file left behind).

Checkpoints: ``run`` pickles its whole state every ``--checkpoint-interval`` seconds of wall time
(default 60; 0 = never) to ``--checkpoint`` (default ``OUT.checkpoint``), atomically (temporary
file and rename).  ``--resume`` continues from that file when it exists (and starts afresh when
it does not); the result is bit for bit the one of an uninterrupted run with the same number of
threads.  A checkpoint that cannot be read or holds another scene is refused (exit 2).  The
checkpoint is removed once the outputs are written.  The run itself, its files and these resume
rules are :func:`solver.runner.run_to_files`, which the study workflow calls too.

``export`` (:mod:`solver.export`): a particles file's snapshots as VTK (``--vtk DIR``), or a
run's probe series as CSV (``--csv FILE``); exit 2 for bad input (a missing file, not a run,
nothing to export, neither or both options), 4 when the output cannot be written, with one line
on stderr and no output left either way.
"""

import argparse
import sys

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3
EXIT_OUTPUT = 4


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _progress(t, t_end, steps, elapsed):
    rate = steps / elapsed if elapsed > 0 else 0.0
    eta = elapsed * (t_end - t) / t if t > 0 else float("inf")
    print(
        f"\rt = {t:8.4f} / {t_end:.4f} s   {steps:8d} steps   {rate:7.1f} steps/s   "
        f"ETA {eta:7.0f} s",
        end="",
        file=sys.stderr,
        flush=True,
    )


def _run(args):
    from solver.runner import CheckpointError, OutputError, run_to_files
    from solver.scene import load_scene
    from solver.schema import ConfigError

    try:
        scene = load_scene(args.scene, args.set or [])
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.checkpoint_interval < 0 or args.checkpoint_interval != args.checkpoint_interval:
        print(
            f"error: --checkpoint-interval = {args.checkpoint_interval} is not allowed: "
            "seconds >= 0 (0 = no checkpoints)",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    try:
        result = run_to_files(
            scene,
            args.out,
            args.particles,
            checkpoint=args.checkpoint,
            checkpoint_interval=args.checkpoint_interval,
            resume=args.resume,
            stale_checkpoint="refuse",
            memory_limit=None if args.memory_limit is None else args.memory_limit * 2**20,
            threads=args.threads,
            progress=None if args.quiet else _progress,
        )
    except CheckpointError as error:
        print(f"error: --resume: {error}; remove it or run without --resume", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OutputError as error:
        if error.after_run and not args.quiet:
            print(file=sys.stderr)  # end the progress line
        print(f"error: {error}", file=sys.stderr)
        return EXIT_OUTPUT
    if not args.quiet:
        print(file=sys.stderr)  # end the progress line
    status = result.status
    if not args.quiet or status != "completed":
        print(
            f"{scene['name']} ({scene['method']}, l0 = {scene['resolution']['l0']} m): {status}; "
            f"{result.steps} steps in {result.dataset.attrs['wall_time_s']:.1f} s -> {args.out}",
            file=sys.stderr,
        )
    return EXIT_OK if status == "completed" else EXIT_UNSTABLE


def _bench(args):
    from solver import bench

    return bench.main(args)


def _export(args):
    from solver.export import ExportError, write_csv, write_vtk

    if args.vtk is None and args.csv is None:
        print("error: export needs --vtk DIR or --csv FILE", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.vtk is not None and args.csv is not None:
        print("error: export takes --vtk DIR or --csv FILE, not both", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        if args.vtk is not None:
            written = write_vtk(args.file, args.vtk)
            summary = f"{len(written) - 1} snapshot files and {written[-1]}"
        else:
            summary = str(write_csv(args.file, args.csv))
    except ExportError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:
        print(f"error: cannot write the export: {error}", file=sys.stderr)
        return EXIT_OUTPUT
    if not args.quiet:
        print(f"{args.file} -> {summary}", file=sys.stderr)
    return EXIT_OK


def main(argv=None):
    from solver.pressure import SOLVERS

    parser = _Parser(prog="python -m solver", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scene and write its netCDF output")
    run.add_argument("scene", help="scene YAML file or built-in scene name (data/scenes/)")
    run.add_argument("--out", required=True, help="output netCDF file (probe series)")
    run.add_argument("--particles", help="netCDF file for the particle snapshots")
    run.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a scene key (repeatable)"
    )
    run.add_argument("--threads", type=int, help="numba threads (default: all)")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.add_argument("--checkpoint", help="checkpoint file (default: OUT.checkpoint)")
    run.add_argument(
        "--checkpoint-interval",
        type=float,
        default=60.0,
        metavar="SECONDS",
        help="wall time between checkpoints (default 60; 0 = none)",
    )
    run.add_argument("--resume", action="store_true", help="continue from the checkpoint")
    run.add_argument(
        "--memory-limit",
        type=float,
        metavar="MIB",
        help="refuse scenes estimated to need more (default: the memory the machine has free)",
    )
    run.set_defaults(func=_run)
    bench = sub.add_parser("bench", help="particle-steps per second and time breakdown")
    bench.add_argument("--json", action="store_true", help="one JSON record per line")
    bench.add_argument("--quick", action="store_true", help="fewer, coarser cases")
    bench.add_argument("--threads", type=int, help="only this thread count (default: 1 and 2)")
    bench.add_argument("--repeats", type=int, help="runs per case (default 3, --quick 2)")
    bench.add_argument("--solver", choices=sorted(SOLVERS), help="pressure_solver.method")
    bench.add_argument(
        "--interleave",
        action="store_true",
        help="take the methods' runs in turn (compare their costs on one machine state)",
    )
    bench.add_argument(
        "--solvers",
        action="store_true",
        help="compare the pressure solvers and tolerances instead (dam break)",
    )
    bench.add_argument(
        "--products",
        action="store_true",
        help="ns per matrix entry of the pressure solve's product on a violent state instead",
    )
    bench.add_argument(
        "--kernels",
        action="store_true",
        help="a violent step's time per compiled kernel and its calls per step instead",
    )
    bench.set_defaults(func=_bench)
    export = sub.add_parser(
        "export", help="snapshots as VTK for ParaView, or probe series as CSV (solver.export)"
    )
    export.add_argument("file", help="RUN_particles.nc (for --vtk) or RUN.nc (for --csv)")
    export.add_argument(
        "--vtk", metavar="DIR", help="write one .vtu per snapshot and a .pvd collection into DIR"
    )
    export.add_argument("--csv", metavar="FILE", help="write the probe series to FILE")
    export.add_argument("--quiet", action="store_true", help="no summary line")
    export.set_defaults(func=_export)
    args = parser.parse_args(argv)
    return args.func(args)
