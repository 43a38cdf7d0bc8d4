"""``thymio-fsm aseba``: a machine as an Aseba program (.aesl) for Aseba Studio, Thymio Suite or the CLI.

    thymio-fsm aseba machines/square_track.yaml --out square_track.aesl

It prints what the compiler proved: each threshold's quantisation, the odometry's and the motors'
scales, every state's worst-case drive error, and the program's variable words against the
Thymio's 620. Where Aseba Playground is installed, the program is also loaded onto its VM, which
compiles it as the robot's own tools do, so that its bytecode is checked against what the VM takes
(1,522 words): a program that would not load is an error, not a file. ``--test-mode`` writes the
conformance harness's program instead (obs in, dec out).
"""
from __future__ import annotations

import sys

from ..thymio2 import SPEED_PER_UNIT, TARGET_LIMIT, WHEEL_BASE


def add_robot_options(p) -> None:
    """The robot's side of a program: the tethered adapter's options, with the same names."""
    from ..cliargs import number
    p.add_argument("--speed-per-unit", type=number(1e-5, 1e-2, what="m/s per unit"), default=SPEED_PER_UNIT,
                   help=f"m/s per motor unit (default {SPEED_PER_UNIT}; thymio-fsm calibrate's figure, or your own)")
    p.add_argument("--wheel-base", type=number(0.01, 1, what="a length in m"), default=WHEEL_BASE,
                   help=f"m (default {WHEEL_BASE})")
    p.add_argument("--max-wheel-speed", type=number(0.001, 1, what="a speed in m/s"), default=None,
                   help=f"m/s each wheel is clipped at (default {TARGET_LIMIT} motor units)")
    p.add_argument("--ground", choices=("delta", "reflected"), default=None,
                   help="which ground sensor variable the machine reads (default: its sensors.ground_value, "
                        "else delta)")
    p.add_argument("--rate", type=number(1, 100, what="a rate in Hz"), default=None,
                   help="tick on timer 0 at this rate (default: on each prox event, the ground sensors' 10 Hz)")


def target_from(args, start: str = "load"):
    from .robot import RobotTarget
    top = args.max_wheel_speed if args.max_wheel_speed is not None else TARGET_LIMIT * args.speed_per_unit
    return RobotTarget(speed_per_unit=args.speed_per_unit, wheel_base=args.wheel_base, max_wheel_speed=top,
                       ground=args.ground, rate=args.rate, start=start)


def cmd_aseba(args) -> int:
    from .. import load_spec
    from ..cliargs import parse_sets
    from ..cliargs import write_via_temp
    from .compile import USER_WORDS, compile_machine
    from .robot import compile_for_robot
    spec = load_spec(args.machine, parse_sets(args.set))
    program = compile_machine(spec) if args.test_mode else compile_for_robot(spec, target_from(args))
    out = args.out
    size = None if args.no_vm_check else bytecode_words(spec, program)

    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(program.source)
    write_via_temp(out, write)
    for note in program.notes:
        print(f"  {note}")
    for state, (ev, ew) in program.drive_error.items():
        if ev or ew:
            print(f"  {state}: the drive within {ev * 1000:.3g} mm/s and {ew * 1000:.3g} mrad/s of exact arithmetic")
    checked = (f"{size} of the VM's {BYTECODE_WORDS} words of bytecode (loaded on the VM in Aseba Playground)"
               if size is not None else "its bytecode is checked when it loads (install aseba to check it here)")
    print(f"{spec.name}: {program.words} of the Thymio's {USER_WORDS} words of variables; {checked}; "
          f"{'test mode (obs in, dec out)' if args.test_mode else 'runs on the robot by itself'}", file=sys.stderr)
    print(f"program: {out}")
    return 0


BYTECODE_WORDS = 1522  # what the Aseba VM of Playground's Thymio takes (docs/aseba.md, "Memory")


def bytecode_words(spec, program) -> int | None:
    """The program's bytecode words, as the VM's own compiler makes them (loaded on a headless
    Playground), or None where Playground is not installed; a DefinitionError with the numbers where
    the program does not fit."""
    from ..errors import DefinitionError, Location, Problem
    from .vm import Playground, VMError, missing
    if missing():
        return None
    try:
        with Playground() as pg:
            return pg.load(program.source)
    except VMError as exc:
        if "too big" in str(exc):
            raise DefinitionError([Problem(Location(spec.path, 1, 1), f"the program does not fit the Thymio: its "
                                           f"bytecode is more than the {BYTECODE_WORDS} words the Aseba VM takes "
                                           "(the VM's compiler said \"Script too big for target bytecode size\"); "
                                           "give the machine fewer states, rows or LEDs, or write it with "
                                           "--no-vm-check to look at it")]) from None
        raise


def register(sub) -> None:
    p = sub.add_parser("aseba", help="compile a machine to an Aseba program for the Thymio's own VM",
                       description="Write the machine as an Aseba program (.aesl) that Aseba Studio and Thymio "
                                   "Suite open and that runs on the Thymio by itself (docs/aseba.md). What "
                                   "cannot compile is an error at its place in the YAML.")
    p.add_argument("machine", metavar="MACHINE")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a param (repeatable)")
    from ..cliargs import output_file
    p.add_argument("--out", required=True, type=output_file(".aesl", what="program"), metavar="FILE.aesl",
                   help="where to write the program")
    p.add_argument("--test-mode", action="store_true",
                   help="the conformance harness's program instead: each observation in the event obs, each "
                        "decision out in dec")
    p.add_argument("--no-vm-check", action="store_true",
                   help="do not load the program on a headless Aseba Playground to check its bytecode size "
                        "(done by default where Debian's aseba is installed)")
    add_robot_options(p)
    p.set_defaults(func=cmd_aseba)


__all__ = ["register", "cmd_aseba", "add_robot_options", "target_from"]
