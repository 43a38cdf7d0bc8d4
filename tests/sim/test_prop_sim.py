"""Properties of whole simulated runs, over fuzzed start poses, seeds, noise and params.

A failing example prints as start=(x, y, yaw), seed=s with the `thymio-fsm run` line that
replays it. The soak variants (pytest -m soak, HYPOTHESIS_PROFILE=soak) run thousands of starts.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, note, strategies as st

import thymio_fsm
from sim.world.robot import load_robot
from sim.engine.run import SimConfig, simulate
from sim.judge.strategies import describe_start, start_poses
from sim.world.track import load_track
from tests.support.budget import budget
from tests.support import MACHINES

TRACK = load_track("square")
ENKI = load_robot("thymio2")
SQUARE = str(MACHINES / "square_track.yaml")
LOST = str(MACHINES / "lost_robot.yaml")
_CTRL = {}


def ctrl(path, overrides=None):
    key = (path, tuple(sorted((overrides or {}).items())))
    if key not in _CTRL:
        _CTRL[key] = thymio_fsm.load(path, overrides=overrides)
    return _CTRL[key]


seeds = st.integers(0, 2**31 - 1)


# ---------------------------------------------------------------- converges
@budget(ci=12, dev=60, soak=2000)
@given(start_poses(TRACK, where="lane", heading="along", spread_deg=30), seeds)
# found by this property; fixed in square_track: a start on the lane's outer edge facing out (both
# sensors on the floor: the start-up look-around), and two whose alignment began with both
# footprints already on blue (the alignment now starts at mid-edge, with a lower servo gain)
@example((-0.375, -0.625, -0.5), 0)
@example((-0.375, -0.625, 0.224609375), 0)
@example((-0.375, -0.625, 0.25), 0)
# found in the full suite: off-centre into every corner, so every exit began on blue and a 4 cm
# back-up never reached red; square_track now backs up to 7 cm, inside the sensors' 7.2 cm lead
@example((-0.375, -0.4375, 0.09375), 0)
# found with the falling-gain alignment (issue 10): from a 28 deg error at the first exit the gain fell
# before the robot was square, and it left 6.7 deg off; the gain now holds for align_hold first
@example((-0.2068282756052819, 0.625, 3.6112812060756383), 96)
def test_converges_from_any_lane_start_within_30_degrees(start, seed):
    """Good laps within 2 laps, then at least 90 % good over the next 5 (report §I: > 90 %)."""
    note(describe_start("machines/square_track.yaml", start, seed, laps=7, max_time=7 * 150))
    run = simulate(ctrl(SQUARE), TRACK, ENKI, seed=seed, start=start, laps=7, max_time=7 * 150)
    good = [lap.good for lap in run.laps]
    assert len(good) == 7, f"only {len(good)} laps in {run.summary['sim_time_s']} s"
    first = good.index(True) if True in good else None
    assert first is not None and first < 2, f"no good lap within 2 laps: {good}"
    nxt = good[first + 1:first + 6]
    assert sum(nxt) >= 0.9 * len(nxt), f"laps after the first good one: {good}"


# ---------------------------------------------------------------- recovers
def recovery(machine, start, seed, horizon=150.0, track="square"):
    """(seconds until the robot is back on the track, longest later stretch with both sensors on the floor).

    Back on the track: the robot's centre (true pose) over the painted track. A footprint brushing
    a lane's edge while the robot turns beside it does not count (it did in a first version of
    this property, which then timed that start-up turn as time off the track)."""
    tr = TRACK if track == "square" else load_track(track)
    run = simulate(ctrl(machine), tr, ENKI, seed=seed, start=start, laps=None, max_time=horizon)
    lane = tr.colours[tr.roles.get("lane", tr.roles.get("line", "blue"))]
    floor = np.all(run.trace.readings >= (tr.floor_value + lane) / 2, axis=1)
    centre_on = np.array([tr.value_at(x, y) != tr.floor_value for x, y in zip(run.trace.x, run.trace.y)])
    on = np.flatnonzero(centre_on)
    if on.size == 0:
        return math.inf, math.inf
    back = float(run.trace.t[on[0]])
    longest, cur = 0, 0
    for f in floor[on[0]:]:
        cur = cur + 1 if f else 0
        longest = max(longest, cur)
    return back, longest * 0.1


@budget(ci=15, dev=100, soak=2000)
@given(start_poses(TRACK, where="near_track", heading="any", near=0.10), seeds)
@example((0.7, -0.3, 0.3), 1)  # off the outer edge facing away: square_track never comes back from here
@example((-0.15, -0.55, -1.05), 0)
@example((0.014677750174150406, 0.3011329519555369, 1.5235732360083292), 86)  # the start-up turn beside a lane
@example((0.6602899098860712, 0.7091740904852782, 0.345732619514473), 362)  # 60.3 s: seek drove off before the spiral
def test_lost_robot_recovers_from_any_pose_near_the_track(start, seed):
    """Back on the track within 60 s from the track or the floor within 10 cm of it, facing any way;
    after that never more than 10 s with both sensors on the floor."""
    note(describe_start("machines/lost_robot.yaml", start, seed, max_time=150))
    back, longest_off = recovery(LOST, start, seed)
    assert back <= 60.0, f"not back on the track within 60 s (took {back} s)"
    assert longest_off <= 10.0, f"{longest_off:.1f} s with both sensors on the floor after finding the track"


# ---------------------------------------------------------------- never crashes
def documented_overrides(spec):
    """Strategy of overrides drawn inside each param's documented range (params that declare one)."""
    ranged = {n: p for n, p in spec.params.items() if p.low is not None and p.high is not None}
    return st.fixed_dictionaries({}, optional={n: st.floats(p.low, p.high) for n, p in ranged.items()})


SQUARE_SPEC = thymio_fsm.load_spec(SQUARE)
MACHINE_FILES = sorted(str(p) for p in MACHINES.glob("*.yaml"))


@budget(ci=25, dev=200, soak=3000)
@given(st.sampled_from(MACHINE_FILES), start_poses(TRACK, where="anywhere", heading="any"), seeds,
       st.floats(0.0, 3.0), documented_overrides(SQUARE_SPEC), st.sampled_from(["thymio2", "thymio2_point"]))
def test_never_crashes(machine, start, seed, noise, overrides, robot):
    """No start, seed, noise level (0-3x) or in-range override makes the sim or the controller raise."""
    overrides = overrides if machine == SQUARE else {}
    note(describe_start(machine, start, seed, overrides, laps=3, max_time=60) + f" --noise {noise} --robot {robot}")
    c = thymio_fsm.load(machine, overrides=overrides)
    run = simulate(c, TRACK, load_robot(robot), seed=seed, start=start, laps=3, max_time=60.0,
                   config=SimConfig(noise=noise))
    assert np.isfinite(run.trace.x).all() and np.isfinite(run.trace.v).all()
    lim = c.spec.limits
    assert (np.abs(run.trace.v) <= lim["v"]).all() and (np.abs(run.trace.w) <= lim["w"]).all()


# ---------------------------------------------------------------- soak
@pytest.mark.soak
@budget(ci=2000, dev=2000, soak=2500)
@given(start_poses(TRACK, where="near_track", heading="any", near=0.10), seeds)
def test_soak_lost_robot_recovers(start, seed):
    test_lost_robot_recovers_from_any_pose_near_the_track.hypothesis.inner_test(start, seed)
