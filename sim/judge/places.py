"""Where a robot can be put on any track: on a lane or line, in a corner, on the floor inside or
outside the circuit, near it. Pure geometry from the centre-line, shared by the hypothesis
strategies (sim/judge/strategies.py), the stress starts on other tracks and the recovery sweep.

Each place maps three uniform numbers in [0, 1] to a point, or to None where a draw falls
outside the place (a draw the caller skips), so hypothesis and a seeded numpy Generator draw
from the same places.
"""
from __future__ import annotations

import math

import numpy as np

from thymio_fsm.errors import UsageError

from sim.world.track import NoCentreline

WHERE = ("lane", "corner", "floor_inside", "floor_outside", "near_track", "anywhere")
HEADING = ("along", "any")
OUTSIDE_BAND = 0.3  # floor_outside: up to this far beyond the track's outer edge


def band_distance(track, x, y) -> float:
    """Distance from a point to the painted band of the track (0 on it)."""
    d = float(track.centreline.distance(x, y))
    return max(0.0, d - track.width / 2)


def where_is(track, x, y) -> str:
    """'on the track', 'floor inside' or 'floor outside'."""
    if band_distance(track, x, y) == 0.0 or track.value_at(x, y) != track.floor_value:
        return "on the track"
    return "floor inside" if bool(track.centreline.contains(x, y)) else "floor outside"


def _blue_parts(track):
    """(lo, hi) arc lengths of each lane between its corner squares (a judged stretch is the middle 60 %)."""
    out = []
    for st in track.stretches:
        pad = (st.hi - st.lo) / 3 if track.corners else 0.0
        out.append((st.lo - pad, st.hi + pad))
    return out


def _box(track, where: str):
    """The box a place's points are drawn in: the track's extent, cut to where the place can be.
    Drawn from the whole extent, 'floor_inside' was a tenth of the draws on the square, and
    hypothesis' filter health check failed on smaller circuits."""
    x0, x1, y0, y1 = track.extent
    if where == "anywhere":
        return x0, x1, y0, y1
    p = track.centreline.points
    grow = -track.width / 2 if where == "floor_inside" else track.width / 2 + OUTSIDE_BAND
    bx0, by0 = p.min(axis=0) - grow
    bx1, by1 = p.max(axis=0) + grow
    return max(x0, float(bx0)), min(x1, float(bx1)), max(y0, float(by0)), min(y1, float(by1))


def place(track, where: str, u):
    """A point of ``where`` for three uniform numbers ``u``, or None."""
    line, w = track.centreline, track.width
    a, b, c = u
    if where == "lane":
        parts = _blue_parts(track) if track.corners else [(0.0, line.length)]
        lo, hi = parts[min(int(a * len(parts)), len(parts) - 1)]
        x, y, h = line.at(lo + b * (hi - lo))
        lat = (c - 0.5) * w
        return float(x - math.sin(h) * lat), float(y + math.cos(h) * lat)
    if where == "corner":
        if not track.corners:
            raise UsageError(f"track {track.name!r} has no corner squares; where='corner' needs a lane track")
        k = min(int(a * len(track.corners)), len(track.corners) - 1)
        cx, cy = track.corners[k]
        px, py = track.corners[k - 1]
        h = math.atan2(cy - py, cx - px)
        da, dl = (b - 0.5) * w, (c - 0.5) * w
        return cx + math.cos(h) * da - math.sin(h) * dl, cy + math.sin(h) * da + math.cos(h) * dl
    if where in ("floor_inside", "floor_outside", "anywhere"):
        x0, x1, y0, y1 = _box(track, where)
        x, y = x0 + a * (x1 - x0), y0 + b * (y1 - y0)
        if where == "anywhere":
            return x, y
        if band_distance(track, x, y) == 0.0 or track.value_at(x, y) != track.floor_value:
            return None
        inside = bool(line.contains(x, y))
        if where == "floor_inside":
            return (x, y) if inside else None
        return (x, y) if not inside and band_distance(track, x, y) <= OUTSIDE_BAND else None
    if where == "near_track":
        raise UsageError("near_track takes a distance: use place_near")
    raise UsageError(f"where must be one of {', '.join(WHERE)}, got {where!r}")


def place_near(track, near: float, u):
    """A point on the track or on the floor within ``near`` of it."""
    a, b, _ = u
    x, y, h = track.centreline.at(a * track.centreline.length)
    lat = (b - 0.5) * (track.width + 2 * near)
    return float(x - math.sin(h) * lat), float(y + math.cos(h) * lat)


def heading_along(track, x, y) -> float:
    """The travel direction of the centre-line nearest to a point."""
    s, _, _ = track.centreline.project(x, y)
    return float(track.centreline.at(s)[2])


def sample_starts(track, where: str, heading: str, n: int, rng: np.random.Generator, spread_deg: float = 30.0,
                  near: float = 0.10) -> list[tuple[float, float, float]]:
    """``n`` start poses drawn from a seeded Generator (the stress rows and the recovery sweep)."""
    if not track.can_count_laps:
        raise NoCentreline(track.name, f"place {where} starts")
    out = []
    for _ in range(1000 * n):
        if len(out) == n:
            break
        u = tuple(rng.random(3))
        p = place_near(track, near, u) if where == "near_track" else place(track, where, u)
        if p is None:
            continue
        if heading == "any":
            yaw = float(rng.uniform(-math.pi, math.pi))
        else:
            yaw = heading_along(track, *p) + math.radians(float(rng.uniform(-spread_deg, spread_deg)))
        out.append((p[0], p[1], yaw))
    if len(out) < n:
        raise UsageError(f"track {track.name!r} has too little {where.replace('_', ' ')} to place {n} starts")
    return out


__all__ = ["WHERE", "HEADING", "OUTSIDE_BAND", "band_distance", "where_is", "place", "place_near", "heading_along",
           "sample_starts"]
