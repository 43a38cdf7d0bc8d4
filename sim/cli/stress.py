"""``thymio-fsm stress``: the command's arguments, its checks and the files it writes (the runs are
sim/studies/stress.py's, the report sim/studies/stress_report.py's)."""
from __future__ import annotations

import os
import sys

from thymio_fsm.toolkit import EXIT_CHECK_FAILED, atomic_write, write_via_temp
from thymio_fsm.errors import UsageError

from sim.cli.common import BATCH_BYTES_PER_ROBOT, MAX_RUN_BYTES, positive, simulator


def cmd_stress(args) -> int:
    import json
    import platform
    import time

    from thymio_fsm.toolkit import parse_sets

    from sim.studies import stress
    from sim.studies import stress_report
    from sim.studies.stress_cases import ALL, for_machine

    raw = os.path.join(args.out, "stress.json")
    if args.replot:  # re-render stress.md and stress.png from the measurements of the last run
        from sim.studies.stress_json import read_stress_json
        saved = read_stress_json(raw)
        results, wall = saved["results"], saved["wall_s"]
        args.runs, args.laps, args.jobs = saved["runs"], saved["laps"], saved["jobs"]
        args.track = saved.get("track", "square")
        args.sim = saved.get("sim", "kinematic")
        args.machine, sets = saved.get("machine"), saved.get("sets", {})
        titles = saved.get("titles", {})
    else:
        sets = parse_sets(args.set)
        cases = ALL
        if args.machine:  # the cases that apply to a user's machine, in square_track's place
            cases, left_out = for_machine(ALL, args.machine, stress.MACHINES_DIR)
            for why in left_out:
                print(f"thymio-fsm: note: left out {why}", file=sys.stderr)
            if not cases:
                raise UsageError(f"no stress case applies to {args.machine}: the cases stress square_track "
                      "and its exit_speed and turn_angle")
        titles = {c.key: c.title for c in cases}
        biggest = max(sum(1 for c in cases if c.machine == m and c.track == tr) for m, tr in
                      {(c.machine, c.track) for c in cases}) * args.runs
        need = biggest * BATCH_BYTES_PER_ROBOT
        if need > MAX_RUN_BYTES:
            raise UsageError(f"--runs {args.runs} puts {biggest:,} robots in one batch (~{need / 1024 ** 3:.1f} "
                  f"GiB), more than {MAX_RUN_BYTES / 1024 ** 3:.0f} GiB; use at most "
                  f"{args.runs * MAX_RUN_BYTES // need} runs")
        os.makedirs(args.out, exist_ok=True)
        if not os.access(args.out, os.W_OK):
            raise OSError(13, "folder is not writable", args.out)
        for warning in stress.check_worlds(cases, args.track, sets=sets):
            print(f"thymio-fsm: warning: {warning}", file=sys.stderr)
        t0 = time.perf_counter()
        if args.sim == "enki":  # Enki has its own sensor: one column, the exact profile's machines in Enki
            simulator(args)  # the install line, where Enki is missing
            results = stress.run_all(args.runs, args.laps, args.jobs, cases, progress=not args.json and sys.stderr.isatty(),
                                     track=args.track, profiles=("exact",), world="enki", sets=sets)
            results = {"enki_world": results["exact"]}
        else:
            results = stress.run_all(args.runs, args.laps, args.jobs, cases,
                                     progress=not args.json and sys.stderr.isatty(), track=args.track, sets=sets)
        wall = time.perf_counter() - t0
        with atomic_write(raw) as fh:
            json.dump({"runs": args.runs, "laps": args.laps, "jobs": args.jobs, "track": args.track, "wall_s": wall,
                       "sim": args.sim, "machine": args.machine, "sets": sets, "titles": titles,
                       "cases": [c.key for c in cases], "results": results}, fh)
    table = stress_report.rows(results, titles)
    command = ("thymio-fsm stress" + (f" {args.machine}" if args.machine else "")
               + f" --runs {args.runs} --laps {args.laps} --jobs {args.jobs}"
               + (f" --track {args.track}" if args.track != "square" else "")
               + "".join(f" --set {k}={v}" for k, v in sets.items())
               + (" --sim enki" if args.sim == "enki" else "") + f" --out {args.out}")
    machine = f"{platform.machine()} {os.cpu_count()}-core, Python {platform.python_version()}"
    write_via_temp(os.path.join(args.out, "stress.md"), lambda tmp: stress_report.write_md(
        results, table, tmp, command, args.runs, args.laps, wall, machine))
    write_via_temp(os.path.join(args.out, "stress.png"), lambda tmp: stress_report.write_png(results, tmp))
    if args.json:
        print(json.dumps(table))
    else:
        print(stress_report.table_text(table, list(results)))
        print(f"\n{wall:.0f} s; wrote {os.path.join(args.out, 'stress.md')} and {os.path.join(args.out, 'stress.png')}")
    failed = [r["case"] for r in table for p in results if not r[p]["pass"]]
    return EXIT_CHECK_FAILED if failed else 0


def register_stress(sub) -> None:
    from sim.studies.stress import PROFILES  # the help counts and names them: it said two when there were three
    p = sub.add_parser("stress", help="reproduce the report's stress tests, and go beyond them", description=
                       f"Run every case of the report's stress tests (and ours) over R seeds under {len(PROFILES)} "
                       f"robot profiles ({', '.join(f'{k}: {v}' for k, v in PROFILES.items())}); print the table; "
                       "write DIR/stress.md, DIR/stress.png and DIR/stress.json.")
    p.add_argument("machine", metavar="MACHINE", nargs="?", default=None,
                   help="stress this machine in square_track's place: the cases that run square_track, and "
                        "Test 1's and Test 2's params (default: the report's machines, every case)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a param or colour of the lane cases' machines (repeatable), as run's --set; "
                        "give a --track's colours this way")
    p.add_argument("--runs", type=positive(int, 10_000), default=20, help="seeds per case (default 20)")
    p.add_argument("--laps", type=positive(int, 10_000), default=20, help="laps per run (default 20)")
    p.add_argument("--jobs", type=positive(int, 256), default=os.cpu_count() or 1, help="worker processes")
    p.add_argument("--track", default="square",
                   help="lane track for the square_track cases (default square; the line cases keep their paths)")
    p.add_argument("--out", default="stress", help="folder for stress.json, .md and .png (default ./stress; "
                                                  "the committed results were made with --out docs)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.add_argument("--replot", action="store_true", help="re-render DIR/stress.md and .png from DIR/stress.json")
    p.add_argument("--sim", choices=("kinematic", "enki"), default="kinematic",
                   help="kinematic: the three profiles here (default); enki: every run in real Enki, one at a time "
                        "(Debian's python3-enki2), with the exact profile's machines and tracks")
    p.set_defaults(func=cmd_stress, noise=1.0, actuation_delay=None)


__all__ = ["cmd_stress", "register_stress"]
