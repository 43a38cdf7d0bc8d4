"""The inputs a machine declares under 'sensors:' besides its ground sensors: proximity readings,
buttons, the tap, and which ground value it reads (docs/language.md, "Sensors")."""
from __future__ import annotations

import random

import pytest

import thymio_fsm
from thymio_fsm import DefinitionError, Observation, ObservationError
from tests.support.refusals import refused_at

DOC = """
sensors: {ground: [left, right], proximity: [front_centre, back_left], buttons: [centre, forward], tap: true}
vars: {seen: 0}
states:
  go:
    drive: {v: 0.0001 * front_centre, w: 0}
    transitions:
      - to: wait
        when: button_centre or (tap and back_left > 1000)
        do: [add seen 1]
  wait:
    drive: {v: 0, w: 0.1 * seen}
    transitions:
      - to: go
        when: button_forward and not button_centre
"""


def test_the_declared_inputs_are_named_and_ordered_as_an_observation_gives_them():
    spec = thymio_fsm.loads_spec(DOC)
    assert spec.inputs == (("front_centre", "proximity"), ("back_left", "proximity"), ("button_centre", "button"),
                           ("button_forward", "button"), ("tap", "tap"))
    assert spec.ground_value == "delta" and spec.sensors == ("left", "right")


def test_every_backend_reads_the_inputs_alike_by_name_or_in_order():
    spec = thymio_fsm.loads_spec(DOC)
    outs = {}
    for backend in thymio_fsm.BACKENDS:
        ctrl = thymio_fsm.backend_class(backend)(spec)
        rng, out = random.Random(3), []
        for k in range(400):
            values = {"front_centre": rng.randint(0, 4500), "back_left": rng.randint(0, 4500),
                      "button_centre": rng.random() < 0.05, "button_forward": rng.random() < 0.2,
                      "tap": rng.random() < 0.3}
            given = values if k % 2 else tuple(values.values())
            cmd = ctrl.step(Observation(0.1 * k, (800, 800), (0.0, 0.0, 0.0), given))
            out.append((cmd.state, cmd.fired, cmd.v, cmd.w))
        outs[backend] = out
    assert sum(1 for o in outs["transitions"] if o[1]) > 50  # both rows fired, many times
    assert all(out == outs["transitions"] for out in outs.values())


@pytest.mark.parametrize("bad, field", [({"front_centre": -3}, "inputs.front_centre"), ({"tap": 2}, "inputs.tap"),
                                        ({"button_centre": 0.5}, "inputs.button_centre")])
def test_a_bad_input_is_refused_naming_it(bad, field):
    good = {"front_centre": 0, "back_left": 0, "button_centre": 0, "button_forward": 0, "tap": 0}
    ctrl = thymio_fsm.backend_class("compiled")(thymio_fsm.loads_spec(DOC))
    with pytest.raises(ObservationError, match=field.replace(".", r"\.")):
        ctrl.step(Observation(0.0, (800, 800), (0.0, 0.0, 0.0), {**good, **bad}))
    with pytest.raises(ObservationError, match="expected 5 inputs"):
        ctrl.step(Observation(0.0, (800, 800), (0.0, 0.0, 0.0)))


BAD = [
    ("a proximity sensor the Thymio lacks", "sensors: {proximity: [front_middle]}\nstates: {a: {}}\n", 1, 23,
     "a Thymio has no proximity 'front_middle'"),
    ("a button the Thymio lacks", "sensors: {buttons: [center]}\nstates: {a: {}}\n", 1, 21,
     "did you mean 'centre'"),
    ("a ground value that is none", "sensors: {ground_value: ambient}\nstates: {a: {}}\n", 1, 25,
     "'sensors.ground_value' must be one of delta, reflected"),
    ("an unknown key", "sensors: {prox: [front_left]}\nstates: {a: {}}\n", 1, 11, "unknown key 'prox' in 'sensors'"),
    ("a button read as a number", "sensors: {buttons: [centre]}\nstates:\n  a:\n    drive: {v: button_centre, w: 0}\n",
     4, 16, "drive 'v'"),
]


@pytest.mark.parametrize("what, text, line, col, fragment", BAD, ids=[b[0] for b in BAD])
def test_each_sensor_mistake_is_refused_at_its_place(what, text, line, col, fragment):
    refused_at(text, line, col, fragment)


def test_the_inputs_compile_to_aseba_from_the_test_events_and_from_the_robots_own_variables():
    """The test mode takes them in the obs event after the pose, in the machine's order; the robot
    program reads prox.horizontal[], button.* and a tap since the last tick (onevent tap). A machine
    that reads the centre button keeps it: it no longer stops the program."""
    from thymio_fsm.aseba.compile import compile_machine
    from thymio_fsm.aseba.robot import compile_for_robot
    spec = thymio_fsm.loads_spec(DOC.replace("states:", "limits: {w: 3 rad/s}  # w is 0.1 * seen, unbounded\nstates:"))
    test = compile_machine(spec)
    assert test.inputs == ("front_centre", "back_left", "button_centre", "button_forward", "tap")
    for k in range(5):
        assert f"inp[{k}] = event.args[{7 + k}]" in test.code  # after dt, t, two readings, x, y, yaw
    robot = compile_for_robot(spec).code
    for line in ("inp[0] = prox.horizontal[2]", "inp[1] = prox.horizontal[5]", "inp[2] = button.center",
                 "inp[3] = button.forward", "inp[4] = tapped", "onevent tap"):
        assert line in robot, line
    assert "onevent button.center" not in robot
    without = DOC.replace("centre, forward", "forward").replace("button_centre", "tap").replace("0.1 * seen", "0.1")
    assert "onevent button.center" in compile_for_robot(thymio_fsm.loads_spec(without)).code
    with pytest.raises(DefinitionError, match=r"wait\.w: it can reach -1638\.3 to 1638\.3 rad/s, which has no 16-bit "
                                              r"form in units of 1 mrad/s; give the machine limits \(limits: \{w: "):
        compile_machine(thymio_fsm.loads_spec(DOC))
