"""Command line: ``python -m solver run SCENE --out RUN.nc`` and ``python -m solver bench``.

Exit codes: 0 completed, 2 bad input (one line on stderr naming the key, the value and what is
allowed; no output file), 3 the run went unstable (everything computed up to then is written,
``status`` says why and when).
"""

import argparse
import sys

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3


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
    from solver.output import split_snapshots, write_netcdf
    from solver.scene import load_scene
    from solver.schema import ConfigError

    try:
        scene = load_scene(args.scene, args.set or [])
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.threads:
        import numba

        numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    from solver.simulation import run

    ds = run(scene, progress=None if args.quiet else _progress)
    if not args.quiet:
        print(file=sys.stderr)
    series, snapshots = split_snapshots(ds)
    if snapshots is not None and args.particles:
        write_netcdf(snapshots, args.particles)
        write_netcdf(series, args.out)
    else:
        write_netcdf(ds, args.out)
    status = ds.attrs["status"]
    if not args.quiet or status != "completed":
        print(
            f"{scene['name']} ({scene['method']}, l0 = {scene['resolution']['l0']} m): {status}; "
            f"{ds.attrs['steps']} steps in {ds.attrs['wall_time_s']:.1f} s -> {args.out}",
            file=sys.stderr,
        )
    return EXIT_OK if status == "completed" else EXIT_UNSTABLE


def _bench(args):
    from solver import bench

    return bench.main(args)


def main(argv=None):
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
    run.set_defaults(func=_run)
    bench = sub.add_parser("bench", help="particle-steps per second and time breakdown")
    bench.add_argument("--json", action="store_true", help="one JSON record per line")
    bench.add_argument("--quick", action="store_true", help="fewer, coarser cases")
    bench.add_argument("--threads", type=int, help="numba threads (default: all)")
    bench.set_defaults(func=_bench)
    args = parser.parse_args(argv)
    return args.func(args)
