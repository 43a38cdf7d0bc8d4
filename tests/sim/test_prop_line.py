"""The second behaviour's property: line_follower converges onto the line from near it, on both paths."""
from __future__ import annotations

import numpy as np
from hypothesis import given, note, strategies as st

import thymio_fsm
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.judge.strategies import describe_start, start_poses
from sim.world.track import load_track
from tests.support.budget import budget
from tests.support import MACHINES

LINE = str(MACHINES / "line_follower.yaml")
CTRL = thymio_fsm.load(LINE)
ENKI = load_robot("thymio2")
OVAL, EIGHT = load_track("oval"), load_track("figure8")


REACH = 0.05 + 0.075  # 5 cm from the line, plus the sensors' reach ahead of the axle


def one_branch_in_reach(track, start) -> bool:
    """Whether every stretch of line within the robot's reach is one branch of the path.

    At the figure-8's crossing a start within 5 cm of one branch can have its sensors over the other
    one: "the line" is then two lines, and a follower may take the other, against its travel
    direction (found by this property, dev profile: start (0.031, -0.039, 170 deg), seed 0). The
    property is about starts where the line to follow is unambiguous.
    """
    line = track.centreline
    s = np.arange(0.0, line.length, 0.005)
    x, y, _ = line.at(s)
    near = s[np.hypot(x - start[0], y - start[1]) <= REACH]
    if near.size == 0:
        return True
    gaps = np.diff(np.sort(near))
    wrap = line.length - (near.max() - near.min())
    return int((gaps > 0.05).sum() + (wrap > 0.05)) <= 1  # one contiguous run of arc length


def near_the_line(track):
    # the robot's centre within 5 cm of the line's middle: 'near' counts from the line's edge
    return start_poses(track, where="near_track", near=0.05 - track.width / 2, heading="along",
                       spread_deg=45).filter(lambda p: one_branch_in_reach(track, p))


def converges(track, start, seed):
    note(describe_start("machines/line_follower.yaml", start, seed, track=track.name, laps=4, max_time=600))
    run = simulate(CTRL, track, ENKI, seed=seed, start=start, laps=4, max_time=600)
    good = [lap.good for lap in run.laps]
    assert len(good) == 4, f"only {len(good)} laps in {run.summary['sim_time_s']} s"
    assert all(good[1:]), f"every lap after the first is good: {good}"


@budget(ci=10, dev=60, soak=1000)
@given(near_the_line(OVAL), st.integers(0, 2**31 - 1))
def test_line_follower_converges_on_the_oval(start, seed):
    """From any start within 5 cm of the line, heading within 45 deg of it: good laps from lap 2 on."""
    converges(OVAL, start, seed)


@budget(ci=10, dev=60, soak=1000)
@given(near_the_line(EIGHT), st.integers(0, 2**31 - 1))
def test_line_follower_converges_on_the_figure_8(start, seed):
    """The same on a path that crosses itself: the crossing must not send it down the other branch."""
    converges(EIGHT, start, seed)


def test_a_start_in_reach_of_both_branches_of_the_crossing_is_outside_the_property():
    assert not one_branch_in_reach(EIGHT, (0.031249872302090843, -0.039031339729799386, 2.9664643923333456))
    assert one_branch_in_reach(EIGHT, EIGHT.start[:2] + (0.0,)) is False, "the default start is the crossing"
    assert one_branch_in_reach(EIGHT, (0.40, 0.25, 0.0)) and one_branch_in_reach(OVAL, OVAL.start)
