"""The cases ``thymio-fsm stress`` runs: the report's claims (§IV-§VII), our targets beyond them, sweeps."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

import numpy as np

# Test 3 (report §VI): "start outside of the circuit", which §VII tells apart from outside the
# square: off the lanes inside the square, or on the track facing out.
STRANGE_STARTS = (
    (0.0, 0.0, math.radians(-90)),     # centre of the floor inside, facing the first lane
    (0.2, -0.2, math.radians(-60)),
    (-0.2, 0.1, math.radians(180)),
    (0.1, 0.25, math.radians(80)),
    (0.0, -0.5, math.radians(-90)),    # on a lane, facing out of the square
    (0.5, 0.0, math.radians(0)),
    (-0.1, 0.5, math.radians(100)),
    (0.5, -0.5, math.radians(-45)),    # in a corner square, facing out
)
# §VII: "the only case where our thymio would not be able to perform anything is when the
# starting place is outside of the square"
OUTSIDE_STARTS = (
    (0.9, 0.9, math.radians(45)),
    (-0.9, 0.2, math.radians(180)),
    (0.3, -0.95, math.radians(-90)),
    (1.0, -0.3, math.radians(0)),
    (-0.8, -0.8, math.radians(-135)),
    (0.0, 0.85, math.radians(90)),
    (0.85, 0.4, math.radians(30)),
    (-0.95, -0.4, math.radians(200)),
)
STARTS = {"strange": STRANGE_STARTS, "outside": OUTSIDE_STARTS}
CLEAR = 0.1  # m: a "clear" start has nothing within this of the robot's body (an arena's random starts)
# the report's square, and the same square in the colours Enki's sensor reads (the exact profile's)
REPORT_SQUARES = ("square", "enki_square")


def clear_starts(track, n: int, rng) -> tuple:
    """``n`` start poses inside the track's raster, each clear of every obstacle by CLEAR."""
    from sim.world.obstacles import touches
    x0, x1, y0, y1 = track.extent
    out = []
    while len(out) < n:
        x, y, a = rng.uniform(x0 + 0.2, x1 - 0.2), rng.uniform(y0 + 0.2, y1 - 0.2), rng.uniform(-math.pi, math.pi)
        if track.obstacles is None or not any(touches(x + dx, y + dy, a, track.obstacles)
                                              for dx in (-CLEAR, 0, CLEAR) for dy in (-CLEAR, 0, CLEAR)):
            out.append((x, y, a))
    return tuple(out)


def starts_on(track, key: str) -> tuple:
    """The start poses of a STARTS key on a track: the report's own on its square, and on any other
    track the same kinds of place, drawn from a Generator seeded by the key (sim/judge/places.py)."""
    if key == "clear":  # anywhere on an arena, facing anywhere, with nothing in reach
        return clear_starts(track, 20, np.random.default_rng(29))
    if track.name in REPORT_SQUARES:
        return STARTS[key]
    from sim.judge.places import sample_starts
    rng = np.random.default_rng(sum(map(ord, key)))
    if key == "strange":  # off the circuit inside it, or on it facing anywhere
        return tuple(sample_starts(track, "floor_inside", "any", 4, rng) + sample_starts(track, "lane", "any", 4, rng))
    return tuple(sample_starts(track, "floor_outside", "any", 8, rng))

EXIT_SPEEDS = (0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1)
CRUISE_SPEEDS = (0.05, 0.075, 0.1, 0.125, 0.15)
TURN_RATES = (0.25, 0.5, 1.0, 1.5, 2.0)


@dataclass(frozen=True)
class Case:
    key: str
    title: str
    machine: str  # file name in machines/
    overrides: dict = field(default_factory=dict)
    claim: str = ""
    source: str = ""  # where the claim comes from: 'report §VI test 1', 'beyond the report'
    metric: str = "good_fraction"  # see stress.METRICS
    rule: tuple = (">", 0.9)  # the claim as a test on the metric's estimate
    starts: str | None = None  # a key of STARTS, or None for the track's own start
    group: str = "report"
    track: str = "square"  # the lane cases follow `thymio-fsm stress --track`; the line cases keep theirs
    run_for: float | None = None  # simulated s of each run, for a case without laps (an arena's)
    walls: bool = False  # walls at the track's border, as --walls

    def passes(self, value: float) -> bool:
        op, bound = self.rule
        return {">": value > bound, ">=": value >= bound, "<=": value <= bound, "==": value == bound}[op]

    @property
    def rule_text(self) -> str:
        op, bound = self.rule
        if self.metric in ("good_fraction", "good_after_found", "runs_found", "first_good_within_2", "collision_free"):
            return f"{op} {100 * bound:g} %"
        return f"{op} {bound:g}"


REPORT = (
    Case("baseline", "baseline: square_track, exit 0.01 m/s", "square_track.yaml",
         claim="> 90 % good-quality laps, indefinitely", source="report §I, §IV"),
    Case("no_adjust", "no adjustment (exit alignment and fallback off)", "no_adjust.yaml",
         claim="no more than 6-7 good laps before the path is lost", source="report §IV",
         metric="good_before_first_bad", rule=("<=", 7)),
    Case("exit_0.01", "Test 1: exit speed 0.01 m/s", "square_track.yaml", {"exit_speed": 0.01},
         claim="> 90 % good laps", source="report §VI test 1"),
    Case("exit_0.1", "Test 1: exit speed 0.1 m/s", "stress_exit_fast.yaml",
         claim="<= 10 % good laps", source="report §VI test 1", rule=("<=", 0.10)),
    Case("turn_100", "Test 2: a 100 deg turn instead of 90 deg", "stress_turn_100.yaml",
         claim="about 90 % good laps", source="report §VI test 2", rule=(">=", 0.85)),
    Case("strange_start", "Test 3: strange start (off the circuit, facing out) with the 100 deg turn",
         "stress_turn_100.yaml", claim="finds the path, good laps after about one lap", source="report §VI test 3",
         metric="first_good_within_2", rule=(">=", 0.9), starts="strange"),
    Case("outside_square", "start outside the square", "square_track.yaml",
         claim="cannot find the track (the one case it cannot handle)", source="report §VII",
         metric="runs_found", rule=("==", 0.0), starts="outside"),
)
BEYOND = (
    Case("lost_robot", "lost robot: spiral search, started outside the square", "lost_robot.yaml",
         claim="finds the track from outside, then > 90 % good laps", source="beyond the report (§VII idea)",
         metric="good_after_found", rule=(">", 0.9), starts="outside", group="beyond"),
    Case("fast_exit", "fast exit: landed turn + edge re-find, exit 0.1 m/s", "fast_exit.yaml",
         claim="> 90 % good laps at 0.1 m/s, two sensors, 10 Hz", source="beyond the report (§VI test 1)",
         group="beyond"),
    Case("line_oval", "a second behaviour: line_follower on the oval", "line_follower.yaml",
         claim="> 90 % good laps", source="beyond the report (issue 10)", group="beyond", track="oval"),
    Case("line_figure8", "line_follower on the figure-8 (a path that crosses itself)", "line_follower.yaml",
         claim="> 90 % good laps", source="beyond the report (issue 10)", group="beyond", track="figure8"),
    Case("square_lit", "square_lit: square_track with its state on its LEDs", "square_lit.yaml",
         claim="> 90 % good laps, as square_track (the LEDs change nothing else)", source="beyond the report (issue 28)",
         group="beyond"),
    Case("firmware_oval", "the firmware's line follower (firmware_line, 50 Hz) on the oval", "firmware_line.yaml",
         claim="> 90 % good laps, as the firmware's port in Enki", source="beyond the report (issue 28)",
         group="beyond", track="oval"),
    Case("firmware_figure8", "firmware_line on the figure-8", "firmware_line.yaml",
         claim="> 90 % good laps, as the firmware's port in Enki", source="beyond the report (issue 28)",
         group="beyond", track="figure8"),
    Case("square_obstacles", "square_obstacles: a box on a lane, and the robot goes round it", "square_obstacles.yaml",
         claim=">= 90 % good laps with a box on a lane", source="beyond the report (§VII idea, issue 29)",
         rule=(">=", 0.9), group="beyond", track="square_box"),
    Case("explorer_boxes", "explorer: the firmware's obstacle avoidance, 8 boxes in a 2 x 2 m arena, 10 minutes",
         "explorer.yaml", claim="no collision in any run", source="beyond the report (issue 29)",
         metric="collision_free", rule=("==", 1.0), group="beyond", track="boxes", run_for=600.0, walls=True,
         starts="clear"),
)
# Issue 30: the report's §III-§V taken literally (machines/report_as_written.yaml), on the report's
# own rows, beside square_track's: does the report's algorithm reproduce the report's claims?
AS_WRITTEN = (
    Case("written_baseline", "as written: baseline, exit 0.01 m/s", "report_as_written.yaml",
         claim="> 90 % good-quality laps, indefinitely", source="report §I, §IV", group="as_written"),
    Case("written_no_adjust", "as written: no adjustment (rotation and fallback off)", "report_no_adjust.yaml",
         claim="no more than 6-7 good laps before the path is lost", source="report §IV",
         metric="good_before_first_bad", rule=("<=", 7), group="as_written"),
    Case("written_exit_0.1", "as written: Test 1, exit speed 0.1 m/s", "report_as_written.yaml",
         {"exit_speed": 0.1}, claim="<= 10 % good laps", source="report §VI test 1", rule=("<=", 0.10),
         group="as_written"),
    Case("written_turn_100", "as written: Test 2, a 100 deg turn", "report_as_written.yaml",
         {"turn_angle": math.radians(100)}, claim="about 90 % good laps", source="report §VI test 2",
         rule=(">=", 0.85), group="as_written"),
    Case("written_strange_start", "as written: Test 3, strange start with the 100 deg turn", "report_as_written.yaml",
         {"turn_angle": math.radians(100)}, claim="finds the path, good laps after about one lap",
         source="report §VI test 3", metric="first_good_within_2", rule=(">=", 0.9), starts="strange",
         group="as_written"),
)
LINE_SPEEDS = (0.05, 0.075, 0.1, 0.125, 0.15)


def sweeps() -> tuple[Case, ...]:
    out = []
    for v in EXIT_SPEEDS:
        out.append(Case(f"sweep_exit_{v:g}", f"square_track, exit {v:g} m/s", "square_track.yaml",
                        {"exit_speed": v}, group="sweep_exit"))
        out.append(Case(f"sweep_fast_exit_{v:g}", f"fast_exit, exit {v:g} m/s", "fast_exit.yaml",
                        {"exit_speed": v}, group="sweep_fast_exit"))
    for v in CRUISE_SPEEDS:
        out.append(Case(f"sweep_cruise_{v:g}", f"square_track, cruise {v:g} m/s", "square_track.yaml",
                        {"cruise_speed": v}, group="sweep_cruise"))
    for w in TURN_RATES:
        out.append(Case(f"sweep_turn_{w:g}", f"square_track, turn rate {w:g} rad/s", "square_track.yaml",
                        {"turn_rate": w}, group="sweep_turn"))
    for v in LINE_SPEEDS:
        out.append(Case(f"sweep_line_{v:g}", f"line_follower on the oval, {v:g} m/s", "line_follower.yaml",
                        {"cruise_speed": v}, group="sweep_line", track="oval"))
    return tuple(out)


ALL = REPORT + BEYOND + AS_WRITTEN + sweeps()
# cases the fidelity table runs against Enki but the stress table does not: they state no claim
FIDELITY = (
    Case("line_hairpin", "line_follower on the hairpin (5 and 6 cm arcs)", "line_follower.yaml",
         source="issue 30: tight curves", group="fidelity", track="hairpin"),
)


# ---------------------------------------------------------------- a user's machine
BASE_MACHINE = "square_track.yaml"  # the machine the lane cases are written for


def variant_params(machine: str, machines_dir: str) -> dict | None:
    """The params a case's machine file changes from square_track, or None when it changes more
    (states, snapshots) and so cannot be applied to another machine by overrides."""
    if machine == BASE_MACHINE:
        return {}
    import yaml

    import thymio_fsm
    path = os.path.join(machines_dir, machine)
    with open(path, encoding="utf-8") as fh:
        raw = yaml.safe_load(fh)  # one of this package's own files, not a user's
    params = raw.get("params") or {}
    if raw.get("extends") != BASE_MACHINE or set(raw) - {"extends", "name", "params"} or None in params.values():
        return None
    spec = thymio_fsm.load_spec(path)
    return {k: spec.params[k].value for k in params}


def for_machine(cases, machine: str, machines_dir: str) -> tuple[list[Case], list[str]]:
    """The cases that stress a user's MACHINE in square_track's place: those that run square_track,
    or a file that only changes its params (Test 1's exit speed, Test 2's 100 deg turn), with those
    params as overrides. Returns (cases, why each other case was left out)."""
    import thymio_fsm
    spec = thymio_fsm.load_spec(machine)
    kept, left_out = [], []
    variants: dict = {}
    for case in cases:
        if case.machine not in variants:
            variants[case.machine] = variant_params(case.machine, machines_dir)
        params = variants[case.machine]
        if params is None:
            left_out.append(f"{case.key}: it runs {case.machine}, not a params change of {BASE_MACHINE}")
            continue
        overrides = {**params, **case.overrides}
        missing = sorted(k for k in overrides if k not in spec.params)
        if missing:
            left_out.append(f"{case.key}: machine {spec.name!r} has no param {', '.join(missing)}")
            continue
        kept.append(replace(case, machine=os.path.abspath(machine), overrides=overrides,
                            title=case.title.replace("square_track", spec.name)))
    return kept, left_out


__all__ = ["STRANGE_STARTS", "OUTSIDE_STARTS", "STARTS", "CLEAR", "clear_starts", "REPORT_SQUARES", "starts_on", "EXIT_SPEEDS", "CRUISE_SPEEDS",
           "TURN_RATES", "Case", "REPORT", "BEYOND", "AS_WRITTEN", "LINE_SPEEDS", "sweeps", "ALL", "FIDELITY", "BASE_MACHINE",
           "variant_params", "for_machine"]
