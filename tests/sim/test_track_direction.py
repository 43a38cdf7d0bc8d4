"""Issue 25, findings 4, 5 and 7: tracks have a travel direction; a run that laps backwards says so;
start poses inside a small clockwise circuit draw without failing hypothesis' health check; a
polygon whose corners turn other than the machine's turn_angle is warned about.
"""
from __future__ import annotations

import os
import tempfile

import pytest
from hypothesis import given

import thymio_fsm
from tests.support import ROOT as _ROOT
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.judge.strategies import start_poses
from sim.world.track import load_track
from thymio_fsm.cli import main

from tests.support.budget import budget

ROOT = str(_ROOT)  # the repository
SQUARE = os.path.join(ROOT, "machines", "square_track.yaml")
CLOCKWISE = f"""
extends: {SQUARE}
name: clockwise
states:
  turn:
    drive: {{v: 0, w: -turn_rate}}
"""
def loads_track(text: str):
    fd, path = tempfile.mkstemp(suffix=".yaml")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    try:
        return load_track(path)
    finally:
        os.remove(path)


# a small clockwise lanes circuit: corners listed clockwise
SMALL_CW = loads_track("""
kind: lanes
name: small_cw
lane_width: 20 cm
margin: 0.3 m
corners: [[-0.4 m, -0.3 m], [-0.4 m, 0.3 m], [0.4 m, 0.3 m], [0.4 m, -0.3 m]]
""")


def test_square_and_rectangle_take_a_direction_and_every_lane_track_knows_its_own():
    assert load_track("square").direction == "ccw" and SMALL_CW.direction == "cw"
    cw = loads_track("kind: square\ndirection: cw\n")
    assert cw.direction == "cw" and loads_track("kind: rectangle\ndirection: cw\n").direction == "cw"
    assert load_track("figure8").direction is None  # its loops go opposite ways
    with pytest.raises(thymio_fsm.DefinitionError, match="direction must be ccw .* or cw"):
        loads_track("kind: square\ndirection: left\n")


def test_a_clockwise_machine_laps_a_clockwise_square(tmp_path):
    machine = tmp_path / "cw.yaml"
    machine.write_text(CLOCKWISE)
    run = simulate(thymio_fsm.load(str(machine)), loads_track("kind: square\ndirection: cw\n"),
                   load_robot("thymio2"), seed=0, laps=2, max_time=400)
    assert run.summary["good_laps"] == 2 and run.summary["progress_m"] > 0


def test_lapping_the_wrong_way_is_a_warning_with_the_way_out(tmp_path, capsys):
    machine = tmp_path / "cw.yaml"
    machine.write_text(CLOCKWISE)
    # seed 1 goes round the wrong way. Not every seed does: with seed 0 the robot meets the outer
    # floor at its first corner, and the safety net's counter-clockwise turns put it back the right way
    # round (measured since the footprint is read between pixel centres, issue 30)
    assert main(["run", str(machine), "--laps", "2", "--max-time", "300", "--seed", "1", "--json"]) == 0
    out, err = capsys.readouterr()
    assert '"progress_m": -' in out
    assert main(["run", str(machine), "--laps", "2", "--max-time", "300", "--seed", "1"]) == 0
    err = capsys.readouterr().err
    assert "went round 'square' the wrong way" in err and "direction: cw" in err


def test_a_run_the_right_way_round_is_not_warned(capsys):
    assert main(["run", SQUARE, "--laps", "1"]) == 0
    assert "wrong way" not in capsys.readouterr().err


@budget(ci=50, dev=200, soak=2000)
@given(start_poses(SMALL_CW, where="floor_inside", heading="any"))
def test_floor_inside_starts_on_a_small_clockwise_circuit_pass_the_health_check(start):
    # before, the draws came from the whole extent: 50 filtered for 7 kept, a failed health check
    assert SMALL_CW.centreline.contains(start[0], start[1])
    assert SMALL_CW.value_at(start[0], start[1]) == SMALL_CW.floor_value


@budget(ci=30, dev=100, soak=1000)
@given(start_poses(SMALL_CW, where="floor_outside", heading="any"))
def test_floor_outside_starts_stay_outside(start):
    assert not SMALL_CW.centreline.contains(start[0], start[1])


def test_a_polygon_whose_corners_turn_other_than_turn_angle_is_warned(capsys):
    assert main(["run", SQUARE, "--track", "hexagon", "--laps", "1", "--max-time", "60"]) == 0
    err = capsys.readouterr().err
    assert "turn_angle 90 deg but track 'hexagon' turns 60 deg" in err and "--set turn_angle=60deg" in err
    assert main(["run", SQUARE, "--track", "hexagon", "--laps", "1", "--max-time", "60",
                 "--set", "turn_angle=60deg"]) == 0
    assert "turn_angle" not in capsys.readouterr().err


def test_the_stress_cases_own_100_deg_turn_is_not_warned_about():
    from sim.studies import stress
    assert not any("turn_angle" in w for w in stress.check_worlds([stress.CASES["turn_100"]], "square"))
