"""Derived params: a param whose value is an expression of other params and of colours.

``edge_reading: (red + blue) / 2`` or ``advance: lane_width / 2 + sensor_lead``. The formulas are
parsed by the one expression parser, ordered by what they use (a cycle is an error naming it),
checked for dimension (a length plus a speed is an error), and evaluated once at load time
through the one expression compiler, after overrides, so ``--set lane_width=0.2m`` moves every
param derived from it.
"""
from __future__ import annotations

import math

from . import expr as E

LENGTH, SPEED, ANGLE, ANGULAR, TIME, TICKS, READING = (
    "length", "speed", "angle", "angular_speed", "time", "ticks", "reading")

# (left, op, right) -> result; None is a plain number
_PRODUCTS = {
    (SPEED, "*", TIME): LENGTH, (TIME, "*", SPEED): LENGTH,
    (ANGULAR, "*", TIME): ANGLE, (TIME, "*", ANGULAR): ANGLE,
    (LENGTH, "/", TIME): SPEED, (ANGLE, "/", TIME): ANGULAR,
    (LENGTH, "/", SPEED): TIME, (ANGLE, "/", ANGULAR): TIME,
}
_SAME = ("min", "max", "clamp", "abs")


class DimensionError(Exception):
    pass


def _name(dim) -> str:
    return {None: "a plain number", READING: "a reading"}.get(dim, f"a {str(dim).replace('_', ' ')}")


def dimension(node, dims: dict):
    """The dimension of a constant tree, given each param's (``dims``); raise DimensionError."""
    if isinstance(node, E.Num):
        return None
    if isinstance(node, E.Param):
        return dims.get(node.name)
    if isinstance(node, E.Neg):
        return dimension(node.operand, dims)
    if isinstance(node, E.Arith):
        a, b = dimension(node.left, dims), dimension(node.right, dims)
        if node.op in "+-%":
            # readings are counts: a plain number can move one ('blue + 50')
            if a == b or (READING in (a, b) and None in (a, b)):
                return a if a is not None else b
            raise DimensionError(f"cannot {'add' if node.op == '+' else 'subtract' if node.op == '-' else 'take'} "
                                 f"{_name(b)} {'to' if node.op == '+' else 'from'} {_name(a)}"
                                 if node.op != "%" else f"'%' needs the same dimension on both sides, "
                                 f"got {_name(a)} and {_name(b)}")
        if b is None or (b == READING and node.op in "*/" and a != READING):
            return a  # a reading is a count: a gain per count keeps its dimension
        if (a is None or a == READING) and node.op == "*":
            return b
        if a == b and node.op == "/":
            return None
        key = (a, node.op, b)
        if key in _PRODUCTS:
            return _PRODUCTS[key]
        raise DimensionError(f"{_name(a)} {node.op} {_name(b)} has no dimension the language knows "
                             "(length, speed, angle, angular speed, time, reading)")
    if isinstance(node, E.Call):
        args = [dimension(a, dims) for a in node.args]
        if node.func in _SAME:
            if len(set(args)) > 1:
                raise DimensionError(f"{node.func}() needs arguments of one dimension, got "
                                     + ", ".join(_name(a) for a in args))
            return args[0]
        if node.func in ("cos", "sin", "wrap_angle", "deg"):
            if args[0] not in (None, ANGLE):
                raise DimensionError(f"{node.func}() takes an angle, got {_name(args[0])}")
            return ANGLE if node.func == "wrap_angle" else None
        if node.func == "atan2":
            return ANGLE
        if node.func == "hypot":
            if args[0] != args[1]:
                raise DimensionError(f"hypot() needs two of one dimension, got {_name(args[0])} and {_name(args[1])}")
            return args[0]
        if node.func == "sqrt":
            return None
    raise DimensionError("a param's formula may use only numbers, params, colours, arithmetic and functions")


def dependencies(tree) -> list[str]:
    return [n.name for n in E.walk(tree) if isinstance(n, E.Param)]


def not_constant(tree):
    """The first node of a formula that changes while the robot runs, or None."""
    for n in E.walk(tree):
        if isinstance(n, (E.Var, E.SensorColour, E.SensorRaw, E.Field, E.SnapshotFn, E.ColourConst)):
            return n
    return None


def evaluate(tree) -> float:
    from .codegen import function
    return float(function(tree, "param")(None))


def order(formulas: dict, known: set):
    """Formula names in an order where each comes after what it uses; (order, cycle or None)."""
    out, state = [], {}

    def visit(name, path):
        if state.get(name) == "done":
            return None
        if state.get(name) == "visiting":
            return path[path.index(name):] + [name]
        state[name] = "visiting"
        for dep in formulas[name][1]:
            if dep in formulas:
                cycle = visit(dep, path + [name])
                if cycle:
                    return cycle
        state[name] = "done"
        out.append(name)
        return None

    for name in formulas:
        cycle = visit(name, [])
        if cycle:
            return out, cycle
    return out, None


def finite(value: float) -> bool:
    return math.isfinite(value)
