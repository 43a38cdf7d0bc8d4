"""What the simulator's commands share: the world options, the run-size check, the start's parse."""
from __future__ import annotations

import argparse
import math
import os

from thymio_fsm.toolkit import number
from thymio_fsm.errors import UsageError

from sim.engine.clock import physics_steps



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
    n_sub = physics_steps(control_rate, physics_dt)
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
    p.add_argument("--sim", choices=("kinematic", "enki", "playground"), default="kinematic",
                   help="the world: this package's kinematic simulator (default), real Enki (Debian's "
                        "python3-enki2), or the machine compiled to Aseba on the Aseba VM in Aseba Playground "
                        "(Debian's aseba; docs/aseba.md)")
    p.add_argument("--speed-up", type=number(1, 50, what="a speed-up"), default=10.0, metavar="X",
                   help="--sim playground: run Playground X times faster than real time under libfaketime "
                        "(Debian's faketime), 1..50 (default 10)")


def config_from(args):
    from sim.engine.run import SimConfig
    return SimConfig(control_rate=args.control_rate, motor_lag=args.motor_lag, noise=args.noise,
                     actuation_delay=args.actuation_delay, walls=args.walls)


def simulator(args):
    """sim.engine.run.simulate, or sim.engine.enki.simulate_enki for ``--sim enki`` (an error with the install line
    where Enki is missing)."""
    if getattr(args, "sim", "kinematic") == "playground":
        import functools

        from sim.engine.playground import missing, simulate_playground
        why = missing()
        if why:
            raise UsageError(f"--sim playground needs Aseba Playground and a private D-Bus: {why}")
        return functools.partial(simulate_playground, speed_up=args.speed_up)
    if getattr(args, "sim", "kinematic") != "enki":
        from sim.engine.run import simulate
        return simulate
    from sim.engine.enki import EnkiMissing, import_pyenki, simulate_enki
    try:
        import_pyenki()
    except EnkiMissing as exc:
        raise UsageError(str(exc)) from None
    if args.noise != 1.0 or args.actuation_delay is not None:
        raise UsageError("--sim enki runs Enki's own noise and actuation: --noise and --actuation-delay are for "
                         "the kinematic simulator")
    source = getattr(args, "enki_proximity", "enki")
    if source != "enki":
        import functools
        return functools.partial(simulate_enki, proximity=source)
    return simulate_enki


def add_enki_proximity(p) -> None:
    p.add_argument("--enki-proximity", choices=("enki", "fixed"), default="enki",
                   help="--sim enki: the proximity sensors Enki's own (default), or what upstream Enki's fixed "
                        "sensor reads (Debian's Enki holds a ray's last reading: docs/fidelity.md)")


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


def file_ref(name_or_path: str) -> str:
    """A file as an absolute path (a replay may run from another folder); a built-in name as it is."""
    return os.path.abspath(name_or_path) if os.path.isfile(name_or_path) else name_or_path



__all__ = ["parse_start", "MAX_RUN_BYTES", "TRACE_BYTES_PER_TICK", "BATCH_BYTES_PER_ROBOT", "positive", "run_bytes", "add_world_options", "add_enki_proximity", "config_from", "simulator", "check_run_size", "default_max_time"]
