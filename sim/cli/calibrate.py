"""``thymio-fsm calibrate``: a robot profile's sensor response fitted from logged readings."""
from __future__ import annotations

import sys

from thymio_fsm.toolkit import number, output_file, write_via_temp
from thymio_fsm.errors import UsageError

from sim.cli.common import positive


def cmd_calibrate(args) -> int:
    import numpy as np

    from sim.studies import calibrate as C
    from sim.world.robot import load_robot
    from sim.world.track import load_track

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



__all__ = ["cmd_calibrate", "register_calibrate"]
