"""The ``thymio`` command: a machine on a real Thymio II, tethered (the loop on this computer, through
tdmclient: thymio_fsm/adapters/thymio.py) or ``--untethered`` (compiled to Aseba and run by the
robot itself: thymio_fsm/aseba/untethered.py). It lives above both, as the command line does."""
from __future__ import annotations

from .adapters.thymio import STALE_PERIODS, SPEED_PER_UNIT, WHEEL_BASE, run_on_robot


def register(sub) -> None:
    from .cliargs import number, output_file
    p = sub.add_parser("thymio", help="run a machine on a real Thymio II (tdmclient, or --untethered on its VM)",
                       description="Drive a Thymio II through the Thymio Device Manager until Ctrl-C; the motors "
                                   "are stopped on every way out. Needs the [thymio] extra. With --untethered, the "
                                   "machine is compiled to Aseba and loaded onto the robot, which runs it by itself "
                                   "(docs/aseba.md).")
    p.add_argument("machine", metavar="MACHINE")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a param (repeatable)")
    p.add_argument("--period", type=number(0.01, 10, what="a period in s"), default=None,
                   help="control period in s (default: the machine's 'rate:', else 0.1)")
    p.add_argument("--speed-per-unit", type=number(1e-5, 1e-2, what="m/s per unit"), default=SPEED_PER_UNIT,
                   help="m/s per motor unit")
    p.add_argument("--wheel-base", type=number(0.01, 1, what="a length in m"), default=WHEEL_BASE,
                   help="m (default 0.094)")
    p.add_argument("--ground", choices=("delta", "reflected"), default=None,
                   help="which ground value to read (default: the machine's sensors.ground_value, else delta)")
    p.add_argument("--stale-periods", type=number(1, 100, integer=True), default=STALE_PERIODS,
                   help="stop the motors when no fresh reading or wheel speed has come for this many periods "
                        f"(default {STALE_PERIODS})")

    p.add_argument("--untethered", action="store_true",
                   help="compile the machine to Aseba and load it onto the robot, which runs it by itself")
    p.add_argument("--port", default="auto", metavar="TARGET",
                   help="--untethered: tdm (the Thymio Device Manager, through tdmclient), or an Aseba target: "
                        "ser:device=/dev/ttyACM0 or tcp:HOST;PORT (Aseba Playground, asebaswitch); default auto: "
                        "tdm where tdmclient is installed, else the USB port")
    p.add_argument("--trace", type=output_file(".csv", what="trace"), default=None, metavar="FILE.csv",
                   help="--untethered: record the robot's trace while connected, until Ctrl-C")
    p.add_argument("--max-time", type=number(0.1, 86400, what="a time in s"), default=None,
                   help="--untethered: stop recording after this many seconds of the robot's clock")
    p.add_argument("--max-wheel-speed", type=number(0.001, 1, what="a speed in m/s"), default=None,
                   help="--untethered: m/s each wheel is clipped at (default 500 motor units)")

    def go(args):
        from . import load, load_spec
        from .cliargs import parse_sets
        import sys

        def say(m):
            print(f"thymio-fsm: {m}", file=sys.stderr)
        if args.untethered:
            from .aseba.cli import target_from
            from .aseba.untethered import run_untethered
            # the default period is the prox event's: tick on it; another period is timer 0's rate
            args.rate = None if args.period is None or abs(args.period - 0.1) < 1e-9 else 1.0 / args.period
            run_untethered(load_spec(args.machine, parse_sets(args.set)), target_from(args), args.port, args.trace,
                           say, args.max_time)
            return 0
        for flag in ("trace", "max_time", "max_wheel_speed"):
            if getattr(args, flag) is not None:
                from .errors import UsageError
                raise UsageError(f"--{flag.replace('_', '-')} is for --untethered")
        ctrl = load(args.machine, parse_sets(args.set))
        run_on_robot(ctrl, args.period or ctrl.spec.tick_period(), wheel_base=args.wheel_base, scale=args.speed_per_unit, ground=args.ground,
                     stale_periods=args.stale_periods, say=say)
        return 0
    p.set_defaults(func=go)



__all__ = ["register"]
