"""Hypothesis strategies for start poses on any track: the usual way to fuzz a behaviour.

    from hypothesis import given
    from sim.judge.strategies import start_poses
    from sim.world.track import load_track

    TRACK = load_track("square")          # or "rectangle", "oval", a track file of your own

    @given(start_poses(TRACK, where="lane", heading="along"))
    def test_laps_from_any_lane_start(start): ...
"""
from __future__ import annotations

import math

from hypothesis import strategies as st

from thymio_fsm.errors import UsageError

from sim.judge.places import HEADING, WHERE, heading_along, place, place_near
from sim.world.track import NoCentreline, Track


def replay_line(machine, args_like, seed, start, laps=None, max_time=None, track=None) -> str:
    """The exact command that replays a run: printed with every counterexample. The start is written
    to full precision (repr), and --laps and --max-time whenever the run had its own: a run cut at
    600 s and one given the default time end with different lap counts."""
    sets = "".join(f" --set {k}={v}" for k, v in (getattr(args_like, "overrides", None) or {}).items())
    return (f"thymio-fsm run {machine} --seed {seed} --start={float(start[0])!r},{float(start[1])!r},"
            f"{float(start[2])!r}" + (f" --track {track}" if track else "") + (f" --laps {laps}" if laps else "")
            + (f" --max-time {max_time:g}" if max_time else "") + sets)

__all__ = ["start_poses", "describe_start", "WHERE", "HEADING", "replay_line"]


def start_poses(track: Track, where: str = "lane", heading: str = "along", spread_deg: float = 30.0,
                near: float = 0.10):
    """(x, y, yaw) start poses.

    where: lane (on a lane between its corner squares, or on a path's line), corner (in a corner
    square of a lane track), floor_inside (the floor inside the circuit), floor_outside (floor
    within 0.3 m outside it), near_track (on the track or on the floor within ``near`` metres of
    it), anywhere (anywhere on the floor raster).
    heading: along (the direction of travel of the nearest stretch of track, within
    +-spread_deg), any.
    """
    if where not in WHERE:
        raise UsageError(f"where must be one of {', '.join(WHERE)}, got {where!r}")
    if heading not in HEADING:
        raise UsageError(f"heading must be one of {', '.join(HEADING)}, got {heading!r}")
    if not track.can_count_laps:
        raise NoCentreline(track.name, f"place {where} starts")
    if where == "corner" and not track.corners:
        raise UsageError(f"track {track.name!r} has no corner squares; where='corner' needs a lane track")
    unit = st.floats(0.0, 1.0)
    draws = st.tuples(unit, unit, unit)
    if where == "near_track":
        point = draws.map(lambda u: place_near(track, near, u))
    else:
        point = draws.map(lambda u: place(track, where, u)).filter(lambda p: p is not None)
    if heading == "any":
        yaw = st.floats(-math.pi, math.pi)
        return st.tuples(point, yaw).map(lambda p: (p[0][0], p[0][1], p[1]))
    offset = st.floats(-math.radians(spread_deg), math.radians(spread_deg))
    return st.tuples(point, offset).map(lambda p: (p[0][0], p[0][1], heading_along(track, *p[0]) + p[1]))


def describe_start(machine: str, start, seed: int, overrides=None, track: str | None = None, laps=None,
                   max_time=None) -> str:
    """A counterexample as a user can replay it: start=(x, y, yaw), seed=s, and the exact command
    (give the run's laps and max_time, so that the command runs the same run)."""

    class A:
        pass
    a = A()
    a.overrides = overrides or {}
    line = replay_line(machine, a, seed, start, laps=laps, max_time=max_time, track=track)
    return f"start=({start[0]:.6g}, {start[1]:.6g}, {start[2]:.6g}), seed={seed}\nreplay: {line}"
