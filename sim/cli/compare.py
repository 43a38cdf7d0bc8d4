"""The ``thymio-fsm compare`` command: two runs from traces or machines, side by side (sim/studies/compare.py)."""
from __future__ import annotations

import json
import sys

from thymio_fsm.toolkit import number, output_file, write_via_temp

from sim.cli.common import parse_start, positive


def _is_trace(path: str) -> bool:
    return path.lower().endswith(".csv")


def _config(meta: dict | None, args):
    from sim.engine.run import SimConfig
    c = (meta or {}).get("config") or {}
    return SimConfig(control_rate=c.get("control_rate", args.control_rate), motor_lag=c.get("motor_lag", 0),
                     noise=c.get("noise", 1.0), actuation_delay=c.get("actuation_delay"), walls=c.get("walls", False))


def _trace_side(path: str, args):
    from thymio_fsm.trace_meta import read_meta

    from sim.studies.compare import Side, judged
    from sim.world.robot import load_robot
    from sim.engine.traceio import read_trace
    from sim.world.track import load_track
    from thymio_fsm.errors import DefinitionError, Location, Problem
    from thymio_fsm.traces import read_trace as check_trace
    meta = read_meta(path)
    check_trace(path)  # every row and column checked, a bad one named at path:line:col
    try:
        trace = read_trace(path)
    except (KeyError, ValueError):  # the checked trace has no true pose (a robot's log)
        raise DefinitionError([Problem(Location(path, 1, 1), "compare draws and judges the true path: the trace "
                                       "needs x, y and yaw columns, as 'thymio-fsm run --trace' writes them")]) from None
    track = load_track(args.track or (meta or {}).get("track", "square"))
    robot = load_robot((meta or {}).get("robot", args.robot))
    run = judged(track, trace, robot, (meta or {}).get("seed", 0), (meta or {}).get("start"), _config(meta, args))
    run.summary["simulator"] = "Enki" if (meta or {}).get("sim") == "enki" else "kinematic"
    name = (meta or {}).get("machine_name")
    return Side(f"{path}" + (f" ({name})" if name else ""), run), meta


def _machine_side(path: str, args, meta: dict | None):
    """A machine's run: under a trace's recorded conditions (``meta``), else the command's options."""
    import thymio_fsm
    from thymio_fsm.toolkit import parse_sets

    from sim.cli.common import check_run_size, default_max_time
    from sim.engine.run import for_robot
    from sim.studies.compare import Side
    from sim.world.robot import load_robot
    from sim.world.track import load_track
    m = meta or {}
    sets = parse_sets(args.set)
    plain = thymio_fsm.load_spec(path)
    names = set(plain.params) | set(plain.colours)
    recorded = {k: v for k, v in m.get("overrides", {}).items() if k in names and k not in sets}
    ctrl = thymio_fsm.load(path, {**recorded, **sets})
    track = load_track(args.track or m.get("track", "square"))
    robot = load_robot(m.get("robot", args.robot))
    laps = m["laps"] if "laps" in m else (args.laps if args.laps is not None else (10 if track.can_count_laps else None))
    max_time = m.get("max_time") or args.max_time or default_max_time(track, laps)
    config = _config(meta, args)
    check_run_size(max_time, for_robot(config, robot, ctrl.spec.rate).control_rate)
    start = tuple(m["start"]) if "start" in m else args.start
    if m.get("sim") == "enki":
        from sim.engine.enki import simulate_enki as simulate
    else:
        from sim.engine.run import simulate
    run = simulate(ctrl, track, robot, seed=m.get("seed", args.seed), start=start, laps=laps, max_time=max_time,
                   config=config)
    return Side(f"{path} ({ctrl.spec.name})", run), ctrl


def cmd_compare(args) -> int:
    from sim.studies.compare import describe, lap_table, other_path, parting, plot
    a_trace, b_trace = _is_trace(args.a), _is_trace(args.b)
    if a_trace:
        a, meta = _trace_side(args.a, args)
    if b_trace:
        b, meta_b = _trace_side(args.b, args)
        if not a_trace:
            meta = meta_b
    if a_trace and not b_trace:
        if meta is None:
            print(f"thymio-fsm: warning: {args.a} has no sidecar ({args.a}.json): {args.b} runs with seed "
                  f"{args.seed} from the trace's first pose, on --track {args.track or 'square'}", file=sys.stderr)
            meta = {"start": [float(a.run.trace.x[0]), float(a.run.trace.y[0]), float(a.run.trace.yaw[0])],
                    "seed": args.seed, "max_time": float(a.run.trace.t[-1])}
        b, _ = _machine_side(args.b, args, meta)
    elif b_trace and not a_trace:
        a, _ = _machine_side(args.a, args, meta)
    elif not a_trace and not b_trace:
        a, _ = _machine_side(args.a, args, None)
        b, _ = _machine_side(args.b, args, None)
    if a.run.track.name != b.run.track.name:
        print(f"thymio-fsm: warning: A ran on {a.run.track.name!r} and B on {b.run.track.name!r}; both are drawn "
              f"on A's", file=sys.stderr)
    p = parting(a.run.trace, b.run.trace)
    if args.plot:
        write_via_temp(args.plot, lambda tmp: plot(a, b, p, tmp))
    if args.html:
        from sim.view.html import write_html
        write_via_temp(args.html, lambda tmp: write_html(a.run, tmp, machine=f"A: {a.label} vs B: {b.label}",
                                                         other=other_path(b, p)))
    if args.json:
        print(json.dumps({"a": {"label": a.label, **a.run.summary}, "b": {"label": b.label, **b.run.summary},
                          "first_different_decision": p.decision, "paths_part": p.path, "ticks": p.ticks,
                          "same_clock": p.same_clock}))
        return 0
    print(f"A: {a.label}\nB: {b.label}\non {a.run.track.name}, {a.run.robot.name if a.run.robot else 'robot'}")
    print("\n".join(lap_table(a, b)))
    print("\n".join(describe(p, a, b)))
    for name, path in (("plot", args.plot), ("page", args.html)):
        if path:
            print(f"{name}: {path}")
    return 0


def register_compare(sub) -> None:
    p = sub.add_parser("compare", help="two runs side by side: traces, or a machine against its edit",
                       description="Compare two runs. A and B are each a trace CSV (from run --trace) or a "
                                   "machine. Two machines run on the same track, robot, seed and start; a trace "
                                   "and a machine, the machine under the trace's recorded conditions (its "
                                   "sidecar TRACE.csv.json). Prints both lap tables side by side and the first "
                                   "tick where their decisions differ and where their paths part; --plot and "
                                   "--html draw both paths.")
    p.add_argument("a", metavar="A", help="a trace (.csv) or a machine (.yaml)")
    p.add_argument("b", metavar="B", help="a trace (.csv) or a machine (.yaml)")
    p.add_argument("--track", default=None, help="the track (default: a trace's own, else square)")
    p.add_argument("--robot", default="thymio2", help="robot profile for machines run here (default thymio2)")
    p.add_argument("--seed", type=number(0, 2 ** 63 - 1, integer=True, what="a seed"), default=0,
                   help="seed for machines run here without a trace (default 0)")
    p.add_argument("--start", type=parse_start, default=None, metavar="X,Y,YAW", help="start pose (default the track's)")
    p.add_argument("--laps", type=positive(int, 100_000), default=None, help="laps (default 10)")
    p.add_argument("--max-time", type=positive(float, 1e7), default=None, help="simulated seconds at most")
    p.add_argument("--control-rate", type=number(0.5, 1000, what="a rate in Hz"), default=None,
                   help="Hz (default: the robot profile's, else 10)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a param of the machines run here (repeatable)")
    p.add_argument("--plot", metavar="PNG", type=output_file(".png", ".svg", ".pdf", what="plot"),
                   help="both paths on one plot")
    p.add_argument("--html", metavar="HTML", type=output_file(".html", what="viewer page"),
                   help="one viewer page that plays A with B beside it")
    p.add_argument("--json", action="store_true", help="print both summaries and the parting as JSON")
    p.set_defaults(func=cmd_compare)


__all__ = ["register_compare", "cmd_compare"]
