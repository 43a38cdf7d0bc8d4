"""Issue 11, the typed language with units: every expression is dimension-checked where it is written.

Each case below validated before (a speed drove w, a length was compared with an angle, 20 meant
radians and the robot spun for ever); now each is an error at path:line:col with the way out.
"""
from __future__ import annotations

import math
import textwrap

import pytest

import thymio_fsm
from thymio_fsm import DefinitionError
from thymio_fsm.lang import dims as D
from tests.support import MACHINES

SQUARE = str(MACHINES / "square_track.yaml")


def problem(text: str, fragment: str, overrides=None):
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.loads_spec(textwrap.dedent(text), "m.yaml", overrides)
    match = [p for p in info.value.problems if fragment in p.message]
    assert match, str(info.value)
    return match[0]


MACHINE = """\
params: {speed: 0.1 m/s, rate: 0.5 rad/s, angle: 90 deg, gap: 5 cm, wait: 2 s}
snapshots: [mark]
states:
  go:
    drive: {v: V, w: W}
    transitions: [{to: go, when: "G", do: [snapshot mark]}]
"""


def doc(v="speed", w="rate", g="left == red"):
    return MACHINE.replace("V", v).replace("W", w).replace("G", g)


@pytest.mark.parametrize("v, w, col, fragment", [
    ("speed", "speed", 26, "speed (m/s), but drive 'w' takes an angular speed (rad/s)"),
    ("rate", "rate", 16, "angular speed (rad/s), but drive 'v' takes a speed (m/s)"),
    ("gap", "0", 16, "length (m), but drive 'v' takes a speed"),
    ("speed", "angle", 26, "angle (rad), but drive 'w' takes an angular speed"),
    ("speed + rate", "0", 22, "cannot add an angular speed to a speed"),
])
def test_a_drive_has_the_dimension_of_its_motor_command(v, w, col, fragment):
    p = problem(doc(v=v, w=w), fragment)
    assert (p.loc.path, p.loc.line, p.loc.col) == ("m.yaml", 5, col)


@pytest.mark.parametrize("guard, col, fragment", [
    ("dist(mark) > angle", 46, "cannot compare a length with an angle"),
    ("turned(mark) >= gap", 48, "cannot compare an angle with a length"),
    ("time_in_state > gap", 49, "cannot compare a time with a length"),
    ("raw(left) > gap", 45, "cannot compare a reading with a length"),
    ("cos(gap) > 0", 35, "cos() takes an angle, but gap is a length"),
    ("turned(mark) > 20", 48, "for degrees write deg(20)"),
    ("-20 > turned(mark)", 39, "20 rad = -1146 deg"),
    ("cos(yaw) > 2", 44, "cos(yaw) lies in [-1, 1]"),
    ("dist(mark) < -0.1", 46, "dist(mark) lies in [0, inf]"),
])
def test_a_guard_compares_things_of_one_dimension_that_can_change(guard, col, fragment):
    # the column is the comparison's operator (or the call) inside `when: "..."`, which starts at 35
    p = problem(doc(g=guard), fragment)
    assert (p.loc.line, p.loc.col) == (6, col)


@pytest.mark.parametrize("v, w, g", [
    ("gap / wait", "angle / wait", "dist(mark) > gap and turned(mark) >= angle"),
    ("speed * 0.5 + gap / wait", "rate * cos(turned(mark))", "time_in_state >= 6.283 / rate"),  # radians are plain in SI
    ("speed", "speed / sqrt(gap * gap + gap * speed * time_in_state)", "true"),  # v / r is an angular speed
    ("0.003 * (raw(left) - raw(right))", "0.002 * (raw(left) - raw(right))", "raw(left) > 800"),
    ("speed", "deg(20) / wait", "turned(mark) >= deg(20) and x - mark.x < gap"),
])
def test_well_dimensioned_machines_load(v, w, g):
    thymio_fsm.loads_spec(doc(v=v, w=w, g=g))


def test_a_plain_override_of_an_angle_param_is_explained_in_both_units_where_it_is_compared():
    # fallback_turn has no range: the loader cannot refuse 20, but 20 rad can never be turned()
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.load_spec(SQUARE, overrides={"fallback_turn": 20})
    text = str(info.value)
    assert "turned(fallback_start) lies in [-3.142, 3.142]" in text
    assert "param 'fallback_turn' is 20 rad = 1146 deg" in text and "--set fallback_turn=20deg" in text
    assert thymio_fsm.load_spec(SQUARE, overrides={"fallback_turn": "20deg"}).params["fallback_turn"].value == \
        pytest.approx(math.radians(20))


def test_every_shipped_machine_is_well_dimensioned():
    for path in sorted(MACHINES.glob("*.yaml")):
        thymio_fsm.load_spec(path)


@pytest.mark.parametrize("a, b, same", [
    (D.TIME, "angle^-1*time", True),        # 2 pi / an angular speed is a time
    (D.ANGULAR, "time^-1", True),           # v / r
    (D.SPEED, D.ANGULAR, False),
    (D.LENGTH, D.ANGLE, False),
    (D.ANGLE, None, True),                  # a plain number fits anything
    (D.READING, D.LENGTH, False),
    (D.READING, D.ANGLE, False),
])
def test_the_unit_rules(a, b, same):
    try:
        D.unify(a, b, "x")
        ok = True
    except D.DimensionError:
        ok = False
    assert ok == same
    assert D.divide(D.LENGTH, D.TIME) == D.SPEED and D.multiply(D.ANGULAR, D.TIME) == D.ANGLE
    assert D.root(D.multiply(D.LENGTH, D.LENGTH)) == D.LENGTH
    assert D.multiply(None, D.READING) == D.READING and D.divide(D.READING, D.READING) is None
