"""The coloured floor: a raster of raw ground-sensor values, and the lanes the metrics measure."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from thymio_fsm.errors import DefinitionError, Location, Problem, did_you_mean
from thymio_fsm.units import UnitError, parse_quantity
from thymio_fsm.yamlio import YMap, YScalar, YSeq, describe

TRACKS_DIR = os.path.join(os.path.dirname(__file__), "tracks")
MAX_PIXELS = 25_000_000  # 5 x 5 m at 1 mm: bounds what a track file can make us allocate


@dataclass(frozen=True)
class Lane:
    """A straight lane from corner ``start`` to corner ``end`` (centres), ``width`` wide."""

    index: int
    start: tuple[float, float]
    end: tuple[float, float]
    width: float

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def direction(self) -> tuple[float, float]:
        L = self.length
        return (self.end[0] - self.start[0]) / L, (self.end[1] - self.start[1]) / L

    def frame(self, x, y):
        """(along, lateral) of points, lateral positive to the left of the travel direction."""
        dx, dy = self.direction
        px, py = np.asarray(x) - self.start[0], np.asarray(y) - self.start[1]
        return px * dx + py * dy, -px * dy + py * dx


@dataclass
class Track:
    name: str
    raster: np.ndarray  # (rows, cols) float32 raw readings; row 0 is the lowest y
    resolution: float  # m per pixel
    origin: tuple[float, float]  # world (x, y) of the raster's lower-left corner
    floor_value: float
    colours: dict  # name -> raw value, for plots and for classifying readings
    lanes: tuple[Lane, ...] = ()  # in travel order; empty when the track has no lap geometry
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    path: str = ""
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def corners(self) -> list[tuple[float, float]]:
        return [lane.start for lane in self.lanes]

    @property
    def lane_width(self) -> float:
        return self.lanes[0].width if self.lanes else 0.0

    @property
    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.raster.shape
        x0, y0 = self.origin
        return x0, x0 + cols * self.resolution, y0, y0 + rows * self.resolution

    def value_at(self, x: float, y: float) -> float:
        """The painted floor value under a point (no footprint, no noise)."""
        i = int((y - self.origin[1]) / self.resolution)
        j = int((x - self.origin[0]) / self.resolution)
        rows, cols = self.raster.shape
        if 0 <= i < rows and 0 <= j < cols and x >= self.origin[0] and y >= self.origin[1]:
            return float(self.raster[i, j])
        return self.floor_value


def square(side=1.0, lane_width=0.25, margin=0.5, resolution=0.001, lane=862, corner=730, floor=1023,
           name="square") -> Track:
    """The report's track: four blue lanes on a square, red squares at the corners, travelled ccw.

    ``side`` is between corner centres; corner squares are lane_width x lane_width.
    """
    half = side / 2 + lane_width / 2 + margin
    n = int(round(2 * half / resolution))
    if n * n > MAX_PIXELS:
        raise ValueError(f"track raster of {n}x{n} pixels is too large; use a coarser resolution")
    centres = (np.arange(n) + 0.5) * resolution - half
    X, Y = np.meshgrid(centres, centres)  # rows follow y
    raster = np.full((n, n), float(floor), dtype=np.float32)
    s, w = side / 2, lane_width / 2
    on_lane = ((np.abs(np.abs(Y) - s) <= w) & (np.abs(X) <= s)) | ((np.abs(np.abs(X) - s) <= w) & (np.abs(Y) <= s))
    raster[on_lane] = lane
    on_corner = (np.abs(np.abs(X) - s) <= w) & (np.abs(np.abs(Y) - s) <= w)
    raster[on_corner] = corner
    pts = [(-s, -s), (s, -s), (s, s), (-s, s)]  # corner centres in ccw travel order
    lanes = tuple(Lane(k, pts[k], pts[(k + 1) % 4], lane_width) for k in range(4))
    start = (-s + w + 0.1, -s, 0.0)  # on the first lane, 10 cm past the corner, along it
    return Track(name, raster, resolution, (-half, -half), float(floor),
                 {"blue": lane, "red": corner, "floor": floor}, lanes, start)


# ---------------------------------------------------------------- track files
_SQUARE_KEYS = ("kind", "name", "side", "lane_width", "margin", "resolution", "colours", "start")
_IMAGE_KEYS = ("kind", "name", "image", "resolution", "colours", "floor", "lanes", "lane_width", "start")


def load_track(name_or_path: str) -> Track:
    """A track by name (``square``) or path to a track YAML; raise DefinitionError with path:line:col."""
    from .files import read_builtin
    problems: list[Problem] = []
    path, root = read_builtin(name_or_path, TRACKS_DIR, "track", problems)
    track = None
    if root is not None:
        if not isinstance(root, YMap):
            problems.append(Problem(root.loc, f"a track must be a mapping, got {describe(root)}"))
        else:
            track = _TrackBuilder(root, path, problems).build()
    errors = [p for p in problems if p.severity == "error"]
    if errors or track is None:
        raise DefinitionError(errors or [Problem(Location(path, 1, 1), "invalid track")])
    track.path = path
    return track


class _TrackBuilder:
    def __init__(self, root: YMap, path: str, problems: list[Problem]):
        self.root, self.path, self.problems = root, path, problems

    def err(self, loc, msg):
        self.problems.append(Problem(loc, msg))

    def length(self, key, default):
        node = self.root.get(key)
        if node is None:
            return default
        try:
            q = parse_quantity(node.value if isinstance(node, YScalar) else None)
        except UnitError as exc:
            self.err(node.loc, f"{key}: {exc}")
            return default
        if q.dimension not in (None, "length") or q.value <= 0:
            self.err(node.loc, f"{key} must be a positive length like '1 m', got {describe(node)}")
            return default
        return q.value

    def check_keys(self, allowed):
        for key in self.root.items:
            if key not in allowed:
                self.err(self.root.key_loc(key), f"unknown key {key!r} in a track; "
                         + did_you_mean(key, allowed, "allowed keys"))

    def build(self):
        kind_node = self.root.get("kind")
        kind = kind_node.value if isinstance(kind_node, YScalar) else None
        if kind not in ("square", "image"):
            self.err(kind_node.loc if kind_node else self.root.loc, "a track needs 'kind: square' or 'kind: image'")
            return None
        name = self.root.get("name")
        name = str(name.value) if isinstance(name, YScalar) else os.path.splitext(os.path.basename(self.path))[0]
        if kind == "square":
            return self.square(name)
        return self.image(name)

    def colours(self, required):
        node = self.root.get("colours")
        out = {}
        if node is None:
            return out
        if not isinstance(node, YMap):
            self.err(node.loc, f"colours must be a mapping, got {describe(node)}")
            return out
        for key, (kloc, val) in node.items.items():
            if not (isinstance(val, YScalar) and isinstance(val.value, int) and not isinstance(val.value, bool)
                    and 0 <= val.value <= 1023):
                self.err(val.loc, f"colour {key!r} must be a reading 0..1023, got {describe(val)}")
                continue
            if required and key not in required:
                self.err(kloc, f"unknown colour role {key!r}; " + did_you_mean(key, required, "roles"))
                continue
            out[key] = val.value
        return out

    def start(self, default):
        node = self.root.get("start")
        if node is None:
            return default
        if not (isinstance(node, YSeq) and len(node.items) == 3):
            self.err(node.loc, "start must be [x, y, yaw], like [-0.3 m, -0.5 m, 0 deg]")
            return default
        vals = []
        for item, dim in zip(node.items, ("length", "length", "angle")):
            try:
                q = parse_quantity(item.value if isinstance(item, YScalar) else None)
            except UnitError as exc:
                self.err(item.loc, f"start: {exc}")
                return default
            if q.dimension not in (None, dim):
                self.err(item.loc, f"start: expected a {dim}, got {describe(item)}")
                return default
            vals.append(q.value)
        return tuple(vals)

    def square(self, name):
        self.check_keys(_SQUARE_KEYS)
        cols = self.colours(("lane", "corner", "floor"))
        side = self.length("side", 1.0)
        lane_width = self.length("lane_width", 0.25)
        margin = self.length("margin", 0.5)
        res = self.length("resolution", 0.001)
        if res > 0.002:
            self.err(self.root.get("resolution").loc, "resolution must be 2 mm or finer (ground sensors "
                                                      "resolve edges to about a millimetre)")
        if lane_width >= side:
            self.err(self.root.loc, "lane_width must be smaller than side")
        if any(p.severity == "error" for p in self.problems):
            return None
        n = (side + lane_width + 2 * margin) / res
        if n * n > MAX_PIXELS:
            self.err(self.root.loc, f"track of {n:.0f}x{n:.0f} pixels is too large (max {MAX_PIXELS}); "
                                    "use a coarser resolution or a smaller margin")
            return None
        track = square(side, lane_width, margin, res, cols.get("lane", 862), cols.get("corner", 730),
                       cols.get("floor", 1023), name)
        track.start = self.start(track.start)
        return track

    def image(self, name):
        self.check_keys(_IMAGE_KEYS)
        node = self.root.get("image")
        if not isinstance(node, YScalar) or not isinstance(node.value, str):
            self.err(node.loc if node else self.root.loc, "an image track needs 'image: file.png'")
            return None
        img_path = os.path.join(os.path.dirname(self.path), node.value)
        res = self.length("resolution", 0.002)
        table_node = self.root.get("colours")
        if not isinstance(table_node, YMap) or not table_node.items:
            self.err(table_node.loc if table_node else self.root.loc,
                     "an image track needs 'colours:', a table of '#rrggbb': reading")
            return None
        table = {}
        for key, (kloc, val) in table_node.items.items():
            if not (len(key) == 7 and key.startswith("#")):
                self.err(kloc, f"colour key {key!r} must be '#rrggbb'")
                continue
            try:
                rgb = tuple(int(key[i:i + 2], 16) for i in (1, 3, 5))
            except ValueError:
                self.err(kloc, f"colour key {key!r} must be '#rrggbb'")
                continue
            if not (isinstance(val, YScalar) and isinstance(val.value, int) and 0 <= val.value <= 1023):
                self.err(val.loc, f"reading for {key} must be 0..1023, got {describe(val)}")
                continue
            table[rgb] = val.value
        floor_node = self.root.get("floor")
        floor = floor_node.value if isinstance(floor_node, YScalar) and isinstance(floor_node.value, int) else 1023
        if any(p.severity == "error" for p in self.problems):
            return None
        try:
            from PIL import Image
            with Image.open(img_path) as im:
                if im.width * im.height > MAX_PIXELS:
                    self.err(node.loc, f"image of {im.width}x{im.height} pixels is too large")
                    return None
                rgb = np.asarray(im.convert("RGB"), dtype=np.int16)
        except (OSError, ImportError) as exc:
            self.err(node.loc, f"cannot read image {node.value!r}: {exc}")
            return None
        keys = np.array(list(table), dtype=np.int16)
        values = np.array(list(table.values()), dtype=np.float32)
        d = np.abs(rgb[:, :, None, :] - keys[None, None, :, :]).sum(axis=3)
        nearest = d.argmin(axis=2)
        worst = d.min(axis=2)
        if worst.max() > 90:
            r, c = np.unravel_index(worst.argmax(), worst.shape)
            px = tuple(int(v) for v in rgb[r, c])
            self.err(table_node.loc, f"pixel {px} at column {c}, row {r} of {node.value} matches no colour of the "
                                     "table; add it, e.g. '#%02x%02x%02x': 1023" % px)
            return None
        raster = values[nearest][::-1].copy()  # image row 0 is the top; raster row 0 is the lowest y
        rows, cols = raster.shape
        origin = (-cols * res / 2, -rows * res / 2)
        lanes = self.lanes()
        start = self.start(lanes and (lanes[0].start[0], lanes[0].start[1],
                                      math.atan2(lanes[0].direction[1], lanes[0].direction[0])) or (0.0, 0.0, 0.0))
        return Track(name, raster, res, origin, float(floor), {f"#{k[0]:02x}{k[1]:02x}{k[2]:02x}": v
                                                                for k, v in table.items()}, lanes, start)

    def lanes(self):
        node = self.root.get("lanes")
        if node is None:
            return ()
        width = self.length("lane_width", 0.25)
        if not (isinstance(node, YSeq) and len(node.items) >= 3):
            self.err(node.loc, "lanes must list at least 3 corner points [x, y] in travel order")
            return ()
        pts = []
        for item in node.items:
            try:
                xy = [parse_quantity(i.value).value for i in item.items] if isinstance(item, YSeq) else []
            except (UnitError, AttributeError):
                xy = []
            if len(xy) != 2:
                self.err(item.loc, "a corner point is [x, y] in metres")
                return ()
            pts.append(tuple(xy))
        return tuple(Lane(k, pts[k], pts[(k + 1) % len(pts)], width) for k in range(len(pts)))
