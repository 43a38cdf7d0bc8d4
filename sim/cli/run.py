"""``thymio-fsm run``: one simulated run of a machine, with its lap table, plot and trace."""
from __future__ import annotations

import json
import math
import sys

from thymio_fsm.toolkit import number, output_file, write_via_temp
from thymio_fsm.errors import UsageError

from sim.cli.common import file_ref, add_enki_proximity, add_world_options, check_run_size, config_from, default_max_time, parse_start, positive, simulator


def cmd_run(args) -> int:
    import thymio_fsm
    from thymio_fsm.toolkit import parse_sets

    from sim.world.robot import load_robot
    from sim.world.track import load_track

    from sim.judge.floorcheck import check_floor

    simulate = simulator(args)
    overrides = parse_sets(args.set)
    ctrl = thymio_fsm.load(args.machine, overrides)
    track = load_track(args.track)
    robot = load_robot(args.robot)
    if not track.can_count_laps and args.laps is not None:
        raise UsageError(f"track {track.name!r} cannot count laps: it has no centre-line (give it "
              "'corners:' or 'segments:', docs/tracks.md); run it without --laps, for --max-time seconds")
    laps = args.laps if args.laps is not None else (10 if track.can_count_laps else None)
    if args.max_time is None:
        args.max_time = default_max_time(track, laps)
    from sim.engine.run import for_robot
    check_run_size(args.max_time, for_robot(config_from(args), robot, ctrl.spec.rate).control_rate)
    for note in track.notes:
        print(f"thymio-fsm: note: {note}", file=sys.stderr)
    for warning in check_floor(ctrl.spec, track, robot):
        print(f"thymio-fsm: warning: {warning}", file=sys.stderr)
    if args.sim == "enki":
        from sim.engine.enki import proximity_warning
        warning = proximity_warning(ctrl.spec, args.enki_proximity)
        if warning:
            print(f"thymio-fsm: warning: {warning}", file=sys.stderr)
    elif args.enki_proximity != "enki":
        raise UsageError("--enki-proximity is for --sim enki")
    bar = None
    if not args.json and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=round(args.max_time), unit="sim s", delay=2.0, leave=False, file=sys.stderr)

    def progress(t):
        if bar is not None:
            bar.n = int(t)
            bar.refresh()
    try:
        run = simulate(ctrl, track, robot, seed=args.seed, start=args.start, laps=laps,
                       max_time=args.max_time, config=config_from(args), progress=progress)
    finally:
        if bar is not None:
            bar.close()
    if args.trace:  # the trace first: a plot that fails must not lose it
        from thymio_fsm.trace_meta import meta_path, write_meta

        from sim.engine.traceio import write_trace
        write_via_temp(args.trace, lambda tmp: write_trace(run.trace, tmp))
        write_via_temp(meta_path(args.trace), lambda tmp: write_meta(tmp, **run_meta(args, ctrl, overrides, run, laps)))
    if args.plot:
        from sim.view.plot import plot_run
        write_via_temp(args.plot, lambda tmp: plot_run(run, tmp, machine=ctrl.spec.name, overrides=overrides,
                                                            by_state=args.plot_states))
    if args.html:
        from sim.view.html import write_html
        write_via_temp(args.html, lambda tmp: write_html(run, tmp, machine=ctrl.spec.name, overrides=overrides,
                                                         colours=ctrl.spec.colours))
    backwards = wrong_way(track, run.summary)
    if backwards:  # on stderr, with --json too
        print(f"thymio-fsm: warning: {backwards}", file=sys.stderr)
    if args.json:
        print(json.dumps(run.summary))
        return 0
    print_laps(ctrl, track, robot, run, args.seed)
    s = run.summary
    if s["stopped_in"]:
        print(f"the machine stopped in terminal state {s['stopped_in']!r} at t = {s['sim_time_s']:g} s: the run ends there")
    if args.plot:
        print(f"plot: {args.plot}")
    if args.trace:
        print(f"trace: {args.trace} (what it was recorded with: {args.trace}.json)")
    return 0


def print_laps(ctrl, track, robot, run, seed) -> None:
    """run's text: what ran where, the lap table and the summary line."""
    name = run.summary.get("simulator")
    world = ("in Enki" if name == "Enki" else "kinematic simulator" if name in (None, "kinematic")
             else f"compiled to Aseba, in {name}; its noise is its own, so a seed does not repeat a run"
             if run.summary.get("repeatable") is False else f"in {name}")
    print(f"{ctrl.spec.name} on {track.name} with {robot.name} ({world}), seed {seed}, start "
          f"({run.start[0]:.3f}, {run.start[1]:.3f}, {math.degrees(run.start[2]):.1f} deg)")
    s = run.summary
    if not track.can_count_laps:
        print(f"track {track.name!r} cannot count laps (no centre-line): {s['sim_time_s']:.0f} s simulated "
              f"in {s['wall_time_s']:.2f} s")
        return
    limits = sorted({round(100 * st.tolerance, 1) for st in track.stretches})
    print(f"{'lap':>4} {'time s':>8} {'good':>5}   max |offset| per judged stretch (cm), limit "
          f"{' / '.join(f'{v:.1f}' for v in limits)}")
    for lap in run.laps:
        offs = "  ".join(f"{100 * m:5.1f}" if math.isfinite(m) else "  n/a" for m in lap.max_offset)
        print(f"{lap.index + 1:>4} {lap.time:>8.1f} {'yes' if lap.good else 'NO':>5}   {offs}"
              + ("   left the track" if lap.off_track else ""))
    asked = s["laps_requested"]
    print(f"{s['good_laps']}/{max(s['laps'], asked or 0)} good laps ({100 * s['good_fraction']:.0f} %)"
          + (f", {s['laps']} of {asked} laps done" if asked and s["laps"] < asked else "")
          + f", longest good streak {s['longest_good_streak']}, {s['off_track_s']:.1f} s off the track, "
          f"{s['sim_time_s']:.0f} s simulated in {s['wall_time_s']:.2f} s")


def wrong_way(track, summary) -> str | None:
    """A warning when the robot went round the track against its direction, where no lap counts."""
    if not track.can_count_laps or summary["progress_m"] > -0.5 * track.centreline.length:
        return None
    way = {"ccw": "counter-clockwise", "cw": "clockwise"}.get(track.direction, "its own way")
    return (f"the robot went round {track.name!r} the wrong way, {-summary['progress_m']:.1f} m against its "
            f"direction ({way}), so no lap counts: a machine that turns the other way needs the track the other "
            "way round ('direction: cw' or 'ccw' for square and rectangle, a lanes track's corners listed in "
            "its travel order; docs/tracks.md)")


def run_meta(args, ctrl, overrides, run, laps) -> dict:
    """The trace sidecar's fields (thymio_fsm.trace_meta): what this run was made with."""
    return {"machine": file_ref(args.machine), "machine_name": ctrl.spec.name, "track": file_ref(args.track),
            "robot": file_ref(args.robot), "overrides": dict(overrides), "seed": args.seed,
            "start": [float(c) for c in run.start], "sim": args.sim, "laps": laps, "max_time": args.max_time,
            "config": {"motor_lag": args.motor_lag, "noise": args.noise, "actuation_delay": args.actuation_delay,
                       "control_rate": args.control_rate, "walls": args.walls}}


def register_run(sub) -> None:
    p = sub.add_parser("run", help="simulate a machine on a track; lap table, plot, trace", description=
                       "Simulate one robot running MACHINE until --laps laps or --max-time seconds.")
    p.add_argument("machine", metavar="MACHINE")
    add_world_options(p)
    add_enki_proximity(p)
    p.add_argument("--laps", type=positive(int, 100_000), default=None,
                   help="stop after this many laps (default 10; none on a track that cannot count laps)")
    p.add_argument("--max-time", type=positive(float, 1e7), default=None,
                   help="simulated seconds before giving up (default: 40 s per metre of track a lap, at least "
                        "150 s, plus 300 s; 600 s without laps)")
    p.add_argument("--seed", type=number(0, 2 ** 63 - 1, integer=True, what="a seed"), default=0,
                   help="random seed, a whole number >= 0 (default 0)")
    p.add_argument("--start", type=parse_start, default=None, metavar="X,Y,YAW",
                   help="start pose in metres and radians (or e.g. 90deg); write --start=-0.9,0.2,3.14 when x is negative; default: the track's")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a machine param (repeatable)")
    p.add_argument("--plot", metavar="PNG", type=output_file(".png", ".svg", ".pdf", what="plot"),
                   help="draw the trajectory over the track (.png, .svg or .pdf)")
    p.add_argument("--plot-states", action="store_true", help="colour the plotted path by state instead of by lap")
    p.add_argument("--trace", metavar="CSV", type=output_file(".csv", what="trace"),
                   help="write every tick: t, true pose, odometry, readings, state, command")
    p.add_argument("--html", metavar="HTML", type=output_file(".html", what="viewer page"),
                   help="write a page that plays the run back (one file, works offline)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=cmd_run)



__all__ = ["cmd_run", "print_laps", "wrong_way", "run_meta", "register_run"]
