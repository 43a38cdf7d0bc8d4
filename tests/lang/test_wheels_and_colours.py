"""Drives written as wheel speeds, Thymio motor units, and colours declared only where a machine
classifies (docs/language.md, "Drive" and "Colours")."""
from __future__ import annotations

import pytest

import thymio_fsm
from tests.support.refusals import refused_at
from thymio_fsm import Observation
from thymio_fsm.lang.dump import dump
from thymio_fsm.thymio2 import SPEED_PER_UNIT, WHEEL_BASE

SPIN = "params: {fast: 300 motor, slow: 100 motor}\nstates:\n  a:\n    drive: {left: fast, right: slow}\n"


@pytest.mark.parametrize("backend", thymio_fsm.BACKENDS)
def test_a_drive_of_wheel_speeds_gives_those_wheel_speeds_back_on_every_backend(backend):
    ctrl = thymio_fsm.backend_class(backend)(thymio_fsm.loads_spec(SPIN))
    cmd = ctrl.step(Observation(0.0, (800, 800), (0.0, 0.0, 0.0)))
    left, right = cmd.wheel_speeds(WHEEL_BASE)
    assert left / SPEED_PER_UNIT == pytest.approx(300.0, abs=1e-9)
    assert right / SPEED_PER_UNIT == pytest.approx(100.0, abs=1e-9)
    assert cmd.w < 0  # the left wheel faster: clockwise


def test_the_machines_wheel_base_is_the_one_its_wheel_speeds_are_turned_with():
    spec = thymio_fsm.loads_spec("wheel_base: 20 cm\n" + SPIN)
    cmd = thymio_fsm.backend_class("compiled")(spec).step(Observation(0.0, (800, 800), (0.0, 0.0, 0.0)))
    assert cmd.w == pytest.approx(-200 * SPEED_PER_UNIT / 0.2)


def test_a_wheel_drive_dumps_and_loads_back_as_itself():
    spec = thymio_fsm.loads_spec("wheel_base: 11 cm\n" + SPIN)
    again = thymio_fsm.loads_spec(dump(spec))
    assert again == spec and again.wheel_base == 0.11 and again.states["a"].wheels is not None


BAD = [
    ("one wheel only", "states:\n  a:\n    drive: {left: 0.05}\n", 3, 12, "gives a left wheel speed but no 'right'"),
    ("wheels and v together", "states:\n  a:\n    drive: {left: 0.05, right: 0.05, v: 0.1}\n", 3, 38,
     "left and right, or v and w, not both"),
    ("a wheel speed that is an angle", "params: {a: 3 deg}\nstates:\n  a:\n    drive: {left: a, right: a}\n", 4, 19,
     "drive 'left'"),
    ("a wheel base that is not a length", "wheel_base: 3 s\nstates: {a: {}}\n", 1, 13, "'wheel_base' must be a length"),
]


@pytest.mark.parametrize("what, text, line, col, fragment", BAD, ids=[b[0] for b in BAD])
def test_each_drive_mistake_is_refused_at_its_place(what, text, line, col, fragment):
    refused_at(text, line, col, fragment)


RAW_ONLY = "states:\n  a:\n    drive: {v: 0.05, w: 0.002 * (raw(left) - raw(right))}\n"


def test_a_machine_that_reads_raw_values_only_declares_no_colours_and_any_floor_suits_it():
    from sim.judge.floorcheck import check_floor
    from sim.world.robot import load_robot
    from sim.world.track import load_track
    spec = thymio_fsm.loads_spec(RAW_ONLY)
    assert spec.colours == {} and spec.colours_read() == set()
    # enki_square's floor reads 800 / 650 / 938, none of the report's colours: nothing to misread
    assert check_floor(spec, load_track("enki_square"), load_robot("thymio2_enki")) == []


def test_the_floor_check_checks_only_the_colours_the_machine_compares_with():
    from sim.judge.floorcheck import FloorMismatch, check_floor
    from sim.world.robot import load_robot
    from sim.world.track import load_track
    track, robot = load_track("enki_square"), load_robot("thymio2_enki")
    floor_only = "colours: {blue: 600, red: 400, floor: 938}\nstates:\n  a:\n    drive: {v: 0.05, w: 0}\n" \
                 "    transitions: [{to: b, when: left == floor}]\n  b: {}\n"
    assert check_floor(thymio_fsm.loads_spec(floor_only), track, robot) == []  # blue and red misread: unasked
    with pytest.raises(FloorMismatch, match="'floor' reads 938"):
        check_floor(thymio_fsm.loads_spec(floor_only.replace("floor: 938", "floor: 1023")), track, robot)
    # a colour it never asks about, read as one it does, is a misreading that matters
    blue_is_floor = floor_only.replace("floor: 938", "floor: 800")
    with pytest.raises(FloorMismatch, match="'blue' reads 800, which machine .* classes as 'floor'"):
        check_floor(thymio_fsm.loads_spec(blue_is_floor), track, robot)
