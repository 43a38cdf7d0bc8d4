"""A track as data, and the reader its kinds build it with (sim/world/track_kinds.py, sim/world/track_image.py).

sim/world/track.py loads tracks by name or file; this module holds what every kind shares, so that the
kinds import it and track.py imports the kinds, and no import goes round in a circle."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from thymio_fsm.errors import Problem, ThymioFSMError, did_you_mean
from thymio_fsm.toolkit import NAME, READING_HIGH, READING_LOW
from thymio_fsm.toolkit import UnitError, parse_quantity
from thymio_fsm.toolkit import YMap, YScalar, YSeq, describe

from sim.world.centreline import Centreline
from sim.world.files import SIM_DIR

TRACKS_DIR = os.path.join(SIM_DIR, "tracks")
MAX_PIXELS = 25_000_000  # 5 x 5 m at 1 mm: bounds what a track file can make us allocate
JUDGED_LEAD = 0.072  # m: a Thymio's ground sensors, ahead of its axle (Enki Thymio2.cpp): the "nose"
JUDGED_AT = ("axle", "nose")


@dataclass(frozen=True)
class Stretch:
    """A judged part of the centre-line, from arc length ``lo`` to ``hi``: the robot's centre must
    stay within ``tolerance`` of the centre-line there for a lap to be good."""

    name: str
    lo: float
    hi: float
    tolerance: float


class NoCentreline(ThymioFSMError, ValueError):
    """A track without a centre-line was asked for what needs one: laps, or places along its lanes."""

    def __init__(self, name: str, wants: str = "count laps"):
        self.track, self.wants = name, wants
        super().__init__(f"track {name!r} has no centre-line, so it cannot {wants}; give it 'corners:' or "
                         "'segments:' (docs/tracks.md), or run for a time instead of laps")

    def __reduce__(self):
        return (type(self), (self.track, self.wants))


@dataclass
class Track:
    name: str
    kind: str
    raster: np.ndarray  # (rows, cols) float32 raw readings; row 0 is the lowest y
    resolution: float  # m per pixel
    origin: tuple[float, float]  # world (x, y) of the raster's lower-left corner
    colours: dict  # colour name -> raw reading, as a machine names it; only colours painted
    roles: dict  # role (lane, corner, line, floor) -> colour name
    centreline: Centreline | None = None  # None: the track cannot count laps
    stretches: tuple[Stretch, ...] = ()
    width: float = 0.0  # width of the lanes or line
    capture: float = 0.0  # a robot further than this from the centre-line is off the track
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    corners: tuple[tuple[float, float], ...] = ()  # corner-square centres, for lane tracks
    path: str = ""
    notes: tuple[str, ...] = ()  # what the reader made of the file that a user should know (a photo's unmatched pixels)
    obstacles: object = None  # sim.physics.proximity.Obstacles of its 'obstacles:' (sim/world/obstacles.py), or None
    # where laps are judged (judged_at:): "axle", the robot's pose, or "nose", the ground sensors'
    # midpoint JUDGED_LEAD ahead of it, where a line follower steers (docs/tracks.md)
    judged_at: str = "axle"
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def judged_lead(self) -> float:
        """How far ahead of the axle, along the heading, laps are judged (0 at the axle)."""
        return JUDGED_LEAD if self.judged_at == "nose" else 0.0

    @property
    def floor_value(self) -> float:
        return float(self.colours[self.roles["floor"]])

    @property
    def lane_width(self) -> float:
        return self.width

    @property
    def direction(self) -> str | None:
        """'ccw' or 'cw': the way round its centre-line is travelled, from its signed area; None for a
        path with no way round (a figure-8, whose loops go opposite ways) or no centre-line."""
        if self.centreline is None:
            return None
        p = self.centreline.points - self.centreline.points.mean(axis=0)
        area = 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))
        loops = 0.5 * float(np.sum(np.abs(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])))
        if abs(area) < 0.25 * loops:  # most of the area cancels: loops that go opposite ways
            return None
        return "ccw" if area > 0 else "cw"

    @property
    def can_count_laps(self) -> bool:
        return self.centreline is not None and bool(self.stretches)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.raster.shape
        x0, y0 = self.origin
        return x0, x0 + cols * self.resolution, y0, y0 + rows * self.resolution

    def value_at(self, x: float, y: float) -> float:
        """The painted floor value under a point (no footprint, no noise)."""
        i = int(math.floor((y - self.origin[1]) / self.resolution))
        j = int(math.floor((x - self.origin[0]) / self.resolution))
        rows, cols = self.raster.shape
        if 0 <= i < rows and 0 <= j < cols:
            return float(self.raster[i, j])
        return self.floor_value

    def colour_at(self, x: float, y: float) -> str:
        """The name of the colour painted under a point."""
        v = self.value_at(x, y)
        return min(self.colours, key=lambda c: abs(self.colours[c] - v))


class TrackReader:
    """Typed access to a track document's keys, collecting every problem with its place."""

    def __init__(self, root: YMap, path: str, problems: list[Problem]):
        self.root, self.path, self.problems = root, path, problems

    @property
    def failed(self) -> bool:
        return any(p.severity == "error" for p in self.problems)

    def err(self, loc, msg):
        self.problems.append(Problem(loc, msg))

    def loc(self, key=None):
        node = self.root.get(key) if key else None
        return node.loc if node is not None else self.root.loc

    def check_keys(self, allowed):
        allowed = tuple(allowed) + ("obstacles", "judged_at")  # every kind may have these (sim/world/obstacles.py)
        for key in self.root.items:
            if key not in allowed:
                self.err(self.root.key_loc(key), f"unknown key {key!r} in a {self.kind_name} track; "
                         + did_you_mean(key, allowed, "allowed keys"))

    @property
    def kind_name(self) -> str:
        node = self.root.get("kind")
        return str(node.value) if isinstance(node, YScalar) else "?"

    def name(self) -> str:
        node = self.root.get("name")
        if isinstance(node, YScalar) and isinstance(node.value, str):
            return node.value
        return os.path.splitext(os.path.basename(self.path))[0]

    def quantity(self, node, dim, what, positive=True):
        try:
            q = parse_quantity(node.value if isinstance(node, YScalar) else None)
        except UnitError as exc:
            self.err(node.loc, f"{what}: {exc}")
            return None
        if q.dimension not in (None, dim) or (positive and q.value <= 0):
            example = {"length": "'1 m' or '25 cm'", "angle": "'90 deg'"}[dim]
            self.err(node.loc, f"{what} must be a {'positive ' if positive else ''}{dim} like {example}, "
                               f"got {describe(node)}")
            return None
        return q.value

    def length(self, key, default, positive=True):
        node = self.root.get(key)
        if node is None:
            return default
        v = self.quantity(node, "length", key, positive)
        return default if v is None else v

    def judged_at(self, default: str) -> str:
        """``judged_at: axle`` or ``nose``: where laps are judged (the default is the kind's)."""
        node = self.root.get("judged_at")
        if node is None:
            return default
        if isinstance(node, YScalar) and node.value in JUDGED_AT:
            return node.value
        self.err(node.loc, f"judged_at is axle (the robot's centre, as the report judges its lanes) or nose (its "
                           f"ground sensors' midpoint, {JUDGED_LEAD * 100:g} cm ahead, where a line follower "
                           f"steers), got {describe(node)}")
        return default

    def direction(self) -> str:
        """``direction: ccw`` (the default, the report's) or ``cw``: which way the lanes are travelled."""
        node = self.root.get("direction")
        if node is None:
            return "ccw"
        if isinstance(node, YScalar) and node.value in ("ccw", "cw"):
            return node.value
        self.err(node.loc, f"direction must be ccw (counter-clockwise, the report's way round) or cw, got "
                           f"{describe(node)}")
        return "ccw"

    def resolution(self, default):
        res = self.length("resolution", default)
        if res < 0.0001:
            self.err(self.loc("resolution"), f"resolution must be 0.1 mm or coarser (a ground sensor sees a 2 cm "
                                             f"spot), got {res * 1000:g} mm")
            return default
        if res > 0.002:
            self.err(self.loc("resolution"), "resolution must be 2 mm or finer (ground sensors resolve "
                                             "edges to about a millimetre)")
        return res

    def colours(self, default: dict) -> dict:
        """``colours: {name: reading}``, in the machines' vocabulary."""
        node = self.root.get("colours")
        if node is None:
            return dict(default)
        if not isinstance(node, YMap) or not node.items:
            self.err(node.loc, f"colours must map colour names to readings 0..1023, like "
                               f"{{blue: 862, red: 730, floor: 1023}}, got {describe(node)}")
            return dict(default)
        out = {}
        for key, (kloc, val) in node.items.items():
            if key.startswith("#"):
                self.err(kloc, f"colours are named as machines name them ({{blue: 862}}); put pixel colours "
                               f"like {key!r} under 'pixels:', mapped to a colour name")
                continue
            if not NAME.match(key):
                self.err(kloc, f"colour name {key!r} must be lower-case letters, digits and '_', starting with a "
                               "letter, as a machine names its colours (like blue or dark_red)")
                continue
            if not (isinstance(val, YScalar) and isinstance(val.value, int) and not isinstance(val.value, bool)
                    and READING_LOW <= val.value <= READING_HIGH):
                self.err(val.loc, f"colour {key!r} must be a reading 0..1023, got {describe(val)}")
                continue
            same = next((c for c, v in out.items() if v == val.value), None)
            if same is not None:  # as in a machine file: a sensor could not tell them apart
                self.err(val.loc, f"colours {same!r} and {key!r} have the same reading {val.value}; a sensor "
                                  "could not tell them apart: give each colour its own reading")
                continue
            out[key] = int(val.value)
        return out

    def roles(self, colours: dict, default: dict) -> dict:
        """``roles: {lane: blue, ...}``: which named colour plays each role of the kind."""
        node = self.root.get("roles")
        out = dict(default)
        if node is not None:
            if not isinstance(node, YMap):
                self.err(node.loc, f"roles must map roles ({', '.join(default)}) to colour names, got {describe(node)}")
                return out
            for key, (kloc, val) in node.items.items():
                if key not in default:
                    self.err(kloc, f"unknown role {key!r} for a {self.kind_name} track; "
                             + did_you_mean(key, default, "roles"))
                    continue
                if not (isinstance(val, YScalar) and isinstance(val.value, str)):
                    self.err(val.loc, f"role {key!r} takes a colour name, got {describe(val)}")
                    continue
                out[key] = val.value
        by_colour: dict = {}
        for role, colour in out.items():
            other = by_colour.setdefault(colour, role)
            if other != role:
                loc = node.items[role][1].loc if node is not None and role in node.items else self.loc("roles")
                self.err(loc, f"roles {other!r} and {role!r} are both colour {colour!r}; each role needs its own "
                              "colour, or the robot could not tell them apart")
        for role, colour in out.items():
            if colour not in colours:
                loc = node.items[role][1].loc if node is not None and role in node.items else self.loc("colours")
                self.err(loc, f"role {role!r} is colour {colour!r}, which 'colours:' does not define; "
                         + did_you_mean(colour, colours, "colours"))
        return out

    def point(self, node, what):
        if not (isinstance(node, YSeq) and len(node.items) == 2):
            self.err(node.loc, f"{what} is [x, y], like [0.5 m, -0.5 m], got {describe(node)}")
            return None
        xy = [self.quantity(i, "length", what, positive=False) for i in node.items]
        return None if None in xy else tuple(xy)

    def start(self, default):
        node = self.root.get("start")
        if node is None:
            return default
        if not (isinstance(node, YSeq) and len(node.items) == 3):
            self.err(node.loc, "start must be [x, y, yaw], like [-0.3 m, -0.5 m, 0 deg]")
            return default
        vals = []
        for item, dim in zip(node.items, ("length", "length", "angle")):
            v = self.quantity(item, dim, "start", positive=False)
            if v is None:
                return default
            vals.append(v)
        return tuple(vals)

    def check_size(self, width, height, res) -> bool:
        n = (width / res) * (height / res)
        if not n <= MAX_PIXELS:  # NaN or inf too: a side of 1e308 m
            self.err(self.root.loc, f"a track of {width:.4g} x {height:.4g} m at {res * 1000:g} mm is "
                                    f"{width / res:.4g} x {height / res:.4g} pixels, too large (at most "
                                    f"{MAX_PIXELS:,}); use a coarser resolution or a smaller margin")
            return False
        return True


__all__ = ["TRACKS_DIR", "MAX_PIXELS", "Stretch", "NoCentreline", "Track", "TrackReader"]
