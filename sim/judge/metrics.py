"""Laps and lap quality, defined once for every kind of track, from the robots' true poses.

- **Progress** is arc length along the track's centre-line, at the robot centre's nearest point
  (on the branch its heading follows where a path crosses itself). It is credited only between
  two ticks that are both on the track (centre within ``track.capture`` of the centre-line), so a
  robot that leaves the track and comes back elsewhere gains nothing for the part it skipped, and
  neither does a jump faster than any robot drives (the projection changing branch at a crossing).
- **A lap** starts at the first tick and ends at the first tick where progress has risen by the
  centre-line's length above its lowest value since the lap began; the next lap starts there.
- **A good lap** (report §IV, "all 4 of the segments are crossed ... on the middle of them"): on
  every judged stretch of the track the judged point stayed within the stretch's tolerance, it
  was sampled on every stretch, and it never left the track during the lap. The judged point is
  the robot's centre on lane tracks, and its nose (its ground sensors' midpoint, 7.2 cm ahead) on
  paths, where a line follower steers its sensors: ``judged_at`` (docs/tracks.md). Progress and
  the track's capture are taken at the same point. For lane tracks a
  stretch is the central 60 % of a lane's blue part, tolerance a sixth of the lane width (the
  middle third); for paths, each segment, tolerance the line's width (docs/tracks.md).
- ``good_fraction`` = good laps / max(laps done, laps asked for): a run that stops short of the
  laps asked for cannot score more than what it did.

``LapJudge`` does this online for N robots at once, fed in chunks of ticks; the single and the
batch simulators both use it, and a trace judged afterwards (``judge_trace``) gives the same laps.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim._jit import accel
from sim.world.centreline import wrap_progress
from sim.world.track import NoCentreline, Track

CHUNK = 100  # ticks fed to the judge at a time (10 s at 10 Hz); runs stop on chunk boundaries
MAX_SPEED = 0.5  # m/s, three times a Thymio's top speed: progress faster than this is a jump, not driving


@dataclass
class LapResult:
    index: int
    t_start: float
    t_end: float
    good: bool
    max_offset: list = field(default_factory=list)  # per stretch, metres (|offset| from the centre-line)
    stretches: list = field(default_factory=list)  # stretch names, in track order
    off_track: bool = False  # left the track during the lap
    tick_start: int = 0
    tick_end: int = 0

    @property
    def time(self) -> float:
        return self.t_end - self.t_start

    def bad_stretches(self, track: Track) -> list[int]:
        return [k for k, (st, m) in enumerate(zip(track.stretches, self.max_offset)) if not (m <= st.tolerance)]

    def worst_points(self, track: Track, x, y, yaw) -> list[tuple[int, int, float]]:
        """(stretch, tick, |offset| m) where this lap was furthest from the centre-line in each of
        its bad stretches: where a plot puts its cross. ``x, y, yaw``: the whole run's true pose."""
        if self.good or not track.can_count_laps:
            return []
        a, b = self.tick_start, self.tick_end + 1
        jx, jy = judged_points(track, x[a:b], y[a:b], yaw[a:b])
        s, lat, _ = track.centreline.project(jx, jy, yaw[a:b])
        s = np.mod(s, track.centreline.length)
        out = []
        for k in self.bad_stretches(track):
            st = track.stretches[k]
            inside = (s >= st.lo) & (s <= st.hi)
            if inside.any():
                j = int(np.flatnonzero(inside)[np.argmax(np.abs(lat[inside]))])
                out.append((k, a + j, float(abs(lat[j]))))
        return out


class LapJudge:
    """Progress, laps and lap quality of N robots on one track, fed ``CHUNK`` ticks at a time."""

    def __init__(self, track: Track, n: int, period: float):
        if not track.can_count_laps:
            raise NoCentreline(track.name)
        self.line, self.capture, self.period, self.n = track.centreline, track.capture, period, n
        self.track = track
        self.max_step = MAX_SPEED * period + 0.02
        self.length = track.centreline.length
        st = track.stretches
        self.names = [s.name for s in st]
        self.lo = np.array([s.lo for s in st])
        self.hi = np.array([s.hi for s in st])
        self.tol = np.array([s.tolerance for s in st])
        self.k = 0  # ticks fed so far
        self.s_prev = np.zeros(n)
        self.on_prev = np.zeros(n, dtype=bool)
        self.P = np.zeros(n)  # progress credited so far
        self.R = np.zeros(n)  # lowest progress since the current lap began
        self.start = np.zeros(n, dtype=int)
        self.worst = np.zeros((n, len(st)))
        self.seen = np.zeros((n, len(st)), dtype=bool)
        self.off = np.zeros(n, dtype=bool)
        self.laps: list[list[LapResult]] = [[] for _ in range(n)]

    def stretch_of(self, s):
        """Index of the judged stretch each arc length lies in, or -1."""
        s = np.mod(s, self.length)
        k = np.searchsorted(self.lo, s, side="right") - 1
        inside = (k >= 0) & (s <= self.hi[np.maximum(k, 0)])
        return np.where(inside, k, -1)

    def feed(self, x, y, yaw):
        """Poses of the next ticks: arrays (ticks, robots)."""
        x, y, yaw = (np.asarray(a, dtype=float).reshape(len(a), self.n) for a in (x, y, yaw))
        m = len(x)
        if m == 0:
            return
        x, y = judged_points(self.track, x, y, yaw)
        s, lat, d = self.line.project(x, y, yaw)
        if accel.enabled():  # the same numbers, in one compiled pass over the robots (sim/_jit/accel.py)
            self._feed_compiled(s, lat, d)
            return
        on = d <= self.capture
        idx = self.stretch_of(s)
        lat = np.abs(lat)
        ds = wrap_progress(np.diff(np.vstack([self.s_prev[None], s]), axis=0), self.length)
        # a jump no robot can drive in one tick is the projection changing branch (a robot crossing a
        # figure-8 against its travel direction): no credit, as when leaving and re-joining the track
        credit = on & np.vstack([self.on_prev[None], on[:-1]]) & (np.abs(ds) <= self.max_step)
        ds = np.where(credit, ds, 0.0)
        P = np.cumsum(np.vstack([self.P[None], ds]), axis=0)[1:]  # sequential sums: chunking changes no bit
        R = np.minimum(self.R[None], np.minimum.accumulate(P, axis=0))
        ends = (P - R) >= self.length
        simple = ~ends.any(axis=0)
        if simple.any():
            robots = np.flatnonzero(simple)
            self._absorb(robots, idx[:, robots], lat[:, robots], on[:, robots])
            self.R[simple] = R[-1, simple]
        for i in np.flatnonzero(~simple):
            self._feed_one(i, P[:, i], idx[:, i], lat[:, i], on[:, i])
        self.P = P[-1].copy()
        self.s_prev, self.on_prev = s[-1].copy(), on[-1].copy()
        self.k += m

    def _feed_compiled(self, s, lat, d):
        m = len(s)
        P, idx, lat_abs = np.empty((m, self.n)), np.empty((m, self.n), dtype=np.int64), np.empty((m, self.n))
        on, ends = np.empty((m, self.n), dtype=bool), np.zeros(self.n, dtype=bool)
        accel.judge(s, lat, d, float(self.capture), self.lo, self.hi, float(self.length), float(self.max_step),
                    self.s_prev, self.on_prev, self.P, self.R, self.worst, self.seen, self.off, P, idx, lat_abs, on,
                    ends)
        for i in np.flatnonzero(ends):  # its R is still the chunk's start, as _feed_one needs
            self._feed_one(i, P[:, i], idx[:, i], lat_abs[:, i], on[:, i])
        self.k += m

    def _absorb(self, robots, ii, rr, on):
        """Add samples (ticks, len(robots)) of ``robots`` to their current laps."""
        self.off[robots] |= ~on.all(axis=0)
        cols = np.broadcast_to(robots[None, :], ii.shape)
        keep = ii >= 0
        np.maximum.at(self.worst, (cols[keep], ii[keep]), rr[keep])
        self.seen[cols[keep], ii[keep]] = True

    def _feed_one(self, i, P, idx, lat, on):
        """One robot whose chunk holds the end of a lap: split it lap by lap."""
        a, m = 0, len(P)
        R = self.R[i]
        robots = np.array([i])
        while a < m:
            lows = np.minimum(R, np.minimum.accumulate(P[a:]))
            hit = np.flatnonzero(P[a:] - lows >= self.length)
            e = a + int(hit[0]) if len(hit) else m
            b = min(e + 1, m)
            self._absorb(robots, idx[a:b, None], lat[a:b, None], on[a:b, None])
            if e == m:
                R = lows[-1]
                break
            self._close(i, self.k + e)
            R = P[e]
            # a lap's last tick is also the next one's first
            self._absorb(robots, idx[e:e + 1, None], lat[e:e + 1, None], on[e:e + 1, None])
            a = e + 1
        self.R[i] = R

    def _close(self, i, tick):
        worst = [float(w) if s else math.inf for w, s in zip(self.worst[i], self.seen[i])]
        ok = bool(self.seen[i].all() and (self.worst[i] <= self.tol).all() and not self.off[i])
        self.laps[i].append(LapResult(len(self.laps[i]), self.start[i] * self.period, tick * self.period, ok,
                                      worst, list(self.names), bool(self.off[i]), int(self.start[i]), tick))
        self.start[i] = tick
        self.worst[i] = 0.0
        self.seen[i] = False
        self.off[i] = False

    def keep(self, alive) -> None:
        """Judge on only the robots where ``alive`` holds (sim/engine/batch.py drops finished robots)."""
        alive = np.asarray(alive, dtype=bool)
        for name in ("s_prev", "on_prev", "P", "R", "start", "worst", "seen", "off"):
            setattr(self, name, getattr(self, name)[alive])
        self.laps = [laps for laps, a in zip(self.laps, alive) if a]
        self.n = len(self.laps)

    def lap_counts(self) -> np.ndarray:
        return np.array([len(laps) for laps in self.laps])

    def last_lap_end(self) -> np.ndarray:
        """Simulated time of each robot's last completed lap (0 before the first)."""
        return np.array([laps[-1].t_end if laps else 0.0 for laps in self.laps])


def judged_points(track: Track, x, y, yaw):
    """The points where laps are judged, from the robots' poses: the axle itself, or the nose
    (track.judged_lead ahead along the heading) on a track judged at the nose."""
    lead = track.judged_lead
    if not lead:
        return x, y
    yaw = np.asarray(yaw, dtype=float)
    return np.asarray(x, dtype=float) + lead * np.cos(yaw), np.asarray(y, dtype=float) + lead * np.sin(yaw)


def judge_trace(track: Track, t, x, y, yaw) -> list[LapResult]:
    """The laps of one recorded trajectory, judged as the simulators judge them online."""
    period = float(t[1] - t[0]) if len(t) > 1 else 0.1
    judge = LapJudge(track, 1, period)
    for a in range(0, len(x), CHUNK):
        judge.feed(x[a:a + CHUNK], y[a:a + CHUNK], yaw[a:a + CHUNK])
    return judge.laps[0]


def corner_events(spec) -> dict:
    """{transition label: (turn starts, turn ends, corner exit)}, from the machine's state tags.

    A turn starts on entering a state tagged ``turn`` from one that is not, and ends on leaving it
    for one that is not; a corner exit goes from a state tagged ``corner`` to one tagged ``lane``.
    A machine without tags has no corner events (the line follower).
    """
    def tags(name):
        return set(spec.states[name].tags) if name in spec.states else set()
    out = {}
    for tr in spec.all_transitions():
        src, dst = tags(tr.source) if tr.source else set(), tags(tr.dest)
        out[tr.label] = ("turn" in dst and "turn" not in src, "turn" in src and "turn" not in dst,
                         "corner" in src and "lane" in dst)
    return out


def overshoot_deg(turned: float, angle: float) -> float:
    """How far a turn of ``turned`` rad went past its ``angle``, in degrees (a corner's statistic)."""
    return math.degrees(turned - angle)


def exit_error_deg(yaw: float) -> float:
    """The heading's error from the nearest axis on leaving a corner for its lane, in degrees."""
    return abs(math.degrees((yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4))


def longest_streak(flags) -> int:
    best = cur = 0
    for f in flags:
        cur = cur + 1 if f else 0
        best = max(best, cur)
    return best


def good_fraction(good_laps: int, laps_done: int, laps_requested: int | None) -> float:
    denominator = max(laps_done, laps_requested or 0)
    return good_laps / denominator if denominator else 0.0


def net_progress(s, on_track, length: float) -> float:
    """Metres travelled along the centre-line in its direction, net (negative: the wrong way round),
    over the steps between two ticks on the track. A step across the start (s wraps) is unwrapped."""
    ds = np.diff(s)
    ds = (ds + length / 2) % length - length / 2
    both = on_track[1:] & on_track[:-1]
    return float(ds[both].sum())


def summarize(track: Track, trace, laps: list[LapResult], wall_time: float | None = None,
              laps_requested: int | None = None) -> dict:
    """The run's summary, as ``thymio-fsm run --json`` prints it."""
    good = [lap.good for lap in laps]
    period = float(np.median(np.diff(trace.t))) if len(trace.t) > 1 else 0.0
    off = progress = 0.0
    if len(trace.t) and track.can_count_laps:
        jx, jy = judged_points(track, trace.x, trace.y, trace.yaw)
        s, _, d = track.centreline.project(jx, jy, trace.yaw)
        off = float((d > track.capture).sum() * period)
        progress = net_progress(s, d <= track.capture, track.centreline.length)
    first_good = next((lap for lap in laps if lap.good), None)
    return {
        "laps": len(laps),
        "laps_requested": laps_requested,
        "good_laps": int(sum(good)),
        "good_fraction": good_fraction(int(sum(good)), len(laps), laps_requested),
        "longest_good_streak": longest_streak(good),
        "off_track_s": round(off, 3),
        "time_to_first_good_lap_s": round(first_good.t_end, 3) if first_good else None,
        "sim_time_s": round(float(trace.t[-1]) if len(trace.t) else 0.0, 3),
        "progress_m": round(progress, 3),
        "wall_time_s": round(wall_time, 3) if wall_time is not None else None,
    }


__all__ = ["overshoot_deg", "exit_error_deg", "CHUNK", "MAX_SPEED", "LapResult", "LapJudge", "judged_points", "judge_trace", "corner_events", "longest_streak",
           "good_fraction", "net_progress", "summarize"]
