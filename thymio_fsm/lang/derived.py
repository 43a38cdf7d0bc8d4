"""Derived params: a param whose value is an expression of other params and of colours.

``edge_reading: (red + blue) / 2`` or ``advance: lane_width / 2 + sensor_lead``. The formulas are
parsed by the one expression parser, ordered by what they use (a cycle is an error naming it),
checked for dimension (a length plus a speed is an error), and evaluated once at load time
through the one expression compiler, after overrides, so ``--set lane_width=0.2m`` moves every
param derived from it.
"""
from __future__ import annotations

import math
import re
from dataclasses import replace

from . import expr as E
from . import functions as F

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
        rule = F.TABLE[node.func].dims
        if rule == "same":
            if len(set(args)) > 1:
                raise DimensionError(f"{node.func}() needs arguments of one dimension, got "
                                     + ", ".join(_name(a) for a in args))
            return args[0]
        if rule == "of_angle":
            if args[0] not in (None, ANGLE):
                raise DimensionError(f"{node.func}() takes an angle, got {_name(args[0])}")
            return None
        return ANGLE if rule == "to_angle" else None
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
    from ..backends.codegen import function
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


def resolve(b, out: dict, colours: dict) -> dict:
    """Give every derived param of ``out`` its value and dimension, in dependency order.

    ``b`` is the loader's Builder: it holds the formulas' YAML nodes and bounds, the overrides of
    derived params, and takes the problems found (each at the formula's place).
    """
    from .loader import range_text
    trees, deps = {}, {}
    for name, p in out.items():
        if not p.formula:
            continue
        tree = _tree(b, name, p, out, colours)
        if tree is not None:
            trees[name] = tree
            deps[name] = dependencies(tree)
            b.used_params.update(deps[name])
    formulas = {n: (trees[n], deps[n]) for n in trees}
    names, cycle = order(formulas, set(out))
    if cycle:
        b.error(out[cycle[0]].loc, "params derive from each other in a cycle: " + " -> ".join(cycle)
                + "; give one of them a value")
        return out
    dims = {**{n: p.dimension for n, p in out.items()}, **{c: READING for c in colours}}
    # formulas whose problem is already reported; those derived from them are skipped, not evaluated on NaN
    failed = {n for n, p in out.items() if p.formula and n not in trees}
    for name in names:
        p = out[name]
        if any(dep in failed for dep in formulas[name][1]):
            failed.add(name)
            continue
        try:
            dim = dimension(trees[name], dims)
        except DimensionError as exc:
            b.error(p.loc, f"param {name!r} = {p.formula}: {exc}")
            failed.add(name)
            continue
        dims[name] = dim
        for key, q in b.formula_bounds.get(name, {}).items():
            if q.dimension not in (None, dim) and not (dim == READING and q.dimension is None):
                b.error(p.loc, f"param {name!r} {key} is {q.dimension}, but its formula gives {_name(dim)}")
        if name in b.overridden_formulas:
            raw, q = b.overridden_formulas[name]
            if q.dimension is not None and q.dimension != dim:
                b.error(p.loc, f"override {name}={raw!r}: {name!r} is {_name(dim)}, not {q.dimension}")
                failed.add(name)
                continue
            value, text = q.value, str(raw)
        else:
            values = {**{n: q.value for n, q in out.items()}, **{c: float(v) for c, v in colours.items()}}
            value = evaluate(E.parse(p.formula, E.Scope((), (), values, ()), E.NUM))
            text = p.formula
            if not math.isfinite(value):
                b.error(p.loc, f"param {name!r} = {p.formula} = {value} is not a finite number")
                failed.add(name)
                continue
        new = replace(p, value=value, dimension=dim, text=text,
                      formula="" if name in b.overridden_formulas else p.formula)
        if not b.in_range(new, value):
            b.error(p.loc, f"param {name!r} = {p.formula} = {value:g} is outside its range {range_text(p)} (SI units)")
            continue
        out[name] = new
    return out


def _tree(b, name, p, out, colours):
    """The checked tree of one formula, or None with the problem reported."""
    from ..errors import did_you_mean
    from .loader import _expr_loc as expr_loc
    from .units import UNITS
    node = b.formula_nodes[name]
    placeholders = {**{n: 0.0 for n in out}, **{c: float(v) for c, v in colours.items()}}
    try:
        tree = E.parse(p.formula, E.Scope((), (), placeholders, ()), E.NUM)
    except E.ExprError as exc:
        word = re.match(r"[A-Za-z/]+", p.formula[exc.offset:])
        hint = ("; a formula's numbers have no units: give the quantity a param of its own "
                f"('margin: 2 {word.group()}') and use that" if word and word.group() in UNITS else
                "; a derived param uses numbers, other params and colours")
        if exc.message.startswith("unknown name"):
            bad = re.match(r"[A-Za-z_][A-Za-z0-9_]*", p.formula[exc.offset:])
            word = bad.group() if bad else p.formula
            known = [n for n in (*out, *colours) if n != name]
            b.error(expr_loc(node, exc.offset),
                    f"param {name!r}: expected a number with an optional unit, like '0.01 m/s', or a formula "
                    f"of other params and colours, but {word!r} is neither; "
                    + did_you_mean(word, known, "params and colours"))
            return None
        b.error(expr_loc(node, exc.offset), f"param {name!r}: {exc.message}{hint}")
        return None
    bad = not_constant(tree)
    if bad is not None:
        what = E.to_text(bad)
        b.error(node.loc, f"param {name!r} = {p.formula}: {what!r} changes while the robot runs, but a param "
                          "is fixed when the machine loads; use the expression in a guard or a drive instead")
        return None
    if name in dependencies(tree):
        b.error(node.loc, f"param {name!r} is derived from itself")
        return None
    return tree
