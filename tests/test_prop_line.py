"""The second behaviour's property: line_follower converges onto the line from near it, on both paths."""
from __future__ import annotations

from hypothesis import given, note, strategies as st

import thymio_fsm
from sim.robot import load_robot
from sim.run import simulate
from sim.strategies import describe_start, start_poses
from sim.track import load_track
from tests.budget import budget
from tests.conftest import MACHINES

LINE = str(MACHINES / "line_follower.yaml")
CTRL = thymio_fsm.load(LINE)
ENKI = load_robot("thymio2")
OVAL, EIGHT = load_track("oval"), load_track("figure8")


def near_the_line(track):
    # the robot's centre within 5 cm of the line's middle: 'near' counts from the line's edge
    return start_poses(track, where="near_track", near=0.05 - track.width / 2, heading="along", spread_deg=45)


def converges(track, start, seed):
    note(describe_start("machines/line_follower.yaml", start, seed, track=track.name))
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
