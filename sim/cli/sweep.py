"""The ``thymio-fsm sweep`` command: argument checks, progress, the files it writes."""
from __future__ import annotations

import json
import os
import re
import sys
import time

from thymio_fsm.toolkit import EXIT_OK, write_via_temp
from thymio_fsm.errors import UsageError

from sim.cli.common import positive


def cmd_sweep(args) -> int:
    from sim.studies.sweep import Sweep, SweepError, check, parse_param, plot, run_sweep, summarise, write_rows
    try:
        params = [parse_param(p) for p in args.param]
        names = [n for n, _ in params]
        if len(set(names)) != len(names):
            raise SweepError(f"--param {sorted(n for n in names if names.count(n) > 1)[0]} is given twice; "
                             "give each param once, with all its values")
        if not params:
            raise SweepError("give at least one --param NAME=START:STOP:COUNT (or NAME=V1,V2,...)")
        from thymio_fsm.toolkit import parse_sets
        sweep = Sweep(os.path.abspath(args.machine), tuple((n, tuple(v)) for n, v in params), args.runs, args.laps,
                      args.track, args.robot, args.chunk, tuple(parse_sets(args.set).items()))
        check(sweep)
    except SweepError as exc:
        raise UsageError(str(exc)) from None
    if args.scheduler not in ("local", "synchronous", "serial"):
        scheme = re.match(r"([a-z0-9+]+)://", args.scheduler)
        if scheme and scheme.group(1) != "tcp":
            # tls:// needs certificates this command is not given, inproc:// reaches only this process's
            # schedulers and ucx:// an extra driver: each failed deep inside Dask's connect
            raise UsageError(f"--scheduler {args.scheduler!r}: this command connects to a Dask scheduler "
                  f"over tcp:// only, not {scheme.group(1)}://; give tcp://HOST:PORT (from 'dask scheduler'), or "
                  "local, synchronous or serial")
        if not re.fullmatch(r"tcp://[^\s/:]+(:\d{1,5})?|[^\s/:]+:\d{1,5}", args.scheduler):
            raise UsageError(f"--scheduler {args.scheduler!r}: expected local, synchronous, serial or a "
                  "Dask scheduler address such as tcp://10.0.0.2:8786")
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError("--scheduler ADDRESS needs Dask distributed: pip install -e '.[sweep]'")
    elif args.scheduler != "serial":
        try:
            import dask  # noqa: F401
            if args.scheduler == "local":
                import distributed  # noqa: F401
        except ImportError:
            raise UsageError("the sweep runs on Dask, which is not installed: pip install -e '.[sweep]' "
                  "(or --scheduler serial to run without it)")
    os.makedirs(args.out, exist_ok=True)
    chunks = sweep.chunks()
    bar = None
    if not args.json and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=len(chunks), unit="chunk", desc="sweep", leave=False, file=sys.stderr)
    t0 = time.perf_counter()
    try:
        rows = run_sweep(sweep, args.out, args.scheduler, args.workers, progress=bar.update if bar else None,
                         warn=lambda message: print(f"thymio-fsm: warning: {message}", file=sys.stderr))
    except (OSError, TimeoutError) as exc:
        if args.scheduler in ("local", "synchronous", "serial"):
            raise
        raise UsageError(f"cannot reach the Dask scheduler at {args.scheduler} ({exc}); start one with "
              "'dask scheduler' and workers with 'dask worker ADDRESS', or leave --scheduler out to run here. "
              f"Finished chunks are kept in {os.path.join(args.out, 'chunks')}") from None
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    summary = summarise(sweep, rows)
    written = write_rows(rows, args.out)
    png = os.path.join(args.out, "sweep.png")
    if len(sweep.params) <= 2:  # a line for one param, a heatmap for two; no plot for more
        write_via_temp(png, lambda tmp: plot(sweep, summary, tmp))
        written.append(png)
    if args.json:
        print(json.dumps({"wall_s": wall, "points": summary}))
        return EXIT_OK
    names = [n for n, _ in sweep.params]
    print(f"{os.path.basename(args.machine)} on {args.track} with {args.robot}: {len(summary)} points x "
          f"{args.runs} runs x {args.laps} laps, {len(chunks)} chunks, {wall:.1f} s ({args.scheduler})")
    print("  ".join(f"{n:>12}" for n in names) + f"  {'good laps':>10}  95 % interval")
    for s in summary:
        print("  ".join(f"{s[n]:>12.4g}" for n in names) + f"  {100 * s['good_fraction']:>9.0f}%"
              f"  [{100 * s['low']:.0f}, {100 * s['high']:.0f}]")
    print("wrote " + ", ".join(written))
    return EXIT_OK


def register_sweep(sub) -> None:
    p = sub.add_parser("sweep", help="good laps over a grid of machine params x seeds, on Dask", description=
                       "Run MACHINE over every combination of the --param values, R seeds each, through the batch "
                       "simulator in chunks, on Dask (a LocalCluster here by default, or --scheduler ADDRESS). "
                       "Finished chunks are kept in DIR/chunks: run the same command again to resume. Writes "
                       "DIR/runs.csv (and runs.parquet with pyarrow) and DIR/sweep.png.")
    p.add_argument("machine", metavar="MACHINE")
    p.add_argument("--param", action="append", default=[], metavar="NAME=SPEC",
                   help="NAME=START:STOP:COUNT or NAME=V1,V2,... in SI units (repeatable; the grid is their product)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a param or colour of every run (repeatable), as run's --set")
    p.add_argument("--runs", type=positive(int, 100_000), default=20, help="seeds per grid point (default 20)")
    p.add_argument("--laps", type=positive(int, 10_000), default=10, help="laps per run (default 10)")
    p.add_argument("--track", default="square", help="track (default square)")
    p.add_argument("--robot", default="thymio2", help="robot profile (default thymio2)")
    p.add_argument("--out", default="sweep", help="folder for the chunks, runs.csv and sweep.png (default ./sweep)")
    p.add_argument("--scheduler", default="local",
                   help="local (a LocalCluster, default), synchronous (Dask in this process), serial (no Dask), "
                        "or a Dask scheduler address such as tcp://10.0.0.2:8786")
    p.add_argument("--workers", type=positive(int, 256), default=os.cpu_count() or 1,
                   help="LocalCluster worker processes (default: the CPU count)")
    p.add_argument("--chunk", type=positive(int, 100_000), default=64, help="robots per batch (default 64)")
    p.add_argument("--json", action="store_true", help="print the per-point summary as JSON")
    p.set_defaults(func=cmd_sweep)


__all__ = ["register_sweep", "cmd_sweep"]
