"""Laps and lap quality: pure functions over a trace's true poses and a track's lanes.

A lap is the four corners passed in travel order. A good-quality lap is the report's
(§IV: "all 4 of the segments are crossed by the thymio on the middle of them"), made
measurable: on each lane, over its central 60 % (away from the corners), the robot's
centre stays in the middle third of the lane's width.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .track import Track

CENTRAL = (0.2, 0.8)  # the part of each blue lane that is judged, as fractions of its length
MIDDLE = 1.0 / 6.0  # |lateral offset| <= width / 6: the middle third of the lane


class LapCounter:
    """Online corner tracker: the same definition is used to stop a run and to score it."""

    def __init__(self, track: Track):
        self.boxes = [(cx, cy, track.lane_width) for cx, cy in track.corners]  # half-size = lane width
        self.n = len(self.boxes)
        self.last = None  # corner we are in or last were in
        self.visits: list[tuple[int, int]] = []  # (corner, tick index) on each entry of a new corner
        self.laps: list[tuple[int, int, int]] = []  # (start corner, start tick, end tick)
        self._run_start = None  # index into visits where the current in-order run began

    def corner_at(self, x: float, y: float):
        for k, (cx, cy, h) in enumerate(self.boxes):
            if abs(x - cx) <= h and abs(y - cy) <= h:
                return k
        return None

    def update(self, x: float, y: float, tick: int) -> int:
        k = self.corner_at(x, y)
        if k is None or k == self.last:
            return len(self.laps)
        in_order = self.last is not None and k == (self.last + 1) % self.n
        self.last = k
        self.visits.append((k, tick))
        if not in_order:
            self._run_start = len(self.visits) - 1
        elif len(self.visits) - 1 - self._run_start >= self.n:
            start_corner, start_tick = self.visits[len(self.visits) - 1 - self.n]
            self.laps.append((start_corner, start_tick, tick))
            self._run_start = len(self.visits) - 1
        return len(self.laps)


@dataclass
class LapResult:
    index: int
    start_corner: int
    t_start: float
    t_end: float
    good: bool
    mean_offset: list = field(default_factory=list)  # per lane, metres (abs lateral offset)
    max_offset: list = field(default_factory=list)
    lanes: list = field(default_factory=list)  # lane indices in the order travelled

    @property
    def time(self) -> float:
        return self.t_end - self.t_start

    def bad_lanes(self, width: float) -> list[int]:
        return [lane for lane, m in zip(self.lanes, self.max_offset) if not (m <= width * MIDDLE)]


def lane_offsets(track: Track, lane_index: int, x, y):
    """Absolute lateral offsets of the samples that lie in the lane's judged central window."""
    lane = track.lanes[lane_index]
    along, lateral = lane.frame(x, y)
    blue = lane.length - lane.width  # blue part between the two corner squares
    lo = lane.width / 2 + CENTRAL[0] * blue
    hi = lane.width / 2 + CENTRAL[1] * blue
    near = (along >= lo) & (along <= hi) & (np.abs(lateral) < lane.length / 2)
    return np.abs(lateral[near])


def score_laps(track: Track, t, x, y, laps) -> list[LapResult]:
    """Judge each (start corner, start tick, end tick) lap from the true trajectory."""
    out = []
    n = len(track.lanes)
    for i, (corner, a, b) in enumerate(laps):
        xs, ys = x[a:b + 1], y[a:b + 1]
        means, maxes, lanes = [], [], []
        good = True
        for j in range(n):
            lane = (corner + j) % n
            off = lane_offsets(track, lane, xs, ys)
            lanes.append(lane)
            if off.size == 0:
                means.append(math.nan)
                maxes.append(math.inf)
                good = False
                continue
            means.append(float(off.mean()))
            maxes.append(float(off.max()))
            if off.max() > track.lanes[lane].width * MIDDLE:
                good = False
        out.append(LapResult(i, corner, float(t[a]), float(t[b]), good, means, maxes, lanes))
    return out


def count_laps(track: Track, x, y) -> list[tuple[int, int, int]]:
    counter = LapCounter(track)
    for k in range(len(x)):
        counter.update(float(x[k]), float(y[k]), k)
    return counter.laps


def longest_streak(flags) -> int:
    best = cur = 0
    for f in flags:
        cur = cur + 1 if f else 0
        best = max(best, cur)
    return best


def summarize(track: Track, trace, laps: list[LapResult], wall_time: float | None = None) -> dict:
    """The run's summary, as ``thymio-fsm run --json`` prints it."""
    good = [lap.good for lap in laps]
    period = float(np.median(np.diff(trace.t))) if len(trace.t) > 1 else 0.0
    off = 0.0
    if len(trace.t) and track.lanes:
        floor_cut = (track.floor_value + max(v for v in track.colours.values() if v != track.floor_value)) / 2 \
            if len(track.colours) > 1 else track.floor_value
        off = float(np.all(trace.readings >= floor_cut, axis=1).sum() * period)
    first_good = next((lap for lap in laps if lap.good), None)
    return {
        "laps": len(laps),
        "good_laps": int(sum(good)),
        "good_fraction": (sum(good) / len(laps)) if laps else 0.0,
        "longest_good_streak": longest_streak(good),
        "off_track_s": round(off, 3),
        "time_to_first_good_lap_s": round(first_good.t_end, 3) if first_good else None,
        "sim_time_s": round(float(trace.t[-1]) if len(trace.t) else 0.0, 3),
        "wall_time_s": round(wall_time, 3) if wall_time is not None else None,
    }
