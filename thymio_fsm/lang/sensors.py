"""What a Thymio can sense besides its ground sensors, as a machine declares it under ``sensors:``.

The names are the robot's (the Aseba Thymio API): the 7 horizontal proximity sensors in the order
of ``prox.horizontal[0..6]``, the 5 capacitive buttons (``button.forward`` ...), and the
accelerometer's ``tap``. A proximity sensor is a raw reading, a button or a tap a condition.
"""
from __future__ import annotations

# prox.horizontal[0..6]: five at the front, left to right, and two at the back
PROXIMITY = ("front_left", "front_centre_left", "front_centre", "front_centre_right", "front_right",
             "back_left", "back_right")
BUTTONS = ("forward", "backward", "left", "right", "centre")
GROUND_VALUES = ("delta", "reflected")  # which of prox.ground.* the ground sensors read (THYMIO.md)
PROXIMITY_MAX = 32767  # a 16-bit reading (the firmware's are 0 to about 4500)
SENSOR_KEYS = ("ground", "ground_value", "proximity", "buttons", "tap")


def input_name(kind: str, name: str) -> str:
    """The name an expression reads an input by: a proximity sensor's own, ``button_<name>``, ``tap``."""
    return f"button_{name}" if kind == "button" else name


def aseba_variable(kind: str, name: str) -> str:
    """The Thymio variable an input comes from."""
    if kind == "proximity":
        return f"prox.horizontal[{PROXIMITY.index(name)}]"
    if kind == "button":
        return f"button.{'center' if name == 'centre' else name}"
    return "acc.tap"


__all__ = ["PROXIMITY", "BUTTONS", "GROUND_VALUES", "PROXIMITY_MAX", "SENSOR_KEYS", "input_name", "aseba_variable"]
