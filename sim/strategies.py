"""Hypothesis strategies for start poses on a track: the usual way to fuzz a behaviour.

    from hypothesis import given
    from sim.strategies import start_poses
    from sim.track import load_track

    TRACK = load_track("square")

    @given(start_poses(TRACK, where="lane", heading="along"))
    def test_laps_from_any_lane_start(start): ...
"""
from __future__ import annotations

import math

from hypothesis import strategies as st

from .track import Track

WHERE = ("lane", "corner", "floor_inside", "floor_outside", "near_track", "anywhere")
HEADING = ("along", "any")


def _lane_heading(lane) -> float:
    dx, dy = lane.direction
    return math.atan2(dy, dx)


def _nearest_lane(track: Track, x: float, y: float):
    def distance(lane):
        along, lat = lane.frame(x, y)
        along = min(max(float(along), 0.0), lane.length)
        dx, dy = lane.direction
        px, py = lane.start[0] + dx * along, lane.start[1] + dy * along
        return math.hypot(x - px, y - py)
    return min(track.lanes, key=distance)


def _track_distance(track: Track, x: float, y: float) -> float:
    """Distance from a point to the nearest painted track (0 on it), from the lane geometry."""
    best = math.inf
    for lane in track.lanes:
        along, lat = lane.frame(x, y)
        along, lat = float(along), float(lat)
        h = lane.width / 2
        da = max(-h - along, 0.0, along - (lane.length + h))
        dl = max(abs(lat) - h, 0.0)
        best = min(best, math.hypot(da, dl))
    return best


def start_poses(track: Track, where: str = "lane", heading: str = "along", spread_deg: float = 30.0,
                near: float = 0.10):
    """(x, y, yaw) start poses.

    where: lane (on a blue lane), corner (in a corner square), floor_inside (the floor inside the
    square), floor_outside (floor within 0.3 m outside it), near_track (on the track or on the floor
    within ``near`` metres of it), anywhere (anywhere on the floor raster).
    heading: along (the direction of travel of the nearest lane, within +-spread_deg), any.
    """
    if where not in WHERE:
        raise ValueError(f"where must be one of {', '.join(WHERE)}, got {where!r}")
    if heading not in HEADING:
        raise ValueError(f"heading must be one of {', '.join(HEADING)}, got {heading!r}")
    if not track.lanes:
        raise ValueError("this track has no lane geometry to place starts on")
    w = track.lane_width
    unit = st.floats(0.0, 1.0)
    side = st.sampled_from(track.lanes)

    def on_lane(args):
        lane, a, b = args
        dx, dy = lane.direction
        along = w / 2 + a * (lane.length - w)
        lat = (b - 0.5) * w
        return lane.start[0] + dx * along - dy * lat, lane.start[1] + dy * along + dx * lat

    def in_corner(args):
        lane, a, b = args
        return lane.start[0] + (a - 0.5) * w, lane.start[1] + (b - 0.5) * w

    xs = [lane.start[0] for lane in track.lanes]
    ys = [lane.start[1] for lane in track.lanes]
    inner = (min(xs) + w / 2, max(xs) - w / 2, min(ys) + w / 2, max(ys) - w / 2)
    outer = (min(xs) - w / 2, max(xs) + w / 2, min(ys) - w / 2, max(ys) + w / 2)
    x0, x1, y0, y1 = track.extent

    if where == "lane":
        point = st.tuples(side, unit, unit).map(on_lane)
    elif where == "corner":
        point = st.tuples(side, unit, unit).map(in_corner)
    elif where == "floor_inside":
        point = st.tuples(st.floats(inner[0] + 0.005, inner[1] - 0.005), st.floats(inner[2] + 0.005, inner[3] - 0.005))
    elif where == "floor_outside":
        band = 0.3
        point = st.tuples(st.floats(outer[0] - band, outer[1] + band), st.floats(outer[2] - band, outer[3] + band)) \
            .filter(lambda p: not (outer[0] <= p[0] <= outer[1] and outer[2] <= p[1] <= outer[3]))
    elif where == "near_track":
        point = st.tuples(st.floats(outer[0] - near, outer[1] + near), st.floats(outer[2] - near, outer[3] + near)) \
            .filter(lambda p: _track_distance(track, *p) <= near)
    else:
        point = st.tuples(st.floats(x0, x1), st.floats(y0, y1))

    if heading == "any":
        yaw = st.floats(-math.pi, math.pi)
        return st.tuples(point, yaw).map(lambda p: (p[0][0], p[0][1], p[1]))
    offset = st.floats(-math.radians(spread_deg), math.radians(spread_deg))
    return st.tuples(point, offset).map(
        lambda p: (p[0][0], p[0][1], _lane_heading(_nearest_lane(track, *p[0])) + p[1]))


def describe_start(machine: str, start, seed: int, overrides=None) -> str:
    """A counterexample as a user can replay it: start=(x, y, yaw), seed=s, and the exact command."""
    from .cli import replay_line

    class A:
        pass
    a = A()
    a.overrides = overrides or {}
    return (f"start=({start[0]:.6g}, {start[1]:.6g}, {start[2]:.6g}), seed={seed}\n"
            f"replay: {replay_line(machine, a, seed, start)}")
