"""Issue 25: 'white - black' in a drive said only "'-' needs numbers but this is a colour". The error
now says how to get the number: a colour's reading in a param, a sensor's with raw()."""
from __future__ import annotations

import pytest

import thymio_fsm

MACHINE = """
colours: {{white: 1000, black: 100}}
params:
  contrast: white - black
states:
  s:
    drive: {{v: {v}, w: 0}}
    terminal: true
"""


def test_a_colour_in_arithmetic_says_to_take_its_reading_in_a_param():
    with pytest.raises(thymio_fsm.DefinitionError) as err:
        thymio_fsm.loads_spec(MACHINE.format(v="0.0001 * (white - black)"))
    text = str(err.value)
    assert ":7:26:" in text and "'white', a class to compare a sensor with" in text
    assert "a colour is its reading in params" in text
    # the way it names works
    assert thymio_fsm.loads_spec(MACHINE.format(v="0.0001 * contrast")).params["contrast"].value == 900


def test_a_sensor_in_arithmetic_says_raw():
    with pytest.raises(thymio_fsm.DefinitionError, match=r"use raw\(sensor\) for its reading"):
        thymio_fsm.loads_spec(MACHINE.format(v="0.0001 * (left - right)"))
