"""The one lap metric (sim/judge/metrics.py) on every kind of track: synthetic followers whose right
answer is known, on random rectangles, polygons and closed paths, and on the shipped tracks."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, strategies as st

from sim.world.centreline import Centreline, polyline_from_segments
from sim.judge.metrics import CHUNK, LapJudge, good_fraction, judge_trace, judged_points
from sim.world.track import Stretch, Track, load_track
from sim.world.track_kinds import SENSOR_REACH, lane_geometry
from tests.support import ROOT
from tests.support.laps import follow


def geometry_track(kind, line, stretches, width, start):
    """A Track with its geometry and a one-pixel floor: the metric never reads the raster."""
    return Track("synthetic", kind, np.full((1, 1), 1023.0, dtype=np.float32), 1.0, (0.0, 0.0), {"floor": 1023},
                 {"floor": "floor"}, line, tuple(stretches), width, width / 2 + SENSOR_REACH, start)


def lane_track(corners, width):
    line, stretches, start = lane_geometry(corners, width)
    return geometry_track("lanes", line, stretches, width, start)


def path_track(start, segments, width):
    points, _, bounds = polyline_from_segments(start, segments)
    line = Centreline(points[:-1])
    return geometry_track("path", line, [Stretch(f"segment {k + 1}", lo, hi, width) for k, (lo, hi) in
                                         enumerate(bounds)], width, start)


# ---------------------------------------------------------------- strategies
@st.composite
def rectangles(draw):
    w, h = draw(st.floats(0.8, 3.0)), draw(st.floats(0.8, 3.0))
    width = draw(st.floats(0.1, 0.3))
    return lane_track([(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)], width)


@st.composite
def polygons(draw):
    """Convex polygons, corners in counter-clockwise travel order, lanes longer than 3 lane widths."""
    n = draw(st.integers(3, 8))
    width = draw(st.floats(0.1, 0.25))
    gaps = np.array(draw(st.lists(st.floats(0.5, 1.5), min_size=n, max_size=n)))
    angles = np.cumsum(gaps / gaps.sum() * 2 * math.pi)
    radius = draw(st.floats(0.8, 2.0))
    pts = [(radius * math.cos(a), radius * math.sin(a)) for a in angles]
    shortest = min(math.dist(a, b) for a, b in zip(pts, pts[1:] + pts[:1]))
    from hypothesis import assume
    assume(shortest > 3 * width)
    return lane_track(pts, width)


@st.composite
def paths(draw):
    """Closed paths of straights and arcs, point-symmetric so that they close: the second half is
    the first half again, turned by half a circle."""
    k = draw(st.integers(1, 3))
    weights = np.array(draw(st.lists(st.floats(0.3, 1.0), min_size=k, max_size=k)))
    half = []
    for wgt in weights / weights.sum():
        half.append(("straight", draw(st.floats(0.1, 1.0))))
        half.append(("arc", draw(st.floats(0.2, 0.6)), float(wgt * math.pi)))
    width = draw(st.floats(0.015, 0.05))
    return path_track((0.0, 0.0, 0.0), half + half, width)


KINDS = {"rectangle": rectangles(), "polygon": polygons(), "path": paths()}


@pytest.mark.parametrize("kind", KINDS)
@given(data=st.data())
def test_a_follower_on_the_centre_line_is_all_good(kind, data):
    track = data.draw(KINDS[kind])
    t, x, y, h = follow(track, 3)
    laps = judge_trace(track, t, x, y, h)
    assert len(laps) == 3, "three times round is three laps"
    assert all(lap.good for lap in laps), [lap.max_offset for lap in laps]


# the shipped tracks with a centre-line (an arena, boxes.yaml, has none: a floor to roam, for a time)
SHIPPED_TRACKS = sorted(p.stem for p in (ROOT / "sim" / "tracks").glob("*.yaml") if load_track(p.stem).can_count_laps)


@pytest.mark.parametrize("name", SHIPPED_TRACKS)
def test_every_shipped_track_judges_a_centre_line_follower_all_good(name):
    """The strategies above draw the kinds they know; every kind, a plugin's included, is also
    judged on its tracks: a shipped file of each, and tests/sim/test_track_kind_plugin.py's octagon."""
    track = load_track(name)
    t, x, y, h = follow(track, 2)
    laps = judge_trace(track, t, x, y, h)
    assert len(laps) == 2 and all(lap.good for lap in laps), [lap.max_offset for lap in laps]


def test_every_registered_kind_has_a_shipped_track_the_follower_runs_on():
    from sim.world.track_kinds import KINDS as REGISTERED
    assert {load_track(n).kind for n in SHIPPED_TRACKS} == set(REGISTERED) - {"arena"}  # an arena has no laps


@pytest.mark.parametrize("kind", KINDS)
@given(data=st.data(), side=st.sampled_from([1.0, -1.0]), beyond=st.floats(1.1, 1.6))
def test_a_follower_offset_beyond_the_tolerance_is_never_good(kind, data, side, beyond):
    track = data.draw(KINDS[kind])
    tol = track.stretches[0].tolerance
    t, x, y, h = follow(track, 3, offset=side * beyond * tol)
    laps = judge_trace(track, t, x, y, h)
    assert len(laps) >= 2 and not any(lap.good for lap in laps)


@pytest.mark.parametrize("kind", KINDS)
@given(data=st.data(), asked=st.integers(2, 6), done=st.integers(0, 5))
def test_stopping_after_k_of_l_laps_scores_at_most_k_over_l(kind, data, asked, done):
    track = data.draw(KINDS[kind])
    done = min(done, asked)
    t, x, y, h = follow(track, asked, stop_after=done)
    laps = judge_trace(track, t, x, y, h)
    assert len(laps) <= done
    score = good_fraction(sum(lap.good for lap in laps), len(laps), asked)
    assert score <= done / asked


@given(st.integers(1, 200), st.integers(0, 10))
@example(2, 20)  # issue 10: lost after 2 good laps of the 20 asked for is 10 %, not 100 %
def test_good_fraction_divides_by_the_laps_asked_for(done, extra):
    assert good_fraction(done, done, done + extra) == done / (done + extra)


def test_the_figure_8_crossing_is_crossed_not_taken():
    """At the crossing both branches are at distance 0: the heading tells which one the robot is on."""
    track = load_track("figure8")
    t, x, y, h = follow(track, 2)
    laps = judge_trace(track, t, x, y, h)
    assert len(laps) == 2 and all(lap.good for lap in laps)
    jx, jy = judged_points(track, x, y, h)  # the nose, which follow() keeps on the line
    s, _, d = track.centreline.project(jx, jy, h)
    assert d.max() < 1e-6
    ds = np.diff(s)
    jumps = np.abs(ds) > 0.05
    assert jumps.sum() == 2, "progress runs on through the crossing; it wraps only where each lap ends"


def test_driving_backwards_round_the_track_is_no_lap():
    track = load_track("square")
    t, x, y, h = follow(track, 2)
    laps = judge_trace(track, t, x[::-1], y[::-1], h[::-1] + math.pi)
    assert laps == []


def test_driving_the_figure_8_backwards_is_no_lap():
    """Found by the line follower's convergence property (dev profile): a robot going round the
    figure-8 against its travel direction was put on the other branch at the crossing by its heading,
    and that jump of 1.7 m counted as progress: it 'completed' a lap every 37 s."""
    track = load_track("figure8")
    t, x, y, h = follow(track, 3)
    laps = judge_trace(track, t, x[::-1], y[::-1], h[::-1] + math.pi)
    assert laps == []


def test_a_robot_that_leaves_the_track_and_comes_back_gains_no_progress_for_the_skip():
    track = load_track("square")
    t, x, y, h = follow(track, 3)
    mid = len(x) // 3
    x, y = x.copy(), y.copy()
    x[mid:mid + 400], y[mid:mid + 400] = 0.0, 0.0  # jumps to the middle of the square, off the track
    laps = judge_trace(track, t, x, y, h)
    assert len(laps) == 2, "the skipped stretch is not credited: less than three laps"
    assert laps[0].good and not laps[1].good and laps[1].off_track, "the jump falls in the second lap"


def test_online_chunks_and_a_judged_trace_agree_whatever_the_chunking():
    track = load_track("rectangle")
    t, x, y, h = follow(track, 2, offset=0.01)
    whole = judge_trace(track, t, x, y, h)
    judge = LapJudge(track, 1, 0.1)
    for a in range(0, len(x), 7):  # another chunk size
        judge.feed(x[a:a + 7], y[a:a + 7], h[a:a + 7])
    assert [(lap.tick_end, lap.good, lap.max_offset) for lap in judge.laps[0]] == \
        [(lap.tick_end, lap.good, lap.max_offset) for lap in whole]
    assert CHUNK > 7


def test_a_batch_judge_is_each_robot_judged_alone():
    track = load_track("oval")
    runs = [follow(track, 2, offset=o) for o in (0.0, 0.02, -0.04)]
    n = min(len(r[1]) for r in runs)
    judge = LapJudge(track, 3, 0.1)
    X, Y, H = (np.stack([r[i][:n] for r in runs], axis=1) for i in (1, 2, 3))
    for a in range(0, n, CHUNK):
        judge.feed(X[a:a + CHUNK], Y[a:a + CHUNK], H[a:a + CHUNK])
    for i, r in enumerate(runs):
        alone = judge_trace(track, r[0][:n], r[1][:n], r[2][:n], r[3][:n])
        assert [lap.good for lap in judge.laps[i]] == [lap.good for lap in alone]
    assert [len(laps) for laps in judge.laps] == [2, 2, 2]
    assert [lap.good for lap in judge.laps[2]] == [False, False], "4 cm off a 3 cm tolerance"
