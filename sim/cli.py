"""``thymio-fsm run``: one simulated run of a machine, with its lap table, plot and trace."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

from thymio_fsm.toolkit import number, output_file, write_via_temp
from thymio_fsm.errors import UsageError


def parse_start(text: str) -> tuple[float, float, float]:
    """'x,y,yaw' in metres and radians; yaw may end in 'deg'."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"--start takes x,y,yaw (like -0.3,-0.5,0 or 0,0,90deg), got {text!r}")
    try:
        x, y = float(parts[0]), float(parts[1])
        yaw = math.radians(float(parts[2][:-3])) if parts[2].endswith("deg") else float(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(f"--start takes numbers x,y,yaw, got {text!r}") from None
    if not all(map(math.isfinite, (x, y, yaw))):
        raise argparse.ArgumentTypeError(f"--start must be finite, got {text!r}")
    return x, y, yaw


# What one run may hold: the trace keeps ~0.4 kB a tick, and the noise blocks 256 ticks of draws.
MAX_RUN_BYTES = 2 * 1024 ** 3
TRACE_BYTES_PER_TICK = 400
BATCH_BYTES_PER_ROBOT = 100_000  # a batch robot's blocks of 256 ticks of draws, and their copies


def positive(kind, high=None):
    """A positive finite number (or whole number), at most ``high``."""
    return number(0, high, integer=kind is int, open_low=True, what="a positive number")


def run_bytes(ticks: float, control_rate: float, physics_dt: float = 0.01) -> float:
    """Memory a single run will hold: its trace and its blocks of random draws."""
    n_sub = max(1, round(1.0 / control_rate / physics_dt))
    return ticks * TRACE_BYTES_PER_TICK + 256 * (2 * n_sub + 2) * 8 * 4


def add_world_options(p) -> None:
    p.add_argument("--track", default="square", help="built-in track name or track YAML (default: square)")
    p.add_argument("--robot", default="thymio2",
                   help="built-in robot profile or profile YAML (default: thymio2, Enki-like; "
                        "thymio2_point: CoppeliaSim-like point sensors, no reading noise)")
    p.add_argument("--noise", type=number(0, 10, what="a noise scale"), default=1.0,
                   help="multiply the profile's noise, 0..10 (default 1)")
    p.add_argument("--motor-lag", type=number(0, 5, integer=True, what="a number of ticks"), default=0,
                   metavar="TICKS", help="control ticks between a command and its effect, 0..5 (default 0)")
    p.add_argument("--actuation-delay", type=number(0, 100, integer=True, what="a number of physics steps"),
                   default=None, metavar="STEPS",
                   help="physics steps (10 ms) a new wheel command waits before it acts, 0..100 (default: the "
                        "robot profile's; thymio2_enki: 1, as Enki)")
    p.add_argument("--control-rate", type=number(0.5, 1000, what="a rate in Hz"), default=None,
                   help="Hz, 0.5..1000 (default: the robot profile's control_rate, else 10)")
    p.add_argument("--walls", action="store_true",
                   help="walls at the track's border (the raster's edge), as Enki's world has; the body stops there")
    p.add_argument("--sim", choices=("kinematic", "enki"), default="kinematic",
                   help="the world: this package's kinematic simulator (default), or real Enki "
                        "(Debian's python3-enki2: apt-get install python3-enki2)")


def config_from(args):
    from .run import SimConfig
    return SimConfig(control_rate=args.control_rate, motor_lag=args.motor_lag, noise=args.noise,
                     actuation_delay=args.actuation_delay, walls=args.walls)


def simulator(args):
    """sim.run.simulate, or sim.enki.simulate_enki for ``--sim enki`` (an error with the install line
    where Enki is missing)."""
    if getattr(args, "sim", "kinematic") != "enki":
        from .run import simulate
        return simulate
    from .enki import EnkiMissing, import_pyenki, simulate_enki
    try:
        import_pyenki()
    except EnkiMissing as exc:
        raise UsageError(str(exc)) from None
    if args.noise != 1.0 or args.actuation_delay is not None:
        raise UsageError("--sim enki runs Enki's own noise and actuation: --noise and --actuation-delay are for "
                         "the kinematic simulator")
    return simulate_enki


def replay_line(machine, args_like, seed, start, laps=None, max_time=None, track=None) -> str:
    """The exact command that replays a run: printed with every counterexample. The start is written
    to full precision (repr), and --laps and --max-time whenever the run had its own: a run cut at
    600 s and one given the default time end with different lap counts."""
    sets = "".join(f" --set {k}={v}" for k, v in (getattr(args_like, "overrides", None) or {}).items())
    return (f"thymio-fsm run {machine} --seed {seed} --start={float(start[0])!r},{float(start[1])!r},"
            f"{float(start[2])!r}" + (f" --track {track}" if track else "") + (f" --laps {laps}" if laps else "")
            + (f" --max-time {max_time:g}" if max_time else "") + sets)


def check_run_size(max_time: float, rate: float) -> None:
    """Refuse, before it starts, a run whose trace could not fit in memory (run, compare)."""
    ticks = max_time * rate
    need = run_bytes(ticks, rate)
    if need > MAX_RUN_BYTES:
        raise UsageError(f"this run could hold {ticks:,.0f} ticks ({need / 1024 ** 3:.1f} GiB), more than "
                         f"{MAX_RUN_BYTES / 1024 ** 3:.0f} GiB; lower --max-time ({max_time:g} s) or --control-rate "
                         f"({rate:g} Hz)")


def default_max_time(track, laps) -> float:
    """Simulated seconds a run may take: a lap of slow exits takes ~30 s a metre on the square."""
    if laps is None:
        return 600.0
    per_lap = max(150.0, 40.0 * track.centreline.length)
    return per_lap * laps + 300.0


def cmd_run(args) -> int:
    import thymio_fsm
    from thymio_fsm.toolkit import parse_sets

    from .robot import load_robot
    from .track import load_track

    from .floorcheck import check_floor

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
    from .run import for_robot
    check_run_size(args.max_time, for_robot(config_from(args), robot).control_rate)
    for note in track.notes:
        print(f"thymio-fsm: note: {note}", file=sys.stderr)
    for warning in check_floor(ctrl.spec, track, robot):
        print(f"thymio-fsm: warning: {warning}", file=sys.stderr)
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

        from .traceio import write_trace
        write_via_temp(args.trace, lambda tmp: write_trace(run.trace, tmp))
        write_via_temp(meta_path(args.trace), lambda tmp: write_meta(tmp, **run_meta(args, ctrl, overrides, run, laps)))
    if args.plot:
        from .plot import plot_run
        write_via_temp(args.plot, lambda tmp: plot_run(run, tmp, machine=ctrl.spec.name, overrides=overrides,
                                                            by_state=args.plot_states))
    if args.html:
        from .html import write_html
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
    world = "in Enki" if run.summary.get("simulator") == "Enki" else "kinematic simulator"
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


def _ref(name_or_path: str) -> str:
    """A file as an absolute path (a replay may run from another folder); a built-in name as it is."""
    return os.path.abspath(name_or_path) if os.path.isfile(name_or_path) else name_or_path


def run_meta(args, ctrl, overrides, run, laps) -> dict:
    """The trace sidecar's fields (thymio_fsm.trace_meta): what this run was made with."""
    return {"machine": _ref(args.machine), "machine_name": ctrl.spec.name, "track": _ref(args.track),
            "robot": _ref(args.robot), "overrides": dict(overrides), "seed": args.seed,
            "start": [float(c) for c in run.start], "sim": args.sim, "laps": laps, "max_time": args.max_time,
            "config": {"motor_lag": args.motor_lag, "noise": args.noise, "actuation_delay": args.actuation_delay,
                       "control_rate": args.control_rate, "walls": args.walls}}


def register_run(sub) -> None:
    p = sub.add_parser("run", help="simulate a machine on a track; lap table, plot, trace", description=
                       "Simulate one robot running MACHINE until --laps laps or --max-time seconds.")
    p.add_argument("machine", metavar="MACHINE")
    add_world_options(p)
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


__all__ = ["register_run", "register_calibrate", "register_track", "parse_start", "replay_line"]


def cmd_calibrate(args) -> int:
    import numpy as np

    from . import calibrate as C
    from .robot import load_robot
    from .track import load_track

    sources = [bool(args.trace), bool(args.thymio), bool(args.track) and not args.trace]
    if sum(sources) != 1:
        raise UsageError("calibrate from one source: --track TRACK, --trace CSV [--track TRACK], "
              "or --thymio --colours blue,red,floor")
    robot = load_robot(args.robot)
    track = load_track(args.track) if args.track else None
    if args.thymio:
        names = [c.strip() for c in (args.colours or "").split(",") if c.strip()]
        if not names:
            raise UsageError("--thymio needs --colours, the names to measure, like blue,red,floor")
        from thymio_fsm.adapters.thymio import calibrate_on_robot

        def ask(colour):
            input(f"put the robot with both ground sensors on {colour}, then press Enter ")
        samples = calibrate_on_robot(names, args.samples, ask)
        source = f"a Thymio II, {args.samples} readings per sensor a colour"
    elif args.trace:
        samples = C.from_trace(args.trace, track, robot)
        source = f"trace {args.trace}" + (f" on track {track.name}" if track is not None else "")
    else:
        samples = C.from_track(track, robot, args.samples, np.random.default_rng(args.seed))
        source = f"track {track.name} read by robot {robot.name}, {args.samples} readings a colour, seed {args.seed}"
    stats = C.statistics(samples)
    if not stats:
        raise UsageError("no readings to calibrate from")
    unseen = [n for n in (track.colours if track is not None and args.trace else ()) if n not in stats]
    if unseen:  # it left them out of the block without a word (issue 25)
        print(f"thymio-fsm: warning: the trace has no reading well inside {', '.join(unseen)} of track {track.name!r}: "
              f"the colours: block leaves {'it' if len(unseen) == 1 else 'them'} out; calibrate from a run that "
              f"crosses {'it' if len(unseen) == 1 else 'them'}, or from the track itself (--track without --trace)",
              file=sys.stderr)
    spec = None
    if args.machine:
        import thymio_fsm
        spec = thymio_fsm.load_spec(args.machine)
    bad = C.label_problem(stats, {s.name for s in robot.sensors} | set(spec.sensors if spec else ()))
    if bad:
        raise UsageError(f"{bad}")
    tolerance, why = C.suggest_tolerance(stats)
    block = C.colours_block(stats, tolerance, why, source)
    text = block
    if spec is not None:
        missing = [n for n in spec.colours if n not in stats]
        if missing:
            print(f"thymio-fsm: warning: machine {spec.name!r} also uses {', '.join(missing)}, not measured here; "
                  "it keeps its own readings for them", file=sys.stderr)
        params = {}
        if track is not None and "lane_width" in spec.params and abs(spec.params["lane_width"].value - track.width) > 1e-3:
            params["lane_width"] = f"{track.width:g} m"
        text = C.machine_file(args.machine, args.out or "calibrated.yaml", block, params)
    if not args.out:
        C.check_loads(None, block, machine=False)
    else:
        def write(tmp):
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(text)
            C.check_loads(tmp, text, machine=spec is not None)  # in place: 'extends' is relative to its folder
        write_via_temp(args.out, write)
        print(f"wrote {args.out}")
    print(text, end="")
    return 0


def register_calibrate(sub) -> None:
    p = sub.add_parser("calibrate", help="measure a floor's colours; write the colours: block", description=
                       "Measure the readings of a floor's colours from a track (the simulated sensors), a trace "
                       "CSV, or a real Thymio; print the colours: block with the noise seen and a suggested "
                       "tolerance. With --machine, write a machine that extends it with them.")
    p.add_argument("--track", help="a built-in track or track YAML: read it with the robot's sensor model "
                                   "(with --trace: label the trace's readings by the track)")
    p.add_argument("--trace", metavar="CSV", help="a trace CSV with a 'label' column, or a run's trace with --track")
    p.add_argument("--thymio", action="store_true", help="measure on a real Thymio II (tdmclient)")
    p.add_argument("--colours", help="with --thymio: the colour names to measure, like blue,red,floor")
    p.add_argument("--robot", default="thymio2", help="robot profile (default thymio2)")
    p.add_argument("--samples", type=positive(int, 100_000), default=200, help="readings a colour (default 200)")
    p.add_argument("--seed", type=number(0, 2 ** 63 - 1, integer=True, what="a seed"), default=0,
                   help="random seed for --track (default 0)")
    p.add_argument("--machine", help="write a machine that extends this one with the measured colours")
    p.add_argument("--out", type=output_file(".yaml", ".yml", what="machine file"),
                   help="write the block (or the machine) to this file")
    p.set_defaults(func=cmd_calibrate)


def cmd_track(args) -> int:
    from .track import load_track
    track = load_track(args.track)
    x0, x1, y0, y1 = track.extent
    print(f"track {track.name} ({track.kind}), {x1 - x0:.2f} x {y1 - y0:.2f} m at {1000 * track.resolution:g} mm")
    print("colours: " + ", ".join(f"{k}={v}" for k, v in track.colours.items())
          + "   roles: " + ", ".join(f"{k}={v}" for k, v in track.roles.items()))
    if track.can_count_laps:
        print(f"centre-line {track.centreline.length:.3f} m, width {100 * track.width:g} cm, off the track beyond "
              f"{100 * track.capture:g} cm from it")
        for st in track.stretches:
            print(f"  judged {st.name}: {st.lo:.3f}..{st.hi:.3f} m along, within {100 * st.tolerance:.1f} cm")
    else:
        print("no centre-line: this track cannot count laps")
    print(f"default start: ({track.start[0]:.3f}, {track.start[1]:.3f}, {math.degrees(track.start[2]):.1f} deg)")
    for note in track.notes:
        print(f"note: {note}")
    if args.preview:
        from .plot import plot_track
        write_via_temp(args.preview, lambda tmp: plot_track(track, tmp))
        print(f"preview: {args.preview}")
    return 0


def register_track(sub) -> None:
    p = sub.add_parser("track", help="describe a track; draw a preview", description=
                       "Load a track (built-in name or YAML) and print its colours, centre-line, judged "
                       "stretches and default start (docs/tracks.md).")
    p.add_argument("track", metavar="TRACK")
    p.add_argument("--preview", metavar="PNG", type=output_file(".png", ".svg", ".pdf", what="preview"),
                   help="draw the track, its judged bands and its start")
    p.set_defaults(func=cmd_track)
