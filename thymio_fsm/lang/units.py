"""Quantities with units ("0.01 m/s", "20 deg") parsed into SI numbers with a dimension."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import ThymioFSMError
from ..thymio2 import SPEED_PER_UNIT

# unit -> (dimension, factor to SI). Angles are in radians; 'ticks' is a count, not a time.
UNITS: dict[str, tuple[str, float]] = {
    "m": ("length", 1.0),
    "cm": ("length", 0.01),
    "mm": ("length", 0.001),
    "m/s": ("speed", 1.0),
    "cm/s": ("speed", 0.01),
    "mm/s": ("speed", 0.001),
    "rad": ("angle", 1.0),
    "deg": ("angle", math.pi / 180.0),
    "rad/s": ("angular_speed", 1.0),
    "deg/s": ("angular_speed", math.pi / 180.0),
    "s": ("time", 1.0),
    "ms": ("time", 0.001),
    "Hz": ("time^-1", 1.0),  # a machine's rate ('rate: 50 Hz')
    # a Thymio motor target unit (500 -> 16.6 cm/s, thymio_fsm/thymio2.py): 'cruise: 300 motor'
    "motor": ("speed", SPEED_PER_UNIT),
    "ticks": ("ticks", 1.0),
    "tick": ("ticks", 1.0),
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/]+)?\s*$")


@dataclass(frozen=True)
class Quantity:
    value: float  # in SI units of its dimension
    dimension: str | None  # None: a plain number

    def __str__(self) -> str:
        unit = {"length": " m", "speed": " m/s", "angle": " rad", "angular_speed": " rad/s",
                "time": " s", "ticks": " ticks"}.get(self.dimension or "", "")
        return f"{self.value:g}{unit}"


class UnitError(ThymioFSMError, ValueError):
    pass


def finite_float(x) -> float | None:
    """``x`` as a finite float, or None: an integer too large for a float (hundreds of digits) is not a
    number this language can hold, and neither is NaN or an infinity."""
    try:
        value = float(x)
    except (OverflowError, ValueError, TypeError):
        return None
    return value if math.isfinite(value) else None


def short(x, most: int = 40) -> str:
    """``repr(x)``, cut to ``most`` characters with its length said: a 400-digit number in a message."""
    text = repr(x)
    return text if len(text) <= most else f"{text[:most - 10]}... ({len(text)} characters)"


def parse_quantity(text) -> Quantity:
    """Parse a number or a 'number unit' string; raise UnitError saying what would be right."""
    if isinstance(text, bool):
        raise UnitError(f"expected a number but got {text!r} (a bool)")
    if isinstance(text, (int, float)):
        value = finite_float(text)
        if value is None and isinstance(text, int):
            raise UnitError(f"an integer of {len(str(abs(text)))} digits is too large for a number "
                            "(at most about 1.8e308)")
        if value is None:
            raise UnitError(f"expected a finite number but got {short(text)}")
        return Quantity(value, None)
    if not isinstance(text, str):
        raise UnitError(f"expected a number but got {text!r} (a {type(text).__name__})")
    m = _QUANTITY.match(text)
    if not m:
        raise UnitError(
            f"expected a number with an optional unit, like '0.01 m/s' or '20 deg', but got {short(text)}")
    value = float(m.group(1))
    if not math.isfinite(value):
        raise UnitError(f"expected a finite number but got {short(text)}")
    unit = m.group(2)
    if unit is None:
        return Quantity(value, None)
    if unit not in UNITS:
        from ..errors import did_you_mean
        raise UnitError(f"unknown unit {unit!r}; " + did_you_mean(unit, UNITS, "units"))
    dim, factor = UNITS[unit]
    return Quantity(value * factor, dim)


__all__ = ["UNITS", "Quantity", "UnitError", "finite_float", "short", "parse_quantity"]
