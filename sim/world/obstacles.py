"""A track's obstacles (``obstacles:`` in a track file; docs/tracks.md): what the proximity sensors
see (sim/physics/proximity.py) and what stops a robot that drives into it.

    obstacles:
      - {box: [0.4 m, 0.2 m], size: [12 cm, 6 cm], angle: 30 deg}
      - {cylinder: [-0.3 m, 0.5 m], radius: 4 cm, height: 10 cm}

A box is centred on its point, ``size`` its length along ``angle`` and its width; a cylinder is
centred on its point. ``height`` defaults to 10 cm: the sensors, 3.4 cm up, see an obstacle at
least that tall, and the robot is stopped by any (it is 5.1 cm tall, and climbs nothing).
"""
from __future__ import annotations

import math

import numpy as np

from thymio_fsm.toolkit import YMap, YSeq, describe

from sim.physics import proximity as P

KEYS = {"box": ("box", "size", "angle", "height"), "cylinder": ("cylinder", "radius", "height")}
DEFAULT_HEIGHT = 0.10
MAX_OBSTACLES = 200  # a track file is untrusted input: bound what it makes every tick do
MAX_LENGTH = 100.0  # m: no obstacle's place or size beyond it (a number like 1e308 overflows the geometry)


def read_obstacles(r) -> P.Obstacles:
    """The ``obstacles:`` of a track file (a TrackReader), each checked at its place."""
    node = r.root.get("obstacles")
    if node is None:
        return P.Obstacles()
    if not isinstance(node, YSeq):
        r.err(node.loc, f"obstacles must be a list like [{{box: [0.4 m, 0.2 m], size: [12 cm, 6 cm]}}], got "
                        f"{describe(node)}")
        return P.Obstacles()
    if len(node.items) > MAX_OBSTACLES:
        r.err(node.loc, f"{len(node.items)} obstacles: a track may have at most {MAX_OBSTACLES}")
        return P.Obstacles()
    cylinders, cheights, polygons, pheights = [], [], [], []
    for item in node.items:
        kind = next((k for k in KEYS if isinstance(item, YMap) and k in item.items), None)
        if kind is None:
            r.err(item.loc, f"an obstacle is {{box: [x, y], size: [length, width]}} or {{cylinder: [x, y], "
                            f"radius: r}}, got {describe(item)}")
            continue
        for key in item.items:
            if key not in KEYS[kind]:
                r.err(item.key_loc(key), f"unknown key {key!r} in a {kind} obstacle; allowed: {', '.join(KEYS[kind])}")
        point = _bounded(r, item.items[kind][1], r.point(item.items[kind][1], f"{kind}'s position"), "position")
        height = _length(r, item, "height", DEFAULT_HEIGHT)
        if point is None or height is None:
            continue
        if kind == "cylinder":
            radius = _length(r, item, "radius", None)
            if radius is not None:
                cylinders.append((point[0], point[1], radius))
                cheights.append(height)
            continue
        size = item.items.get("size")
        if size is None or not isinstance(size[1], YSeq) or len(size[1].items) != 2:
            r.err(size[1].loc if size else item.loc, "a box's size is [length, width], like [12 cm, 6 cm]")
            continue
        sides = [_bounded(r, n, r.quantity(n, "length", "a box's size"), "size") for n in size[1].items]
        angle = 0.0
        if "angle" in item.items:
            angle = r.quantity(item.items["angle"][1], "angle", "a box's angle", positive=False)
        if None in sides or angle is None:
            continue
        polygons.append(P.box(point[0], point[1], sides[0], sides[1], angle))
        pheights.append(height)
    return P.Obstacles(np.array(cylinders, dtype=float).reshape(-1, 3), np.array(cheights, dtype=float),
                       tuple(polygons), tuple(pheights))


def _length(r, item, key, default):
    if key not in item.items:
        if default is None:
            r.err(item.loc, f"a cylinder needs its radius, like radius: 4 cm, got {describe(item)}")
        return default
    node = item.items[key][1]
    return _bounded(r, node, r.quantity(node, "length", f"an obstacle's {key}"), key)


def _bounded(r, node, value, what):
    """``value`` (a length, or an (x, y) point), or None with an error at ``node`` past MAX_LENGTH."""
    if value is None:
        return None
    if any(abs(v) > MAX_LENGTH for v in (value if isinstance(value, tuple) else (value,))):
        r.err(node.loc, f"an obstacle's {what} must be within {MAX_LENGTH:g} m, got {describe(node)}")
        return None
    return value


# how far along a lane or line a robot driving its middle has an obstacle in sight: its front
# sensors' 14 cm range past their 7.95 cm lead on the axle (sim/physics/proximity.py)
SIGHT = P.RANGE + float(P.SENSORS[2, 0])
MIN_STRETCH = 0.01  # m: a piece of a stretch shorter than this is not judged on its own


def outline_points(obstacles: P.Obstacles, step: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) points along every obstacle's outline, at most ``step`` apart, and (n,) the index of
    each one's obstacle (the cylinders first, then the polygons)."""
    pts, owner = [], []
    for cx, cy, r in obstacles.cylinders:
        k = max(8, int(math.ceil(2 * math.pi * r / step)))
        a = np.linspace(0.0, 2 * math.pi, k, endpoint=False)
        pts.append(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)]))
    for poly in obstacles.polygons:
        poly = np.asarray(poly, dtype=float)
        edges = []
        for a, b in zip(poly, np.roll(poly, -1, axis=0)):
            k = max(2, int(math.ceil(math.hypot(*(b - a)) / step)))
            edges.append(a + np.linspace(0.0, 1.0, k, endpoint=False)[:, None] * (b - a))
        pts.append(np.vstack(edges))
    for k, p in enumerate(pts):
        owner.append(np.full(len(p), k))
    if not pts:
        return np.zeros((0, 2)), np.zeros(0, dtype=int)
    return np.vstack(pts), np.concatenate(owner)


def stretches_clear_of(track, obstacles: P.Obstacles) -> tuple:
    """The track's judged stretches without the parts where an obstacle stands on the lane or line.

    Where a box stands on a lane its middle is the box's, so a lap cannot be judged there on the
    middle (report §IV's test): from where a robot on the middle first has the obstacle in sight
    (SIGHT before it) to as far past it, the stretch is not judged. The rest of it is, so a lap
    round a box is good only if the robot is back on the middle by then, and it must stay on the
    track (within its capture distance) all the way round. docs/tracks.md, "Obstacles"."""
    from sim.world.track_model import Stretch
    if track.centreline is None or not track.stretches:
        return track.stretches
    pts, owner = outline_points(obstacles)
    if not len(pts):
        return track.stretches
    s, _, d = track.centreline.project(pts[:, 0], pts[:, 1])
    length = track.centreline.length
    gaps = []  # (lo, hi) arc lengths left unjudged; lo may be below 0, hi past the length
    for k in np.unique(owner):
        on = (owner == k) & (d <= track.width / 2)
        if not on.any():
            continue
        ss = s[on]
        ss = ss[0] + (ss - ss[0] + length / 2) % length - length / 2  # unwrapped round the line's start
        gaps.append((float(ss.min()) - SIGHT, float(ss.max()) + SIGHT))
    out = []
    for st in track.stretches:
        pieces = [(st.lo, st.hi)]
        for lo, hi in gaps:
            for shift in (-length, 0.0, length):
                pieces = [q for a, b in pieces for q in ((a, min(b, lo + shift)), (max(a, hi + shift), b))
                          if q[1] - q[0] >= MIN_STRETCH]
        if pieces == [(st.lo, st.hi)]:
            out.append(st)
            continue
        for n, (a, b) in enumerate(pieces):
            out.append(Stretch(f"{st.name}, part {n + 1}", a, b, st.tolerance))
    return tuple(out)


def with_walls(obstacles: P.Obstacles, extent) -> P.Obstacles:
    """The same obstacles inside square walls at ``extent`` (x0, y0, x1, y1): the arena's border."""
    return P.Obstacles(obstacles.cylinders, obstacles.cylinder_heights, obstacles.polygons, obstacles.polygon_heights,
                       tuple(extent), obstacles.polygon_discs)


def touches(x: float, y: float, yaw: float, obstacles: P.Obstacles) -> bool:
    """Whether a Thymio at this pose overlaps an obstacle (its outline as Enki's: proximity.thymio_hull)."""
    if not len(obstacles.cylinders) and not obstacles.polygons:
        return False
    hull = P.thymio_hull(x, y, yaw)
    for cx, cy, radius in obstacles.cylinders:
        if math.hypot(cx - x, cy - y) <= radius + P.HULL_RADIUS and _polygon_circle(hull, cx, cy, radius):
            return True
    for poly in obstacles.polygons:
        if _polygons_overlap(hull, np.asarray(poly, dtype=float)):
            return True
    return False


def _polygons_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Two convex polygons overlap unless an edge's normal separates them (separating axes)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for ex, ey in edges:
            n = np.array([-ey, ex])
            pa, pb = a @ n, b @ n
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _polygon_circle(poly: np.ndarray, cx: float, cy: float, r: float) -> bool:
    """A convex counter-clockwise polygon and a disc overlap: the centre inside, or an edge within r."""
    p, q = poly, np.roll(poly, -1, axis=0)
    e = q - p
    inside = np.all(e[:, 0] * (cy - p[:, 1]) - e[:, 1] * (cx - p[:, 0]) >= 0)
    if inside:
        return True
    t = np.clip(((cx - p[:, 0]) * e[:, 0] + (cy - p[:, 1]) * e[:, 1]) / np.maximum((e * e).sum(axis=1), 1e-18), 0, 1)
    d2 = (p[:, 0] + t * e[:, 0] - cx) ** 2 + (p[:, 1] + t * e[:, 1] - cy) ** 2
    return bool(d2.min() <= r * r)


__all__ = ["read_obstacles", "with_walls", "touches", "SIGHT", "outline_points", "stretches_clear_of", "KEYS", "DEFAULT_HEIGHT", "MAX_OBSTACLES"]
