"""A track's centre-line: a closed polyline, and where points are along and across it.

Every track kind reduces its geometry to one of these (lanes through their corner centres, paths
sampled from their lines and arcs), so laps and lap quality are defined once, in sim/judge/metrics.py,
for all of them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from thymio_fsm.errors import ThymioFSMError

from sim._jit import accel


class CentrelineError(ThymioFSMError, ValueError):
    """A centre-line that is not one: fewer than 3 points."""

# How much a heading that disagrees with the centre-line's direction counts against a candidate
# point, in metres at 180 deg. It decides which branch a robot is on where a figure-8 crosses
# itself (both branches are at distance ~0 there) and nowhere else: elsewhere the nearest branch
# is centimetres nearer than any other.
HEADING_WEIGHT = 0.025
_CHUNK = 1 << 18  # points x segments per block: bounds the memory of a projection
# The compiled projection looks a point up in a grid of cells, each listing the stretches that may
# lie within GRID_REACH of it, instead of scoring all of a sampled path's hundreds (sim/_jit/accel.py).
GRID_REACH = 0.1  # m: past every capture distance, so a robot on its track never needs the full scan
GRID_MIN_SEGMENTS = 16  # fewer (a lane track's corners): scoring them all is as cheap as a look-up


class SearchGrid(NamedTuple):
    """Cells of side 1 / inv_h from (x0, y0), nx per row; cell c's stretches are
    members[start[c]:start[c + 1]], in increasing order. Every stretch within ``reach`` of a point
    of the cell is listed (more may be)."""

    x0: float
    y0: float
    inv_h: float
    nx: int
    ny: int
    start: np.ndarray
    members: np.ndarray
    reach: float


@dataclass(frozen=True)
class Centreline:
    """A closed polyline, travelled from ``points[0]`` in order and back to it."""

    points: np.ndarray  # (M, 2), the last point is not repeated
    s: np.ndarray = field(init=False, repr=False)  # (M + 1,) arc length at each vertex; s[M] = length
    dirs: np.ndarray = field(init=False, repr=False)  # (M, 2) unit direction of each segment
    seg_len: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        p = np.asarray(self.points, dtype=float).reshape(-1, 2)
        if len(p) < 3:
            raise CentrelineError(f"a closed centre-line needs at least 3 points, got {len(p)}")
        d = np.roll(p, -1, axis=0) - p
        length = np.hypot(d[:, 0], d[:, 1])
        keep = length > 1e-9  # repeated points make zero-length segments with no direction
        p, d, length = p[keep], d[keep], length[keep]
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "seg_len", length)
        object.__setattr__(self, "dirs", d / length[:, None])
        object.__setattr__(self, "s", np.concatenate([[0.0], np.cumsum(length)]))

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def search_grid(self) -> SearchGrid | None:
        """The look-up grid of the compiled projection (built once), or None for a short polyline."""
        if len(self.seg_len) <= GRID_MIN_SEGMENTS:
            return None
        grid = self.__dict__.get("_grid")
        if grid is None:
            grid = _search_grid(self.points)
            object.__setattr__(self, "_grid", grid)  # a cache, not state: frozen for its fields' sake
        return grid

    def at(self, s):
        """(x, y, heading) of the centre-line at arc length ``s`` (taken modulo the length)."""
        s = np.mod(np.asarray(s, dtype=float), self.length)
        k = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.seg_len) - 1)
        u = s - self.s[k]
        x = self.points[k, 0] + self.dirs[k, 0] * u
        y = self.points[k, 1] + self.dirs[k, 1] * u
        return x, y, np.arctan2(self.dirs[k, 1], self.dirs[k, 0])

    def project(self, x, y, yaw=None):
        """(s, lateral, distance) of each point on its nearest stretch of centre-line.

        ``lateral`` is positive to the left of the travel direction. With ``yaw`` given, a point is
        put on the branch its heading follows where two branches are about as near (a crossing).
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        shape = x.shape
        xf, yf = x.reshape(-1), y.reshape(-1)
        if accel.enabled():  # the same numbers, compiled (sim/_jit/accel.py), the heading's cosine and sine too
            yaw_f = None if yaw is None else np.asarray(yaw, dtype=float).reshape(-1)
            s_out, lat_out, d_out = accel.project(self, xf, yf, yaw_f, HEADING_WEIGHT)
            return s_out.reshape(shape), lat_out.reshape(shape), d_out.reshape(shape)
        cy = None if yaw is None else np.cos(np.asarray(yaw, dtype=float).reshape(-1))
        sy = None if yaw is None else np.sin(np.asarray(yaw, dtype=float).reshape(-1))
        n = len(xf)
        s_out, lat_out, d_out = np.empty(n), np.empty(n), np.empty(n)
        step = max(1, _CHUNK // len(self.seg_len))
        px, py = self.points[:, 0], self.points[:, 1]
        dx, dy, L = self.dirs[:, 0], self.dirs[:, 1], self.seg_len
        for a in range(0, n, step):
            b = min(n, a + step)
            rx = xf[a:b, None] - px[None, :]
            ry = yf[a:b, None] - py[None, :]
            along = np.clip(rx * dx + ry * dy, 0.0, L)
            ex, ey = rx - along * dx, ry - along * dy
            dist = np.hypot(ex, ey)
            score = dist
            if cy is not None:
                agree = cy[a:b, None] * dx + sy[a:b, None] * dy
                score = dist + HEADING_WEIGHT * (1.0 - agree)
            k = np.argmin(score, axis=1)
            rows = np.arange(b - a)
            s_out[a:b] = self.s[k] + along[rows, k]
            lat_out[a:b] = -rx[rows, k] * dy[k] + ry[rows, k] * dx[k]
            d_out[a:b] = dist[rows, k]
        # at a vertex the perpendicular offset of the clipped end differs from the distance; use the
        # distance's magnitude with the lateral's sign, so a point off a corner is off by its distance
        lat_out = np.where(lat_out < 0, -d_out, d_out)
        return s_out.reshape(shape), lat_out.reshape(shape), d_out.reshape(shape)

    def distance(self, x, y):
        """Distance from each point to the centre-line."""
        return self.project(x, y)[2]

    def contains(self, x, y):
        """Whether points are inside the closed polyline (even-odd rule)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        inside = np.zeros(x.shape, dtype=bool)
        p, q = self.points, np.roll(self.points, -1, axis=0)
        for (x1, y1), (x2, y2) in zip(p, q):
            crosses = (y1 > y) != (y2 > y)
            with np.errstate(divide="ignore", invalid="ignore"):
                xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            inside ^= crosses & (x < xc)
        return inside


def _search_grid(points: np.ndarray) -> SearchGrid:
    """List each stretch in every cell that its bounding box, grown by the reach and one more cell
    for the rounding of a point's cell, overlaps: a superset of the cells within reach of it."""
    p, q = points, np.roll(points, -1, axis=0)
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    extent = float((hi.max(axis=0) - lo.min(axis=0)).max())
    h = max(extent / 64, 2 * float(np.hypot(*(q - p).T).max()))
    reach = max(GRID_REACH, 2 * h)
    x0, y0 = lo.min(axis=0) - reach - h
    nx = int((hi[:, 0].max() + reach + h - x0) / h) + 2
    ny = int((hi[:, 1].max() + reach + h - y0) / h) + 2
    cells: list[list[int]] = [[] for _ in range(nx * ny)]
    for k in range(len(p)):
        i0 = max(0, int((lo[k, 0] - reach - x0) / h) - 1)
        i1 = min(nx - 1, int((hi[k, 0] + reach - x0) / h) + 1)
        j0 = max(0, int((lo[k, 1] - reach - y0) / h) - 1)
        j1 = min(ny - 1, int((hi[k, 1] + reach - y0) / h) + 1)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                cells[j * nx + i].append(k)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(c) for c in cells])
    members = np.fromiter((k for c in cells for k in c), dtype=np.int64, count=int(start[-1]))
    return SearchGrid(float(x0), float(y0), 1.0 / h, nx, ny, start, members, reach)


def wrap_progress(ds, length: float):
    """Arc-length differences folded into (-length/2, length/2]: the short way round."""
    return ds - length * np.round(ds / length)


def polyline_from_segments(start, segments, max_step: float = 0.005):
    """Points of a path given as a turtle walk: start (x, y, heading) then straights and arcs.

    ``segments`` holds ("straight", length) and ("arc", radius, angle) with the angle positive
    counter-clockwise. Returns (points (M, 2), end pose, the arc length at which each segment
    starts and ends, measured along the polyline as Centreline measures it).
    """
    x, y, h = start
    pts = [(x, y)]
    bounds = []
    for seg in segments:
        first = len(pts) - 1
        if seg[0] == "straight":
            length = seg[1]
            n = max(1, int(math.ceil(length / max_step)))
            for i in range(1, n + 1):
                pts.append((x + math.cos(h) * length * i / n, y + math.sin(h) * length * i / n))
            x, y = pts[-1]
        else:
            _, radius, angle = seg
            sign = 1.0 if angle > 0 else -1.0
            cx, cy = x - sign * radius * math.sin(h), y + sign * radius * math.cos(h)
            arc_len = radius * abs(angle)
            n = max(2, int(math.ceil(arc_len / max_step)), int(math.ceil(abs(angle) / math.radians(2))))
            a0 = h - sign * math.pi / 2
            for i in range(1, n + 1):
                a = a0 + angle * i / n
                pts.append((cx + radius * math.cos(a), cy + radius * math.sin(a)))
            x, y = pts[-1]
            h += angle
        bounds.append((first, len(pts) - 1))
    pts = np.array(pts)
    chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    return pts, (x, y, h), [(float(chord[a]), float(chord[b])) for a, b in bounds]


__all__ = ["HEADING_WEIGHT", "GRID_REACH", "GRID_MIN_SEGMENTS", "SearchGrid", "Centreline", "CentrelineError",
           "wrap_progress", "polyline_from_segments"]
