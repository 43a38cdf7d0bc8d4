"""The kinds of track a file can describe, one class each, in a registry keyed by ``kind:``.

square and rectangle are lane tracks with fixed shapes; lanes is any closed polygon of straight
lanes with a corner square at each corner; path is a line or band along a closed curve of
straights and arcs; image is a painted PNG, with optional lane or path geometry for laps.
Each kind returns a Track: the painted raster, the centre-line and the judged stretches.
"""
from __future__ import annotations

import math

import numpy as np

from thymio_fsm.toolkit import DEFAULT_COLOURS
from thymio_fsm.toolkit import YMap, YSeq, describe

from sim.world.centreline import Centreline, polyline_from_segments
from sim.world.track_model import Stretch, Track, TrackReader

KINDS: dict[str, type] = {}

# report §IV: a good-quality lap crosses each lane "on the middle of them", made measurable: over
# the central 60 % of each lane's blue part, the robot's centre stays in the middle third of the width
JUDGED = (0.2, 0.8)
MIDDLE = 1.0 / 6.0
MIN_LAP = 0.3  # m: the shortest centre-line a track may have (the Thymio is 11 cm long; square_20cm's is 80 cm)
MIN_TURN_DEG = 5  # a lanes track's corners turn at least this much (and at most 180 less it)
SENSOR_REACH = 0.075  # the ground sensors lead the axle by 7.2 cm: what a robot turning in place can see
LANE_COLOURS = dict(DEFAULT_COLOURS)  # report §II (CoppeliaSim): the machines' defaults, named once
LANE_ROLES = {"lane": "blue", "corner": "red", "floor": "floor"}
LINE_COLOURS = {"black": 76, "white": 938}  # Enki's Thymio over black and white paper (THYMIO.md)
LINE_ROLES = {"line": "black", "floor": "white"}


def register(cls):
    """Register a kind written without TrackKind (a subclass of TrackKind registers itself)."""
    KINDS[cls.name] = cls
    return cls


class TrackKind:
    """One kind of track file: its ``name`` (the file's ``kind:``), the ``keys`` it may have, and
    ``build(reader) -> Track | None``. A subclass with a ``name`` registers itself in KINDS, so a new
    kind is one class (docs/tracks.md lists the keys of each)."""

    name = ""
    keys: tuple = ()
    default_colours: dict = {}
    default_roles: dict = {}
    default_resolution = 0.001

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("name"):
            KINDS[cls.name] = cls

    @classmethod
    def common(cls, r: TrackReader, check_keys: bool = True):
        """What every kind reads the same way: its keys checked, then (colours, roles, resolution)."""
        if check_keys:
            r.check_keys(cls.keys)
        colours = r.colours(cls.default_colours)
        roles = r.roles(colours, cls.default_roles)
        return colours, roles, r.resolution(cls.default_resolution)

    @classmethod
    def build(cls, r: TrackReader):  # pragma: no cover - each kind has its own
        raise NotImplementedError


# ---------------------------------------------------------------- painting
class Canvas:
    """A raster over a world rectangle, painted shape by shape, each inside its bounding box."""

    def __init__(self, x0, y0, x1, y1, res, value):
        self.res = res
        self.cols = int(math.ceil((x1 - x0) / res))
        self.rows = int(math.ceil((y1 - y0) / res))
        self.origin = (x0, y0)
        self.raster = np.full((self.rows, self.cols), float(value), dtype=np.float32)

    def paint(self, box, inside, value):
        """Set every pixel whose centre is in ``box`` (x0, y0, x1, y1) and where inside(X, Y) holds."""
        x0, y0, x1, y1 = box
        j0 = max(0, int((x0 - self.origin[0]) / self.res))
        j1 = min(self.cols, int(math.ceil((x1 - self.origin[0]) / self.res)) + 1)
        i0 = max(0, int((y0 - self.origin[1]) / self.res))
        i1 = min(self.rows, int(math.ceil((y1 - self.origin[1]) / self.res)) + 1)
        if j0 >= j1 or i0 >= i1:
            return
        X = self.origin[0] + (np.arange(j0, j1) + 0.5) * self.res
        Y = self.origin[1] + (np.arange(i0, i1) + 0.5) * self.res
        X, Y = np.meshgrid(X, Y)
        self.raster[i0:i1, j0:j1][inside(X, Y)] = value


def _frame(X, Y, origin, direction):
    (ox, oy), (dx, dy) = origin, direction
    px, py = X - ox, Y - oy
    return px * dx + py * dy, -px * dy + py * dx


def lane_geometry(corners, width):
    """Centre-line, judged stretches and default start of lanes joining ``corners`` in travel order."""
    line = Centreline(np.asarray(corners, dtype=float))
    n = len(line.seg_len)
    stretches = []
    for k in range(n):
        s0, L = float(line.s[k]), float(line.seg_len[k])
        blue = L - width
        stretches.append(Stretch(f"lane {k + 1}", s0 + width / 2 + JUDGED[0] * blue,
                                 s0 + width / 2 + JUDGED[1] * blue, width * MIDDLE))
    # on the first lane, past its corner square, facing along it (as the report's runs start)
    along = min(width + 0.1, float(line.seg_len[0]) / 2)
    x, y, h = line.at(along)
    return line, tuple(stretches), (float(x), float(y), float(h))


def paint_lanes(canvas, corners, width, lane_value, corner_value):
    pts = [tuple(map(float, c)) for c in corners]
    n, h = len(pts), width / 2
    for k in range(n):
        a, b = pts[k], pts[(k + 1) % n]
        L = math.hypot(b[0] - a[0], b[1] - a[1])
        d = ((b[0] - a[0]) / L, (b[1] - a[1]) / L)
        box = (min(a[0], b[0]) - h, min(a[1], b[1]) - h, max(a[0], b[0]) + h, max(a[1], b[1]) + h)

        def on_lane(X, Y, a=a, d=d, L=L):
            along, lat = _frame(X, Y, a, d)
            return (along >= 0) & (along <= L) & (np.abs(lat) <= h)
        canvas.paint(box, on_lane, lane_value)
    for k in range(n):
        prev, c, nxt = pts[k - 1], pts[k], pts[(k + 1) % n]
        din = np.subtract(c, prev) / math.dist(c, prev)
        dout = np.subtract(nxt, c) / math.dist(nxt, c)
        r = h * math.sqrt(2)
        box = (c[0] - r, c[1] - r, c[0] + r, c[1] + r)

        # the squares of both lanes' ends, cut at the entry and exit edges, so that each edge is
        # square to its own lane: the exit alignment squares the robot to the lane it leaves on
        def in_corner(X, Y, c=c, din=din, dout=dout):
            ai, li = _frame(X, Y, c, din)
            ao, lo = _frame(X, Y, c, dout)
            # each square only as far past the corner as the other lane reaches (no spikes at sharp corners)
            sq_in = (np.abs(ai) <= h) & (np.abs(li) <= h) & ((ai <= 0) | (np.abs(lo) <= h))
            sq_out = (np.abs(ao) <= h) & (np.abs(lo) <= h) & ((ao >= 0) | (np.abs(li) <= h))
            return (sq_in | sq_out) & (ai >= -h) & (ao <= h)
        canvas.paint(box, in_corner, corner_value)


def paint_line(canvas, points, width, value):
    """A band of ``width`` along the closed polyline ``points`` (round joints)."""
    h = width / 2
    pts = np.asarray(points, dtype=float)
    for a, b in zip(pts, np.roll(pts, -1, axis=0)):
        L = math.dist(a, b)
        if L < 1e-12:
            continue
        d = (b - a) / L
        box = (min(a[0], b[0]) - h, min(a[1], b[1]) - h, max(a[0], b[0]) + h, max(a[1], b[1]) + h)

        def near(X, Y, a=a, d=d, L=L):
            along, lat = _frame(X, Y, a, d)
            along = np.clip(along, 0.0, L)
            return np.hypot(X - a[0] - along * d[0], Y - a[1] - along * d[1]) <= h
        canvas.paint(box, near, value)


# ---------------------------------------------------------------- kinds
class LaneKind(TrackKind):
    """Shared by the lane kinds: corner points -> painted lanes and corner squares."""

    keys = ("kind", "name", "lane_width", "margin", "resolution", "colours", "roles", "start")
    default_colours, default_roles = LANE_COLOURS, LANE_ROLES

    @classmethod
    def corners(cls, r: TrackReader):  # pragma: no cover - each kind has its own
        raise NotImplementedError

    @classmethod
    def build(cls, r: TrackReader):
        colours, roles, res = cls.common(r)
        width = r.length("lane_width", 0.25)
        margin = r.length("margin", 0.5)
        corners = cls.corners(r, width)
        if r.failed or corners is None:
            return None
        return lane_track(r, r.name(), cls.name, corners, width, margin, res, colours, roles)


def lane_track(r, name, kind, corners, width, margin, res, colours, roles):
    xs, ys = [c[0] for c in corners], [c[1] for c in corners]
    pad = width / 2 * math.sqrt(2) + margin
    x0, x1, y0, y1 = min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad
    if not r.check_size(x1 - x0, y1 - y0, res):
        return None
    canvas = Canvas(x0, y0, x1, y1, res, colours[roles["floor"]])
    paint_lanes(canvas, corners, width, colours[roles["lane"]], colours[roles["corner"]])
    line, stretches, start = lane_geometry(corners, width)
    used = {roles["floor"], roles["lane"], roles["corner"]}
    return Track(name, kind, canvas.raster, res, canvas.origin, {c: v for c, v in colours.items() if c in used},
                 roles, line, stretches, width, width / 2 + SENSOR_REACH, r.start(start),
                 tuple(tuple(map(float, c)) for c in corners))


class Square(LaneKind):
    """The report's circuit: four lanes on a square, corner centres ``side`` apart, travelled ccw
    (or ``direction: cw``)."""

    name = "square"
    keys = LaneKind.keys + ("side", "direction")

    @classmethod
    def corners(cls, r, width):
        s = r.length("side", 1.0) / 2
        return box_corners(r, s, s, width, "side", r.direction())


class Rectangle(LaneKind):
    """Four lanes on a rectangle ``width`` x ``height`` between corner centres, travelled ccw (or cw)."""

    name = "rectangle"
    keys = LaneKind.keys + ("width", "height", "direction")

    @classmethod
    def corners(cls, r, width):
        return box_corners(r, r.length("width", 2.5) / 2, r.length("height", 1.2) / 2, width, "width",
                           r.direction())


def box_corners(r, half_w, half_h, width, key, direction="ccw"):
    """Corner centres of an axis-aligned box from the lower left, counter-clockwise (``direction: ccw``,
    the report's way round) or clockwise."""
    if 2 * min(half_w, half_h) <= width:
        r.err(r.loc(key), f"the circuit ({2 * half_w:g} x {2 * half_h:g} m) must be longer on each side than "
                          f"lane_width ({width:g} m)")
        return None
    if 4 * (half_w + half_h) < MIN_LAP:
        r.err(r.loc(key), f"the lanes are {400 * (half_w + half_h):.3g} cm round, less than {100 * MIN_LAP:g} cm: a "
                          "lap shorter than a few of the robot's lengths cannot be followed nor judged")
        return None
    ccw = [(-half_w, -half_h), (half_w, -half_h), (half_w, half_h), (-half_w, half_h)]
    return ccw if direction == "ccw" else [ccw[0]] + ccw[:0:-1]


class Lanes(LaneKind):
    """Any closed polygon of straight lanes: ``corners`` in travel order."""

    name = "lanes"
    keys = LaneKind.keys + ("corners",)

    @classmethod
    def corners(cls, r, width):
        return read_corners(r, width)


def read_corners(r, width):
    node = r.root.get("corners")
    if not (isinstance(node, YSeq) and len(node.items) >= 3):
        r.err(r.loc("corners"), "corners must list at least 3 points [x, y] in travel order, like "
                                "[[0 m, 0 m], [1 m, 0 m], [0.5 m, 1 m]]")
        return None
    pts = [r.point(item, "a corner") for item in node.items]
    if None in pts:
        return None
    for k, (a, b) in enumerate(zip(pts, pts[1:] + pts[:1])):
        if math.dist(a, b) <= width:
            r.err(node.items[k].loc, f"corners {k + 1} and {(k + 1) % len(pts) + 1} are {math.dist(a, b):.3g} m "
                                     f"apart, no more than a lane width ({width:g} m): the lane between them has no blue")
            return None
    n = len(pts)
    for k in range(n):  # a corner must turn: none on the line through its neighbours, none turning back on it
        (ax, ay), (bx, by), (cx, cy) = pts[k - 1], pts[k], pts[(k + 1) % n]
        turn = math.degrees(math.atan2((bx - ax) * (cy - by) - (by - ay) * (cx - bx),
                                       (bx - ax) * (cx - bx) + (by - ay) * (cy - by)))
        if abs(turn) < MIN_TURN_DEG or abs(turn) > 180 - MIN_TURN_DEG:
            how = "on the line through its neighbours" if abs(turn) < MIN_TURN_DEG else "turning back the way it came"
            r.err(node.items[k].loc, f"corner {k + 1} is {how} (it turns {abs(turn):.1f} deg): a corner of lanes turns "
                                     f"between {MIN_TURN_DEG} and {180 - MIN_TURN_DEG} deg; drop it or move it")
            return None
    length = sum(math.dist(a, b) for a, b in zip(pts, pts[1:] + pts[:1]))
    if length < MIN_LAP:
        r.err(node.loc, f"the lanes are {100 * length:.3g} cm round, less than {100 * MIN_LAP:g} cm: a lap shorter "
                        "than a few of the robot's lengths cannot be followed nor judged")
        return None
    area = 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(pts, pts[1:] + pts[:1]))
    if abs(area) < width * width:
        r.err(node.loc, f"the corners enclose {abs(area):.3g} m^2, less than a corner square: they are (nearly) "
                        "on one line, and lanes need a polygon")
        return None
    return pts


class Path(TrackKind):
    """A line (or band) along a closed walk of straights and arcs, for line-following behaviours."""

    name = "path"
    keys = ("kind", "name", "from", "segments", "width", "tolerance", "margin", "resolution", "colours",
            "roles", "start")
    default_colours, default_roles = LINE_COLOURS, LINE_ROLES

    @classmethod
    def build(cls, r: TrackReader):
        colours, roles, res = cls.common(r)
        margin = r.length("margin", 0.3)
        geometry = read_path(r)
        if r.failed or geometry is None:
            return None
        points, line, stretches, width, start = geometry
        xs, ys = points[:, 0], points[:, 1]
        pad = width / 2 + margin
        x0, x1, y0, y1 = xs.min() - pad, xs.max() + pad, ys.min() - pad, ys.max() + pad
        if not r.check_size(x1 - x0, y1 - y0, res):
            return None
        canvas = Canvas(x0, y0, x1, y1, res, colours[roles["floor"]])
        paint_line(canvas, points, width, colours[roles["line"]])
        used = {roles["floor"], roles["line"]}
        return Track(r.name(), cls.name, canvas.raster, res, canvas.origin,
                     {c: v for c, v in colours.items() if c in used}, roles, line, stretches, width,
                     width / 2 + SENSOR_REACH, r.start(start))


def read_path(r: TrackReader):
    """(points, centre-line, stretches, width, start) of ``from:`` + ``segments:``, or None."""
    width = r.length("width", 0.03)
    frm = r.root.get("from")
    if not (isinstance(frm, YSeq) and len(frm.items) == 3):
        r.err(r.loc("from"), "a path needs 'from: [x, y, heading]', like [0 m, -0.3 m, 0 deg]")
        return None
    start = [r.quantity(frm.items[0], "length", "from", False), r.quantity(frm.items[1], "length", "from", False),
             r.quantity(frm.items[2], "angle", "from", False)]
    node = r.root.get("segments")
    if not (isinstance(node, YSeq) and node.items):
        r.err(r.loc("segments"), "a path needs 'segments:', a list of {straight: LENGTH} and "
                                 "{arc: RADIUS, angle: ANGLE} (angle > 0 turns left)")
        return None
    if len(node.items) > 1000:
        r.err(node.loc, "a path has at most 1000 segments")
        return None
    segments, total = [], 0.0
    for item in node.items:
        seg = read_segment(r, item)
        if seg is None:
            return None
        total += seg[1] if seg[0] == "straight" else seg[1] * abs(seg[2])
        segments.append(seg)
    if None in start:
        return None
    if total > 100.0:
        r.err(node.loc, f"the path is {total:.0f} m long; at most 100 m")
        return None
    if total < MIN_LAP:
        r.err(node.loc, f"the path is {100 * total:.3g} cm long, less than {100 * MIN_LAP:g} cm: a lap shorter than a "
                        "few of the robot's lengths cannot be followed nor judged")
        return None
    points, end, bounds = polyline_from_segments(tuple(start), segments)
    gap = math.dist(end[:2], start[:2])
    turn = (end[2] - start[2] + math.pi) % (2 * math.pi) - math.pi
    if gap > 0.002 or abs(turn) > math.radians(1):
        r.err(node.loc, f"the path does not close: it ends at ({end[0]:.3f}, {end[1]:.3f}) m heading "
                        f"{math.degrees(end[2]) % 360:.1f} deg, {100 * gap:.1f} cm and {math.degrees(turn):.1f} deg "
                        f"from where it starts; adjust the last segments")
        return None
    line = Centreline(points[:-1])
    tol_node = r.root.get("tolerance")
    tolerance = width if tol_node is None else r.quantity(tol_node, "length", "tolerance")
    if tolerance is None:
        return None
    stretches = tuple(Stretch(f"segment {k + 1}", lo, hi, tolerance) for k, (lo, hi) in enumerate(bounds))
    return points, line, stretches, width, (start[0], start[1], start[2])


def read_segment(r: TrackReader, item):
    if isinstance(item, YMap) and "straight" in item.items and len(item.items) == 1:
        v = r.quantity(item.get("straight"), "length", "straight")
        return None if v is None else ("straight", v)
    if isinstance(item, YMap) and set(item.items) == {"arc", "angle"}:
        radius = r.quantity(item.get("arc"), "length", "arc radius")
        angle = r.quantity(item.get("angle"), "angle", "arc angle", positive=False)
        if radius is None or angle is None:
            return None
        if angle == 0 or abs(angle) > 2 * math.pi:
            r.err(item.get("angle").loc, "an arc's angle must be non-zero and at most 360 deg")
            return None
        return ("arc", radius, angle)
    r.err(item.loc, f"a segment is {{straight: LENGTH}} or {{arc: RADIUS, angle: ANGLE}}, got {describe(item)}")
    return None




class Arena(TrackKind):
    """A plain floor of one colour, ``width`` x ``height`` centred on the origin, with no lanes nor
    line: a place for behaviours that follow nothing (machines/explorer.yaml) and for obstacles.
    It has no centre-line, so a run on it is for a time (``--max-time``), not for laps."""

    name = "arena"
    keys = ("kind", "name", "width", "height", "colours", "roles", "resolution", "start")
    default_colours = {"white": LINE_COLOURS["white"]}
    default_roles = {"floor": "white"}
    default_resolution = 0.002  # nothing is painted: the coarsest the sensors allow

    @classmethod
    def build(cls, r: TrackReader):
        colours, roles, res = cls.common(r)
        w, h = r.length("width", 2.0), r.length("height", 2.0)
        if r.failed or not r.check_size(w, h, res):
            return None
        canvas = Canvas(-w / 2, -h / 2, w / 2, h / 2, res, colours[roles["floor"]])
        floor = roles["floor"]
        return Track(r.name(), cls.name, canvas.raster, res, canvas.origin, {floor: colours[floor]}, {"floor": floor},
                     start=r.start((0.0, 0.0, 0.0)))


__all__ = ["KINDS", "TrackKind", "register"]
