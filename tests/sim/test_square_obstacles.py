"""machines/square_obstacles.yaml on sim/tracks/square_box.yaml: square_track that stops for a box on
a lane and goes round it (or waits); and the batch simulator's proximity sensors and obstacles,
which must be the single run's, robot for robot and draw for draw."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, note, strategies as st

import thymio_fsm
from sim.engine.batch import simulate_batch
from sim.engine.run import simulate
from sim.physics import proximity as P
from sim.studies.stress import corner_stats
from sim.world.obstacles import SIGHT, stretches_clear_of, touches
from sim.world.robot import load_robot
from sim.world.track import load_track
from tests.support import MACHINES
from tests.support.budget import budget

BOXED = load_track("square_box")
PLAIN = load_track("square_1_5m")  # the same square without its box
ROBOT = load_robot("thymio2")
SPEC = thymio_fsm.load_spec(MACHINES / "square_obstacles.yaml")


def test_the_box_lane_is_judged_only_out_of_the_box_s_sight():
    # lane 2 runs up x = 0.75 m; the 12 cm box at y = 0 stands on its middle, so from SIGHT before
    # it to SIGHT past it the lane is not judged, and the rest of it is, in two parts
    lanes = {st.name: (st.lo, st.hi) for st in BOXED.stretches}
    assert set(lanes) == {"lane 1", "lane 2, part 1", "lane 2, part 2", "lane 3", "lane 4"}
    box_lo, box_hi = 1.5 + 0.75 - 0.06, 1.5 + 0.75 + 0.06  # arc length along the centre-line
    assert lanes["lane 2, part 1"] == pytest.approx((1.875, box_lo - SIGHT), abs=1e-3)
    assert lanes["lane 2, part 2"] == pytest.approx((box_hi + SIGHT, 2.625), abs=1e-3)
    assert [st for st in BOXED.stretches if not st.name.startswith("lane 2")] == \
        [st for st in PLAIN.stretches if st.name != "lane 2"]


def test_a_batch_robot_with_proximity_sensors_among_obstacles_follows_its_single_run():
    seeds, starts = [3, 4, 5], [BOXED.start, (-0.2, -0.75, 0.05), (0.75, -0.5, math.radians(88))]
    batch = simulate_batch(SPEC, BOXED, ROBOT, seeds=seeds, starts=starts, laps=1, max_time=250)
    for i, (seed, start) in enumerate(zip(seeds, starts)):  # one lap each: the box is on its second lane
        one = simulate(thymio_fsm.Controller(SPEC), BOXED, ROBOT, seed=seed, start=start, laps=1, max_time=250)
        assert "blocked" in one.trace.state, "each run meets the box"
        assert batch.good[i] == [lap.good for lap in one.laps], i
        assert batch.sim_time[i] == pytest.approx(one.summary["sim_time_s"]), i
        # the corners after the box are where a different reading would show first
        assert batch.exit_error[i] == corner_stats(one.trace, math.pi / 2, SPEC)["exit_error"], i
        assert batch.collisions[i] == one.summary["collisions"] == 0, i


def test_a_blind_robot_is_stopped_at_the_box_and_the_collision_counted_once():
    blind = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    one = simulate(thymio_fsm.Controller(blind), BOXED, ROBOT, seed=0, laps=None, max_time=150)
    tr = one.trace
    # a move that would touch the box is refused whole, so the robot rests up to one tick's motion
    # (1 cm) short of it; a later move that the wheel noise makes shorter than that gap is let through,
    # and the next push is a second contact. Counted: each run of refused moves once, never each tick
    # (seed 0 rests 1 cm short from 38 s, creeps up to the face at 147 s: two contacts, 1,100 refused ticks)
    refused = np.hypot(np.diff(tr.x), np.diff(tr.y)) < 1e-12
    runs_of_refusals = int(np.sum(refused[1:] & ~refused[:-1]) + refused[0])
    assert refused.sum() > 1000 and 1 <= runs_of_refusals <= 2
    assert one.summary["collisions"] == runs_of_refusals
    assert not any(touches(x, y, a, BOXED.obstacles) for x, y, a in zip(tr.x, tr.y, tr.yaw))
    assert tr.state[-1] == "forward" and tr.v[-1] > 0, "it still drives, into the box"
    assert tr.y[-1] == pytest.approx(-0.06 - 0.08, abs=0.011), "its nose (8 cm ahead) at the box's face"
    batch = simulate_batch(blind, BOXED, ROBOT, seeds=[0], laps=None, max_time=150)
    assert batch.collisions.tolist() == [runs_of_refusals]


def test_with_go_round_0_the_robot_waits_before_the_box_for_as_long_as_it_is_there():
    waiting = thymio_fsm.load_spec(MACHINES / "square_obstacles.yaml", overrides={"go_round": 0})
    one = simulate(thymio_fsm.Controller(waiting), BOXED, ROBOT, seed=1, laps=None, max_time=200)
    tr = one.trace
    first = tr.state.index("blocked")
    assert set(tr.state[first:]) == {"blocked"}, "it never moves on"
    assert tr.t[-1] - tr.t[first] > 100
    assert one.summary["collisions"] == 0
    gap = -0.06 - tr.y[-1]  # the box's face to the axle
    assert 0.20 <= gap <= SIGHT + 1e-9, f"stopped {gap * 100:.1f} cm short of the box"


def boxed(along: float, across: float, length: float, width: float):
    """square_1_5m with one box on lane 2 (x = 0.75 m, travelled up): ``along`` from the lane's
    corner centre, ``across`` to the left of the lane's middle."""
    box = P.box(0.75 - across, -0.75 + along, width, length, 0.0)  # its size: along x, then along y
    obstacles = P.Obstacles(polygons=(box,), polygon_heights=(0.1,))
    return replace(PLAIN, name="square_1_5m+box", obstacles=obstacles,
                   stretches=stretches_clear_of(PLAIN, obstacles), _cache=PLAIN._cache)


@budget(ci=6, dev=40, soak=300)
@given(along=st.floats(0.45, 1.05), across=st.floats(-0.02, 0.02), length=st.floats(0.04, 0.12),
       width=st.floats(0.04, 0.12), seed=st.integers(0, 2**16))
@example(along=0.75, across=0.0, length=0.12, width=0.12, seed=0)  # square_box's own box
@example(along=0.45, across=0.02, length=0.12, width=0.12, seed=1)  # nearest the corner, on the inside
# found by this property (dev): a narrow box reads ~80 through Enki's model 20 cm ahead, under the
# first 'seen' of 1000, so the robot stopped 14 cm short, not 22, and its way round, measured from
# there, ended where the lane is judged again. Now 'seen' is 40 and the way round is measured from
# where it starts, at the near reading
@example(along=0.625, across=0.0, length=0.0625, width=0.046875, seed=0)
def test_square_obstacles_goes_round_any_box_on_a_lane_and_is_back_on_its_middle(along, across, length, width, seed):
    """Wherever a box up to 12 x 12 cm stands on a lane's middle part (within 2 cm of its middle):
    the robot never touches it, and the lap round it is good: it never left the track, and it was
    back on the lane's middle third where the box is out of sight."""
    track = boxed(along, across, length, width)
    note(f"box at {along:.3f} m along lane 2, {across * 100:.1f} cm left, {length * 100:.1f} x {width * 100:.1f} cm")
    ctrl = thymio_fsm.load(MACHINES / "square_obstacles.yaml", backend="compiled")
    run = simulate(ctrl, track, ROBOT, seed=seed, laps=1, max_time=300)
    assert "pass_by" in run.trace.state, "it went round the box"
    assert run.summary["collisions"] == 0
    assert len(run.laps) == 1 and run.laps[0].good, run.laps[0] if run.laps else "no lap"
