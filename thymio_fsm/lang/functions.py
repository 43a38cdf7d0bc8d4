"""The language's built-in functions: THE one table. The parser, both translators (scalar Python and
numpy), the hypothesis strategies and the docs all read it, and a check at import fails loudly
where an entry lacks a form.

A new function is one ``Function`` entry here, with every form it has: its argument types, its
scalar form, its numpy form, its loop form for the numba batch kernel (or why it has none), its
unit rule and an independent reference the property tests hold it to (docs/architecture.md).
A new unit rule is one ``UnitRule`` here: how a call's dimension follows from its arguments', and
which argument dimensions the strategies may draw a call of a given dimension with. From outside
the package, ``add(function)`` and ``add_rule(rule)`` do the same at run time, and every table
derived from this one (the parser's, the translators', the kernel's) follows (``watch``).

Every form is total: an impossible value gives NaN, never an exception in the middle of a
control tick. NaN then fails every comparison, and a NaN drive command is caught by the
controller as a fault.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np

from . import dims as D

NUM, SNAPSHOT, SENSOR, STATE = "number", "snapshot", "sensor", "state"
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
    loop: Callable | str | None = None  # the numba batch kernel's form (scalar floats, compilable by
    #       numba, the scalar form's number to the bit), or a string saying why it has none
    reference: Callable | None = None  # written independently of the forms above (math's, by hand):
    #       the property tests (tests/lang/test_prop_expressions.py) hold every form to it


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


# ---------------------------------------------------------------- loop forms (backends/kernel.py)
# numba compiles these for the batch kernel: each repeats its numpy form's operations, to the bit
def wrap_loop(a):  # wrap_np
    a = float(a)
    r = np.fmod(a + math.pi, _TWO_PI) if a - a == 0.0 else _NAN
    if r <= 0.0:
        r = r + _TWO_PI
    return r - math.pi


def _loop_cos(a):
    return math.cos(a)


def _loop_sin(a):
    return math.sin(a)


def _loop_abs(a):
    return abs(a)


def _loop_clamp(v, lo, hi):  # _clamp: min(max(v, lo), hi), written out (a loop form calls no other)
    m = v if (v >= lo or v != v) else lo
    return m if (m <= hi or m != m) else hi


def _loop_hypot(a, b):
    return math.hypot(a, b)


def _loop_sqrt(a):  # _sqrt_np
    return math.sqrt(a) if a >= 0.0 else _NAN


def _loop_deg(a):
    return a * DEG


def _floor(a):  # np.floor's: NaN and the infinities are themselves (math.floor raises on them)
    return float(math.floor(a)) if math.isfinite(a) else a


def _loop_floor(a):
    return np.floor(a)


def _ref_floor(a):  # by the remainder, not by math.floor
    if not math.isfinite(a):
        return a
    r = math.fmod(a, 1.0)
    return a - r - (1.0 if r < 0 else 0.0)


# numpy's array forms of tan and atan2 (SVML, on AVX-512 CPUs) part from libm's, the only forms
# numba has, in the last bit (measured: 231 of 40,000 tangents, 3,104 of 40,000 atan2s), so a
# machine that calls them keeps the array code
_SVML = "numpy's SVML {} parts from libm's in the last bit"


# ---------------------------------------------------------------- references (tests only)
# written from the definitions, not from the forms above: what the property tests hold them to
def total_reference(f):
    """``f`` made total, as a reference: NaN where math raises (tests/support/references.py uses it too)."""
    def g(*a):
        try:
            return f(*a)
        except (ValueError, ZeroDivisionError):
            return math.nan
    return g


def _ref_nan_or(f):
    return lambda *a: math.nan if any(x != x for x in a) else f(*a)


def _ref_wrap(a):
    if a != a or math.isinf(a):
        return math.nan
    r = math.fmod(a + math.pi, 2 * math.pi)
    return (r + 2 * math.pi if r <= 0 else r) - math.pi


TABLE: dict[str, Function] = {f.name: f for f in (
    Function("cos", (NUM,), _cos, np.cos, "cosine of an angle in radians", "of_angle", (-1.0, 1.0),
             _loop_cos, total_reference(math.cos)),
    Function("sin", (NUM,), _sin, np.sin, "sine of an angle in radians", "of_angle", (-1.0, 1.0),
             _loop_sin, total_reference(math.sin)),
    Function("tan", (NUM,), _tan, np.tan, "tangent of an angle in radians", "of_angle", None,
             _SVML.format("tangent"), total_reference(math.tan)),
    Function("atan2", (NUM, NUM), math.atan2, np.arctan2, "atan2(y, x): the angle of a vector, in (-pi, pi]", "to_angle",
             (-math.pi, math.pi), _SVML.format("atan2"), math.atan2),
    Function("abs", (NUM,), abs, np.abs, "absolute value", "same", None, _loop_abs, abs),
    Function("min", (NUM, NUM), _min, _min_np, "the smaller of two numbers (NaN if either is)", "same", None,
             _min, _ref_nan_or(min)),
    Function("max", (NUM, NUM), _max, _max_np, "the larger of two numbers (NaN if either is)", "same", None,
             _max, _ref_nan_or(max)),
    Function("clamp", (NUM, NUM, NUM), _clamp, _clamp_np, "clamp(v, lo, hi): v limited to [lo, hi]", "same", None,
             _loop_clamp, lambda v, lo, hi: _ref_nan_or(min)(_ref_nan_or(max)(v, lo), hi)),
    Function("hypot", (NUM, NUM), math.hypot, np.hypot, "hypot(a, b): the length of a vector", "same", None,
             _loop_hypot, math.hypot),
    Function("sqrt", (NUM,), _sqrt, _sqrt_np, "square root (NaN below 0)", "sqrt", None,
             _loop_sqrt, lambda a: math.sqrt(a) if a >= 0 else math.nan),
    Function("wrap_angle", (NUM,), wrap, wrap_np, "an angle folded into (-pi, pi]", "angle", (-math.pi, math.pi),
             wrap_loop, _ref_wrap),
    Function("deg", (NUM,), lambda a: a * DEG, lambda a: a * DEG, "degrees to radians: deg(20)", "degrees", None,
             _loop_deg, lambda a: a * (math.pi / 180.0)),
    Function("round_down", (NUM,), _floor, np.floor, "the largest whole number not above a number: round_down(2.7) is 2, "
             "round_down(-0.5) is -1, of a plain number only (a length's floor would depend on its unit)", "plain", None,
             _loop_floor, _ref_floor),
)}
SPECIAL: dict[str, Special] = {f.name: f for f in (
    Special("dist", (SNAPSHOT,), "dist(s): distance from snapshot s's position to the robot's, metres", "length",
            (0.0, math.inf)),
    Special("turned", (SNAPSHOT,), "turned(s): the heading change since snapshot s, in (-pi, pi]", "angle",
            (-math.pi, math.pi)),
    Special("raw", (SENSOR,), "raw(left): a sensor's reading, 0..1023", "reading", (0.0, 1023.0)),
    Special("entries", (STATE,), "entries(s): how many times state s has been entered since the start (the "
            "initial state's first entry counts): a plain number", None, (0.0, math.inf)),
)}


class Misfit(D.DimensionError):
    """A unit rule's refusal of argument ``index``: it wants ``wants`` (the parser says where)."""

    def __init__(self, index: int, wants: str):
        super().__init__(index, wants)
        self.index, self.wants = index, wants


class UnitRule(NamedTuple):
    """How units flow through a function: the parser applies ``result``, the strategies ``draws``."""

    name: str
    doc: str
    result: Callable  # (argument dimensions, "name()") -> the call's dimension; raises Misfit or
    #                   dims.DimensionError
    draws: Callable  # (the call's dimension, arity) -> the argument dimensions it may be drawn with, a list


def _one(dims, where):
    one = dims[0]
    for d in dims[1:]:
        one = D.unify(one, d, where)
    return one


def _of_angle(dims, gives):
    for i, d in enumerate(dims):
        if d not in (None, D.ANGLE):
            raise Misfit(i, "an angle")
    return gives


def _plain(dims, wants, gives, counts=False):
    for i, d in enumerate(dims):
        if d is not None and not (counts and d in D.COUNTS):
            raise Misfit(i, wants)
    return gives


RULES: dict[str, UnitRule] = {r.name: r for r in (
    UnitRule("same", "its arguments share one dimension, and so does the result",
             _one, lambda d, n: [(d,) * n]),
    UnitRule("of_angle", "takes an angle (or a plain number, in radians), gives a plain number",
             lambda dims, where: _of_angle(dims, None), lambda d, n: [(D.ANGLE,) * n, (None,) * n] if d is None else []),
    UnitRule("to_angle", "its arguments share one dimension; gives an angle",
             lambda dims, where: (_one(dims, where), D.ANGLE)[1], lambda d, n: [(D.LENGTH,) * n] if d == D.ANGLE else []),
    UnitRule("angle", "takes an angle (or a plain number, in radians), gives an angle",
             lambda dims, where: _of_angle(dims, D.ANGLE), lambda d, n: [(D.ANGLE,) * n] if d == D.ANGLE else []),
    UnitRule("degrees", "takes a plain number of degrees, gives an angle",
             lambda dims, where: _plain(dims, "a plain number of degrees", D.ANGLE),
             lambda d, n: [(None,) * n] if d == D.ANGLE else []),
    UnitRule("sqrt", "halves every power of its argument's dimension (sqrt of a length times a length is a length)",
             lambda dims, where: D.root(dims[0]), lambda d, n: [(None,)] if d is None and n == 1 else []),
    UnitRule("plain", "takes plain numbers, gives a plain number",
             lambda dims, where: _plain(dims, "plain numbers", None, counts=True),
             lambda d, n: [(None,) * n] if d is None else []),
)}
DIM_RULES = {name: r.doc for name, r in RULES.items()}  # name -> what it does (docs/language.md)


def helper(name: str) -> str:
    """The name a translated expression calls a table function by."""
    return f"_f_{name}"


SCALAR_HELPERS = {helper(f.name): f.scalar for f in TABLE.values()}
VECTOR_HELPERS = {helper(f.name): f.vector for f in TABLE.values()}


_PROBES = ((0.3, -1.2, 2.0), (-2.5, 0.7, 0.1))
BUILT_IN = frozenset(TABLE)
_WATCHERS: list[Callable[[str], None]] = []


def _check(f: Function) -> None:
    """Every form of ``f`` is there and agrees with the scalar form: a RuntimeError otherwise (at
    import for the built-ins, at ``add`` for a plugin's)."""
    def fail(why):
        raise RuntimeError(f"thymio_fsm.lang.functions: {f.name!r} {why}")
    if not (isinstance(f.name, str) and f.name.isidentifier() and f.name.islower()):
        fail("is not a lower-case identifier")
    if f.name in SPECIAL:
        fail("is a special function's name already")
    if not (callable(f.scalar) and callable(f.vector)) or not f.args or not all(a == NUM for a in f.args) \
            or not f.doc or f.dims not in RULES:
        fail(f"needs a scalar form, a numpy form, number arguments, a doc line and a unit rule (one of "
             f"{', '.join(RULES)})")
    if not (callable(f.loop) or (isinstance(f.loop, str) and f.loop)):
        fail("needs a loop form for the batch kernel, or a string saying why it has none")
    if not callable(f.reference):
        fail("needs a reference form, written independently, for the property tests")
    for probe in _PROBES:
        args = probe[:len(f.args)]
        got = np.asarray(f.vector(*(np.array([a, a]) for a in args)), dtype=float)
        want = float(f.scalar(*args))
        if got.shape != (2,) or not np.allclose(got, want, rtol=0, atol=1e-12, equal_nan=True):
            fail(f"has a numpy form giving {got} where the scalar form gives {want}")
        if callable(f.loop):
            lg = f.loop(*args)
            if not (lg == want or (lg != lg and want != want)):
                fail(f"has a loop form giving {lg} where the scalar form gives {want} (it must match to the bit)")


def watch(callback: Callable[[str], None]) -> None:
    """Call ``callback(name)`` whenever a function is added or removed: the tables derived from
    this one (the parser's names, the translators' helpers, the kernel's forms) keep up with it."""
    _WATCHERS.append(callback)


def add(f: Function) -> None:
    """Add a function to the language, from outside the package: checked as the built-ins are."""
    from ..errors import UsageError
    if f.name in TABLE:
        raise UsageError(f"function {f.name!r} exists already; remove({f.name!r}) it first, or pick another name")
    _check(f)
    TABLE[f.name] = f
    SCALAR_HELPERS[helper(f.name)], VECTOR_HELPERS[helper(f.name)] = f.scalar, f.vector
    for callback in _WATCHERS:
        callback(f.name)


def remove(name: str) -> None:
    """Take an added function out of the language again (a built-in stays)."""
    from ..errors import UsageError
    if name in BUILT_IN or name not in TABLE:
        raise UsageError(f"{name!r} is {'a built-in function' if name in BUILT_IN else 'no added function'}; only "
                         "a function add() added can be removed")
    del TABLE[name], SCALAR_HELPERS[helper(name)], VECTOR_HELPERS[helper(name)]
    for callback in _WATCHERS:
        callback(name)


def add_rule(rule: UnitRule) -> None:
    """Add a unit rule (before the functions that use it)."""
    from ..errors import UsageError
    if rule.name in RULES:
        raise UsageError(f"unit rule {rule.name!r} exists already")
    if not (isinstance(rule.name, str) and rule.name.isidentifier() and rule.doc and callable(rule.result)
            and callable(rule.draws)):
        raise UsageError("a unit rule needs a name, a doc line, result(dims, where) and draws(dim, arity)")
    RULES[rule.name] = rule
    DIM_RULES[rule.name] = rule.doc


def remove_rule(name: str) -> None:
    """Take an added unit rule out again, once no function uses it."""
    from ..errors import UsageError
    used = [f.name for f in TABLE.values() if f.dims == name]
    if name in _BUILT_IN_RULES or name not in RULES or used:
        raise UsageError(f"unit rule {name!r} cannot be removed" + (f": {', '.join(used)} use it" if used else ""))
    del RULES[name], DIM_RULES[name]


_BUILT_IN_RULES = frozenset(RULES)
for _f in TABLE.values():
    _check(_f)


__all__ = ["DEG", "Function", "Special", "UnitRule", "Misfit", "wrap", "wrap_np", "wrap_loop", "TABLE", "SPECIAL", "RULES",
           "DIM_RULES", "BUILT_IN", "helper", "SCALAR_HELPERS", "VECTOR_HELPERS", "total_reference", "watch", "add", "remove", "add_rule",
           "remove_rule"]
