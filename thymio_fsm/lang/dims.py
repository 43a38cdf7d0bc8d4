"""Dimensions: the units algebra the expression parser checks every expression with.

A dimension is ``None`` (a plain number), a count (``reading``, ``ticks``) or a product of powers
of length, angle and time, named where the language has a unit for it (length m, speed m/s,
angle rad, angular speed rad/s, time s) and written as a product otherwise (``length^2``).

The rules, stated once:
- a plain number is in SI units and fits any dimension: ``dist(s) > 0.2`` is 0.2 m;
- ``+ - %``, comparisons and the ``same`` functions need one dimension on both sides;
- ``* /`` multiply dimensions; a count scales like a plain number (a gain per reading keeps its
  dimension), and a plain number times a reading is still a reading (``blue + 0.5 * (floor - blue)``);
- angles stay angles (radians are not plain numbers here), which is what catches
  ``turned(s) > 20`` meant as degrees, and a length compared with an angle.
"""
from __future__ import annotations

from ..errors import ThymioFSMError

LENGTH, SPEED, ANGLE, ANGULAR, TIME, TICKS, READING = (
    "length", "speed", "angle", "angular_speed", "time", "ticks", "reading")
COUNTS = (READING, TICKS)
_BASE = ("length", "angle", "time")
_VEC = {LENGTH: (1, 0, 0), SPEED: (1, 0, -1), ANGLE: (0, 1, 0), ANGULAR: (0, 1, -1), TIME: (0, 0, 1)}
_NAME = {v: k for k, v in _VEC.items()}
UNIT = {LENGTH: "m", SPEED: "m/s", ANGLE: "rad", ANGULAR: "rad/s", TIME: "s", TICKS: "ticks"}


class DimensionError(ThymioFSMError):
    pass


def _vec(d) -> tuple[int, int, int]:
    if d is None or d in COUNTS:
        return (0, 0, 0)
    if d in _VEC:
        return _VEC[d]
    out = [0, 0, 0]
    for part in d.split("*"):
        base, _, power = part.partition("^")
        out[_BASE.index(base)] += int(power or 1)
    return tuple(out)


def _from_vec(v):
    if v == (0, 0, 0):
        return None
    if v in _NAME:
        return _NAME[v]
    return "*".join(b if p == 1 else f"{b}^{p}" for b, p in zip(_BASE, v) if p)


def name(d, units: bool = True) -> str:
    """'a length (m)', 'a plain number', 'a reading'."""
    if d is None:
        return "a plain number"
    text = d.replace("_", " ")
    article = "an" if text[0] in "aeiou" else "a"
    return f"{article} {text} ({UNIT[d]})" if d in UNIT and units else f"{article} {text}"


def mismatch(op: str, a, b, left: str, right: str) -> str:
    """What is wrong with ``left op right`` of dimensions ``a`` and ``b``, and the way out."""
    what = {"+": f"cannot add {name(b, False)} to {name(a, False)}",
            "-": f"cannot subtract {name(b, False)} from {name(a, False)}",
            "%": f"'%' needs one dimension on both sides, not {name(a, False)} and {name(b, False)}"}.get(
        op, f"cannot compare {name(a, False)} with {name(b, False)} using {op!r}")
    return f"{what}: {left} is {name(a)}, {right} is {name(b)}" + hint(a, b)


def unify(a, b, doing: str):
    """The one dimension of two things that must share it; a plain number fits either.

    Radians are plain in SI (v / r is an angular speed; 2 pi / rate is a time), so two products
    that differ only in their power of angle are the same: what is never the same is a
    different power of length or time (a speed as an angular speed), an angle and a length, or
    a count (a reading) and anything but a plain number.
    """
    if a == b or b is None:
        return a
    if a is None:
        return b
    if a not in COUNTS and b not in COUNTS and a != ANGLE and b != ANGLE:
        va, vb = _vec(a), _vec(b)
        if (va[0], va[2]) == (vb[0], vb[2]):
            return a if a in _VEC else b
    raise DimensionError(f"{doing} needs one dimension on both sides")


def hint(a, b) -> str:
    """The way out of a mismatch of ``a`` and ``b``, where there is a usual one."""
    pair = {a, b}
    if pair == {LENGTH, ANGLE}:
        return ("; lengths compare with lengths (dist(s), x, y, a param in m or cm), angles with angles "
                "(turned(s), yaw, a param in deg or rad)")
    if pair == {SPEED, ANGULAR}:
        return "; v is a speed in m/s and w an angular speed in rad/s: is one of them in the other's place?"
    if READING in pair:
        return "; a reading (raw(sensor), a colour) compares with a reading or a plain number of counts"
    return ""


def root(a):
    """The dimension of sqrt(a): half of every power, which must be even."""
    if a is None or a in COUNTS:
        return None
    v = _vec(a)
    if any(p % 2 for p in v):
        raise DimensionError(f"sqrt() of {name(a)} has no dimension the language knows")
    return _from_vec(tuple(p // 2 for p in v))


def accepts(place, d) -> bool:
    """Whether a drive of dimension ``d`` fits ``place`` (SPEED for v, ANGULAR for w).

    A plain number is in SI units; a reading times a plain gain (a proportional line follower's
    ``gain * (raw(left) - raw(right))``) is taken as the gain's units, which the language cannot name.
    """
    if d is None or d == READING:
        return True
    if d in COUNTS or d == ANGLE:
        return False
    try:
        unify(place, d, "")
    except DimensionError:
        return False
    return True


def multiply(a, b):
    if (a is None or a in COUNTS) and (b is None or b in COUNTS):
        return a if a is not None else b
    return _from_vec(tuple(x + y for x, y in zip(_vec(a), _vec(b))))


def divide(a, b):
    if b is None or b in COUNTS:
        return None if a == b else a
    if a in COUNTS:
        a = None
    return _from_vec(tuple(x - y for x, y in zip(_vec(a), _vec(b))))


__all__ = ["DimensionError", "unify", "hint", "root", "accepts", "multiply", "divide", "name", "LENGTH", "SPEED", "ANGLE",
           "ANGULAR", "TIME", "TICKS", "READING", "COUNTS", "UNIT"]
