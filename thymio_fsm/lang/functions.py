"""The language's built-in functions: THE one table. The parser, both translators (scalar Python and
numpy), the hypothesis strategies and the docs all read it, and a check at import fails loudly
where an entry lacks a form.

A new function is one ``Function`` entry here: its argument types, its scalar form and its numpy
form (docs/architecture.md). Every form is total: an impossible value gives NaN, never an
exception in the middle of a control tick. NaN then fails every comparison, and a NaN drive
command is caught by the controller as a fault.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np

NUM, SNAPSHOT, SENSOR = "number", "snapshot", "sensor"
_NAN = float("nan")
_TWO_PI = 2.0 * math.pi
DEG = math.pi / 180.0


class Function(NamedTuple):
    name: str
    args: tuple  # argument types: NUM for numbers
    scalar: Callable  # one robot: floats in, a float out
    vector: Callable  # many robots: numpy arrays (or floats) in, an array out
    doc: str
    dims: str  # how units flow through it (DIM_RULES; checked by the parser, thymio_fsm/lang/dims.py)
    bounds: tuple | None = None  # (low, high) of every result, where the function has one: a comparison
    #                              with a constant outside it can never change (the parser says so)


class Special(NamedTuple):
    """A function of a name rather than of numbers (a snapshot, a sensor): each translator emits it."""

    name: str
    args: tuple
    doc: str
    dim: str | None  # the dimension of the result
    bounds: tuple | None = None


# ---------------------------------------------------------------- scalar forms
def _cos(a):
    try:
        return math.cos(a)
    except ValueError:
        return _NAN


def _tan(a):
    try:
        return math.tan(a)
    except ValueError:  # tan(inf)
        return math.nan


def _sin(a):
    try:
        return math.sin(a)
    except ValueError:
        return _NAN


def _sqrt(a):
    return math.sqrt(a) if a >= 0 else (_NAN if a == a and a < 0 else a)


def wrap(a):
    """Angle in (-pi, pi]."""
    if a != a or a in (math.inf, -math.inf):
        return _NAN
    r = math.fmod(a + math.pi, _TWO_PI)
    if r <= 0.0:
        r += _TWO_PI
    return r - math.pi


def _min(a, b):
    return a if (a <= b or a != a) else b


def _max(a, b):
    return a if (a >= b or a != a) else b


def _clamp(v, lo, hi):
    return _min(_max(v, lo), hi)


# ---------------------------------------------------------------- numpy forms
def wrap_np(a):
    a = np.asarray(a, dtype=float)
    r = np.fmod(a + math.pi, _TWO_PI)
    r = np.where(r <= 0.0, r + _TWO_PI, r) - math.pi
    return np.where(np.isfinite(a), r, np.nan)


def _sqrt_np(a):
    a = np.asarray(a, dtype=float)
    return np.sqrt(np.where(a < 0, np.nan, a))


# not np.minimum / np.maximum: which of two equal zeros they return depends on the CPU's SIMD
# (AVX-512 gives the second); these are the scalar forms' rule, on every machine
def _min_np(a, b):
    return np.where((a <= b) | (a != a), a, b)


def _max_np(a, b):
    return np.where((a >= b) | (a != a), a, b)


def _clamp_np(v, lo, hi):
    return _min_np(_max_np(v, lo), hi)


TABLE: dict[str, Function] = {f.name: f for f in (
    Function("cos", (NUM,), _cos, np.cos, "cosine of an angle in radians", "of_angle", (-1.0, 1.0)),
    Function("sin", (NUM,), _sin, np.sin, "sine of an angle in radians", "of_angle", (-1.0, 1.0)),
    Function("tan", (NUM,), _tan, np.tan, "tangent of an angle in radians", "of_angle"),
    Function("atan2", (NUM, NUM), math.atan2, np.arctan2, "atan2(y, x): the angle of a vector, in (-pi, pi]", "to_angle",
             (-math.pi, math.pi)),
    Function("abs", (NUM,), abs, np.abs, "absolute value", "same"),
    Function("min", (NUM, NUM), _min, _min_np, "the smaller of two numbers (NaN if either is)", "same"),
    Function("max", (NUM, NUM), _max, _max_np, "the larger of two numbers (NaN if either is)", "same"),
    Function("clamp", (NUM, NUM, NUM), _clamp, _clamp_np, "clamp(v, lo, hi): v limited to [lo, hi]", "same"),
    Function("hypot", (NUM, NUM), math.hypot, np.hypot, "hypot(a, b): the length of a vector", "same"),
    Function("sqrt", (NUM,), _sqrt, _sqrt_np, "square root (NaN below 0)", "sqrt"),
    Function("wrap_angle", (NUM,), wrap, wrap_np, "an angle folded into (-pi, pi]", "angle", (-math.pi, math.pi)),
    Function("deg", (NUM,), lambda a: a * DEG, lambda a: a * DEG, "degrees to radians: deg(20)", "degrees"),
)}
SPECIAL: dict[str, Special] = {f.name: f for f in (
    Special("dist", (SNAPSHOT,), "dist(s): distance from snapshot s's position to the robot's, metres", "length",
            (0.0, math.inf)),
    Special("turned", (SNAPSHOT,), "turned(s): the heading change since snapshot s, in (-pi, pi]", "angle",
            (-math.pi, math.pi)),
    Special("raw", (SENSOR,), "raw(left): a sensor's reading, 0..1023", "reading", (0.0, 1023.0)),
)}


DIM_RULES = {
    "same": "its arguments share one dimension, and so does the result",
    "of_angle": "takes an angle (or a plain number, in radians), gives a plain number",
    "to_angle": "its arguments share one dimension; gives an angle",
    "angle": "takes an angle (or a plain number, in radians), gives an angle",
    "degrees": "takes a plain number of degrees, gives an angle",
    "sqrt": "halves every power of its argument's dimension (sqrt of a length times a length is a length)",
    "plain": "takes plain numbers, gives a plain number",
}


def helper(name: str) -> str:
    """The name a translated expression calls a table function by."""
    return f"_f_{name}"


SCALAR_HELPERS = {helper(f.name): f.scalar for f in TABLE.values()}
VECTOR_HELPERS = {helper(f.name): f.vector for f in TABLE.values()}


def _check_table() -> None:
    """Every function has a scalar and a numpy form that agree on a few values: fail at import otherwise."""
    clash = set(TABLE) & set(SPECIAL)
    if clash:
        raise RuntimeError(f"thymio_fsm.lang.functions: {sorted(clash)} are both functions and specials")
    probe = (0.3, -1.2, 2.0)
    for f in TABLE.values():
        if not (callable(f.scalar) and callable(f.vector)) or not all(a == NUM for a in f.args) or not f.doc \
                or f.dims not in DIM_RULES:
            raise RuntimeError(f"thymio_fsm.lang.functions: {f.name!r} needs a scalar form, a numpy form, number "
                               f"arguments, a doc line and a unit rule (one of {', '.join(DIM_RULES)})")
        args = probe[:len(f.args)]
        got = np.asarray(f.vector(*(np.array([a, a]) for a in args)), dtype=float)
        want = float(f.scalar(*args))
        if got.shape != (2,) or not np.allclose(got, want, rtol=0, atol=1e-12):
            raise RuntimeError(f"thymio_fsm.lang.functions: {f.name!r}: the numpy form gives {got}, the scalar {want}")


_check_table()


__all__ = ["DEG", "Function", "Special", "wrap", "wrap_np", "TABLE", "SPECIAL", "DIM_RULES", "helper",
           "SCALAR_HELPERS", "VECTOR_HELPERS"]
