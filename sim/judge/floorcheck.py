"""Does a machine read this floor? Checked before a run: the track's colours against the machine's.

The track names its colours as machines do. Every colour the floor shows that the machine compares
a sensor with must be classed by the machine as the colour of the same name, and no other colour
the floor shows may be classed as one the machine compares with, or the machine would drive on a floor it misreads (a
floor of 938 where it expects 1023 reads as nothing, and its safety net never fires).
"""
from __future__ import annotations

import math

from thymio_fsm.errors import ThymioFSMError

from sim.world.footprints import footprint_of


class FloorMismatch(ThymioFSMError, ValueError):
    """The machine would misread the floor it is about to run on."""


def read_as(robot, painted):
    """What a robot's sensor reads on a uniform patch painted ``painted``: its footprint's ``reads``
    (the same for a linear sensor; Enki's response of the texture's grey, 60..944 only)."""
    if robot is None:
        return painted
    return int(round(footprint_of(robot).reads(painted)))


def corner_turns(track) -> list[float]:
    """The angle (radians, positive) the path turns at each corner square of a lane track."""
    c = track.corners
    out = []
    for k in range(len(c)):
        (px, py), (cx, cy), (nx, ny) = c[k - 1], c[k], c[(k + 1) % len(c)]
        turn = math.atan2(ny - cy, nx - cx) - math.atan2(cy - py, cx - px)
        out.append(abs((turn + math.pi) % (2 * math.pi) - math.pi))
    return out


def turn_warning(spec, track) -> str | None:
    """A machine's turn_angle against the corners it will turn at (a hexagon's are 60 deg)."""
    p = spec.params.get("turn_angle")
    if p is None or not track.corners:
        return None
    turns = sorted({round(math.degrees(t), 1) for t in corner_turns(track)})
    if all(abs(t - math.degrees(p.value)) <= 2.0 for t in turns):
        return None
    fix = f"; run it with --set turn_angle={turns[0]:g}deg" if len(turns) == 1 else \
        " (they differ: the machine turns the same angle at every corner)"
    return (f"machine {spec.name!r} has turn_angle {math.degrees(p.value):g} deg but track {track.name!r} turns "
            f"{' / '.join(f'{t:g}' for t in turns)} deg at its corners{fix}")


def check_floor(spec, track, robot=None, deliberate=()) -> list[str]:
    """Raise FloorMismatch naming every misread colour; return warnings (close colours, wrong widths, a
    turn_angle the corners do not turn). ``deliberate``: params set on purpose (a stress case's 100 deg
    turn), not warned about."""
    problems = []
    used = spec.colours_read()  # None: every colour counts (the machine compares sensors' colours)
    for name, painted in track.colours.items():
        reading = read_as(robot, painted)
        seen = spec.classify(reading)
        if seen == name or (used is not None and name not in used and seen not in used):
            continue  # read right, or a colour the machine never asks about read as another it never asks about
        machine_has = f"its {name} is {spec.colours[name]}" if name in spec.colours else f"it has no colour {name!r}"
        what = "nothing" if seen is None else f"{seen!r} ({spec.colours[seen]})"
        how = "" if reading == painted else f" through {robot.name}'s sensor (painted {painted})"
        problems.append(f"the floor's {name!r} reads {reading}{how}, which machine {spec.name!r} classes as {what} "
                        f"({machine_has}, tolerance {spec.colour_tolerance:g})")
    if problems:
        import os

        from sim.world.track import TRACKS_DIR
        ref = track.name if os.path.dirname(os.path.abspath(track.path)) == TRACKS_DIR else track.path
        sets = " ".join(f"--set {n}={read_as(robot, v)}" for n, v in track.colours.items()
                        if n in spec.colours and spec.colours[n] != read_as(robot, v))
        way = (f"give the machine this floor's colours ({sets}), or a colours: block from "
               f"'thymio-fsm calibrate --track {ref}'") if sets else \
            "name the track's colours as the machine does, or add them to the machine's colours:"
        raise FloorMismatch(f"track {track.name!r} and machine {spec.name!r} disagree on the floor:\n  "
                            + "\n  ".join(problems) + f"\n  way out: {way}")
    warnings = []
    noise = robot.sensor_noise if robot is not None else 0.0
    names = list(spec.colours)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            gap = abs(spec.colours[a] - spec.colours[b])
            need = 2 * spec.colour_tolerance + 3 * noise
            if gap < need:
                warnings.append(f"machine colours {a!r} ({spec.colours[a]}) and {b!r} ({spec.colours[b]}) are {gap} "
                                f"apart, less than 2 x tolerance + 3 x sensor noise ({need:g}): noisy readings of "
                                "one will be classed as the other")
    missing = sorted((used if used is not None else set(spec.colours)) - set(track.colours))
    if missing and track.colours:
        warnings.append(f"machine {spec.name!r} compares its sensors with {', '.join(map(repr, missing))}, which "
                        f"track {track.name!r} does not show (it shows {', '.join(map(repr, track.colours))})")
    turn = turn_warning(spec, track) if "turn_angle" not in deliberate else None
    if turn:
        warnings.append(turn)
    for param in ("lane_width", "line_width"):
        if param in deliberate:
            continue
        p = spec.params.get(param)
        if p is not None and track.width and abs(p.value - track.width) > 0.001:
            warnings.append(f"machine {spec.name!r} has {param} {p.value:g} m but track {track.name!r} is "
                            f"{track.width:g} m wide; run it with --set {param}={track.width:g}m")
    return warnings


__all__ = ["FloorMismatch", "read_as", "corner_turns", "turn_warning", "check_floor"]
