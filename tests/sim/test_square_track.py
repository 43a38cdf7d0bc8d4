"""square_track driven by hand-written sensor sequences through every declared transition.

The pose is integrated from the controller's own commands (exact unicycle kinematics at
10 Hz), so the odometry guards (0.2 m advance, 90 deg turn, 20 deg and 0.3 rad turns)
are met the way a robot would meet them. Each command is checked against the report.
"""
from __future__ import annotations

import math

import pytest

import thymio_fsm
from thymio_fsm import Observation
from tests.support import MACHINES

BLUE, RED, FLOOR = 862, 730, 1023
DT = 0.1


class ScriptedRobot:
    """Feeds scripted readings; moves by the last command, like a robot between two ticks."""

    def __init__(self, machine="square_track.yaml", **overrides):
        self.ctrl = thymio_fsm.load(MACHINES / machine, overrides=overrides)
        self.t = 0.0
        self.x = self.y = self.yaw = 0.0
        self.cmd = None
        self.history = []

    def tick(self, left, right):
        if self.cmd is not None:
            v, w = self.cmd.v, self.cmd.w
            if abs(w) < 1e-12:
                self.x += v * DT * math.cos(self.yaw)
                self.y += v * DT * math.sin(self.yaw)
            else:
                self.x += v / w * (math.sin(self.yaw + w * DT) - math.sin(self.yaw))
                self.y -= v / w * (math.cos(self.yaw + w * DT) - math.cos(self.yaw))
                self.yaw += w * DT
            self.t += DT
        self.cmd = self.ctrl.step(Observation(self.t, {"left": left, "right": right}, (self.x, self.y, self.yaw)))
        self.history.append(self.cmd)
        return self.cmd

    def until(self, state, left, right, max_ticks=400):
        for _ in range(max_ticks):
            if self.tick(left, right).state == state:
                return self.cmd
        raise AssertionError(f"never reached {state!r}; stuck in {self.cmd.state!r}")

    def hold(self, left, right, ticks):
        for _ in range(ticks):
            self.tick(left, right)
        return self.cmd


P = thymio_fsm.load_spec(MACHINES / "square_track.yaml").params


def param(name):
    return P[name].value


def test_lap_corner_and_exit_follow_the_report():
    r = ScriptedRobot()
    cmd = r.tick(FLOOR, FLOOR)
    assert cmd.state == "look_around" and (cmd.v, cmd.w) == (0.0, param("floor_turn_rate")), \
        "off the track at start-up: turn in place once, looking for it (safety net not armed)"
    assert r.tick(BLUE, BLUE).fired == "look_around->forward"
    cmd = r.hold(BLUE, BLUE, 5)
    assert (cmd.v, cmd.w) == (param("cruise_speed"), 0.0), "report §II: straight ahead on blue"
    last_blue_x = r.x
    assert r.tick(RED, BLUE).fired == "forward->advance"
    cmd = r.until("turn", RED, RED)
    assert cmd.fired == "advance->turn"
    # report §III: the turn starts once 0.2 m past the last all-blue snapshot
    assert r.x - last_blue_x >= param("advance")
    assert r.x - last_blue_x < param("advance") + param("cruise_speed") * DT + 1e-9
    assert (cmd.v, cmd.w) == (0.0, param("turn_rate")), "turns counter-clockwise in place"
    yaw_at_snapshot = r.yaw
    cmd = r.until("exit", RED, RED)
    assert cmd.fired == "turn->exit"
    # report §III: cos(yaw - yaw at snapshot) <= 0 -> stop at the first tick past 90 deg
    overshoot = math.degrees(r.yaw - yaw_at_snapshot) - 90.0
    assert 0.0 <= overshoot < math.degrees(param("turn_rate") * DT)
    assert (cmd.v, cmd.w) == (param("exit_speed"), 0.0), "report §IV: leave the red square at 0.01 m/s"
    r.hold(RED, RED, 3)
    # report §IV: left reaches blue first -> the robot faces clockwise of the lane -> rotate ccw
    cmd = r.tick(BLUE, 800)
    assert cmd.fired == "exit->align" and cmd.w == pytest.approx(min(param("align_rate"), param("align_gain") * 62))
    assert r.tick(790, BLUE).w < 0, "right bluer -> rotate clockwise"
    assert r.tick(BLUE, BLUE).w == 0.0, "equal readings: square to the edge, no rotation"
    cmd = r.until("leave", BLUE, BLUE)
    assert cmd.fired == "align->leave" and r.ctrl.time_in_state == 0.0
    assert (cmd.v, cmd.w) == (param("exit_speed"), 0.0)
    # a clear disagreement while leaving sends it back to align
    r.tick(BLUE, RED)
    assert r.tick(BLUE, RED).fired == "leave->align"
    r.until("leave", BLUE, BLUE)
    assert r.tick(BLUE, BLUE).state == "leave", "one both-blue reading is not yet confident"
    assert r.tick(BLUE, BLUE).fired == "leave->forward"
    assert (r.cmd.v, r.cmd.w) == (param("cruise_speed"), 0.0)


def _to_exit(r):
    r.tick(BLUE, BLUE)
    r.tick(RED, RED)
    r.until("exit", RED, RED)
    r.tick(RED, RED)


def test_a_turn_that_ends_on_blue_backs_up_first():
    r = ScriptedRobot()
    r.tick(BLUE, BLUE)
    r.tick(RED, RED)
    r.until("exit", RED, RED)
    cmd = r.tick(BLUE, RED)
    assert cmd.fired == "exit->back_up" and cmd.v == -param("exit_speed")
    r.hold(RED, RED, 5)
    assert r.cmd.state == "back_up", "keeps reversing for a second once both read red"
    assert r.until("exit", RED, RED).fired == "back_up->exit"


def test_backing_up_is_bounded_so_the_safety_net_can_still_find_the_track():
    r = ScriptedRobot()
    r.tick(BLUE, BLUE)
    r.tick(RED, RED)
    r.until("exit", RED, RED)
    r.tick(BLUE, BLUE)
    x0, y0 = r.x, r.y
    cmd = r.until("leave", BLUE, BLUE)
    assert cmd.fired == "back_up->leave"
    assert math.hypot(r.x - x0, r.y - y0) == pytest.approx(param("back_up_limit"), abs=param("exit_speed") * DT + 1e-9)
    r2 = ScriptedRobot()
    r2.tick(BLUE, BLUE)
    r2.tick(RED, RED)
    r2.until("exit", RED, RED)
    r2.tick(BLUE, BLUE)
    assert r2.tick(BLUE, FLOOR).fired == "back_up->leave", "never reverse off the track"


def test_floor_under_a_sensor_falls_back_to_the_20_degree_turn():
    r = ScriptedRobot()
    _to_exit(r)
    # report §IV: when the alignment cannot work, a 20 degree turn, away from the sensor off the track
    assert r.tick(FLOOR, RED).fired == "exit->fallback_cw"
    yaw0 = r.yaw
    cmd = r.until("exit", RED, RED)
    assert cmd.fired == "fallback_cw->exit"
    assert math.degrees(yaw0 - r.yaw) == pytest.approx(20.0, abs=math.degrees(param("turn_rate") * DT) + 1e-6)
    r.tick(RED, RED)
    assert r.tick(RED, FLOOR).fired == "exit->fallback_ccw"
    yaw0 = r.yaw
    assert r.until("exit", RED, RED).fired == "fallback_ccw->exit" and r.yaw > yaw0 + math.radians(20) - 1e-9
    r.tick(RED, RED)
    r.tick(BLUE, RED)
    assert r.tick(FLOOR, BLUE).fired == "align->fallback_cw"
    r.until("exit", RED, RED)
    r.tick(RED, RED)
    r.tick(RED, BLUE)
    assert r.tick(BLUE, FLOOR).fired == "align->fallback_ccw"
    r.until("exit", RED, RED)
    r.tick(RED, RED)
    r.tick(BLUE, BLUE)
    r.until("leave", BLUE, BLUE)
    assert r.tick(FLOOR, BLUE).fired == "leave->fallback_cw"
    r.until("exit", RED, RED)
    r.tick(RED, RED)
    r.tick(BLUE, BLUE)
    r.until("leave", BLUE, BLUE)
    assert r.tick(BLUE, FLOOR).fired == "leave->fallback_ccw"


def test_safety_net_turns_0_3_rad_ccw_again_and_again():
    r = ScriptedRobot()
    r.hold(BLUE, BLUE, 3)
    cmd = r.tick(FLOOR, FLOOR)
    assert cmd.fired == "always->out_of_bounds" and (cmd.v, cmd.w) == (0.0, param("floor_turn_rate"))
    yaw0 = r.yaw
    cmd = r.until("out_of_bounds", FLOOR, FLOOR)  # already there: wait for the re-entry
    while cmd.fired != "out_of_bounds->out_of_bounds":
        cmd = r.tick(FLOOR, FLOOR)
    first_turn = r.yaw - yaw0
    assert param("floor_turn") <= first_turn < param("floor_turn") + param("floor_turn_rate") * DT + 1e-9
    while cmd.fired != "out_of_bounds->forward":
        cmd = r.tick(BLUE, FLOOR)
    assert cmd.state == "forward"


def test_start_in_a_red_square_advances_from_the_start_pose():
    r = ScriptedRobot()
    assert r.tick(RED, RED).fired == "look_around->advance"


def test_far_from_the_track_it_turns_once_then_drives_straight_to_seek_it():
    r = ScriptedRobot()
    yaw0 = r.yaw
    cmd = r.until("seek", FLOOR, FLOOR)
    assert cmd.fired == "look_around->seek"
    assert math.degrees(r.yaw - yaw0) == pytest.approx(360.0, abs=math.degrees(param("floor_turn_rate") * DT) + 1e-6)
    assert (cmd.v, cmd.w) == (param("cruise_speed"), 0.0)
    r.hold(FLOOR, FLOOR, 50)
    assert r.cmd.state == "seek", "no safety-net spinning before the track was ever seen"
    assert r.tick(BLUE, FLOOR).fired == "seek->forward"
    r2 = ScriptedRobot()
    r2.until("seek", FLOOR, FLOOR)
    assert r2.tick(FLOOR, RED).fired == "seek->advance"


def test_every_declared_transition_was_exercised():
    """Runs every scenario above on one shared coverage count: each declared transition fires."""
    coverage = {}
    for scenario in (test_lap_corner_and_exit_follow_the_report, test_a_turn_that_ends_on_blue_backs_up_first,
                     test_backing_up_is_bounded_so_the_safety_net_can_still_find_the_track,
                     test_floor_under_a_sensor_falls_back_to_the_20_degree_turn,
                     test_safety_net_turns_0_3_rad_ccw_again_and_again,
                     test_start_in_a_red_square_advances_from_the_start_pose,
                     test_far_from_the_track_it_turns_once_then_drives_straight_to_seek_it):
        robots = []
        original = ScriptedRobot.__init__

        def spy(self, *a, **k):
            original(self, *a, **k)
            robots.append(self)
        ScriptedRobot.__init__ = spy
        try:
            scenario()
        finally:
            ScriptedRobot.__init__ = original
        for r in robots:
            for label, n in r.ctrl.coverage.items():
                coverage[label] = coverage.get(label, 0) + n
    declared = {tr.label for tr in thymio_fsm.load_spec(MACHINES / "square_track.yaml").all_transitions()}
    missing = declared - set(coverage)
    assert not missing, f"never fired: {sorted(missing)}"
    assert len(declared) == 26
