"""Checked expression trees -> Python callables, built as Python AST objects.

The user's text never reaches ``compile``: the tree from expr.py is translated node by
node into ``ast`` objects whose only names are this module's own (the controller ``c``
and the helper functions below) and whose only constants are floats and ints. User
names (params, colours, sensors, snapshots) are resolved to numbers and indices first.
"""
from __future__ import annotations

import ast
import math

from . import expr as E
from . import functions as F

def _div(a, b):
    try:
        return a / b
    except ZeroDivisionError:
        if a != a or a == 0:
            return _NAN
        return math.copysign(math.inf, a) * math.copysign(1.0, b)


def _mod(a, b):
    try:
        return math.fmod(a, b)
    except (ZeroDivisionError, ValueError):
        return _NAN


_NAN = float("nan")
# the operators' total forms, and every function of the one table (thymio_fsm/functions.py)
HELPERS = {"_div": _div, "_mod": _mod, "_hypot": math.hypot, "_wrap": F.wrap, **F.SCALAR_HELPERS}
_CMP = {"==": ast.Eq, "!=": ast.NotEq, "<": ast.Lt, "<=": ast.LtE, ">": ast.Gt, ">=": ast.GtE}
_ARITH = {"+": ast.Add, "-": ast.Sub, "*": ast.Mult}
# controller attribute for each variable (see Controller: these are plain attributes)
VAR_ATTR = {"x": "x", "y": "y", "yaw": "yaw", "t": "t", "dt": "dt",
            "time_in_state": "time_in_state", "ticks_in_state": "ticks_in_state"}
_FIELD_INDEX = {"x": 0, "y": 1, "yaw": 2, "t": 3}


def _name(n):
    return ast.Name(id=n, ctx=ast.Load())


def _attr(obj, attr):
    return ast.Attribute(value=obj, attr=attr, ctx=ast.Load())


def _sub(obj, index: int):
    return ast.Subscript(value=obj, slice=ast.Constant(index), ctx=ast.Load())


def _call(fn, *args):
    return ast.Call(func=_name(fn), args=list(args), keywords=[])


def _const(v):
    if isinstance(v, float) and not math.isfinite(v):  # pragma: no cover - params are finite
        raise ValueError("non-finite constant")
    return ast.Constant(v) if v >= 0 else ast.UnaryOp(op=ast.USub(), operand=ast.Constant(-v))


LOCAL_VAR = {"x": "x", "y": "y", "yaw": "yaw", "t": "t", "dt": "dt", "time_in_state": "tis",
             "ticks_in_state": "kis"}


def to_py(node, local: bool = False) -> ast.expr:
    """Translate one checked tree into a Python expression.

    By default it reads the controller ``c`` (``c.x``, ``c.colour[0]``, ``c.snap[1][2]``); with
    ``local=True`` it reads the locals of the compiled backend's step (``x``, ``g0``, ``snap[1][2]``).
    """
    c = _name("c")
    if local:
        return _LocalTranslator().visit(node)
    if isinstance(node, _Leaf):
        return node.expr
    if isinstance(node, E.Num):
        return _const(node.value)
    if isinstance(node, E.Bool):
        return ast.Constant(bool(node.value))
    if isinstance(node, E.Param):
        return _const(node.value)
    if isinstance(node, E.Var):
        return _attr(c, VAR_ATTR[node.name])
    if isinstance(node, E.SensorColour):
        return _sub(_attr(c, "colour"), node.index)
    if isinstance(node, E.ColourConst):
        return ast.Constant(node.index)
    if isinstance(node, E.SensorRaw):
        return _sub(_attr(c, "raw"), node.index)
    if isinstance(node, E.Field):
        return _sub(_sub(_attr(c, "snap"), node.index), _FIELD_INDEX[node.field])
    if isinstance(node, E.SnapshotFn):
        snap = _sub(_attr(c, "snap"), node.index)
        if node.func == "dist":
            return _call("_hypot", ast.BinOp(_attr(c, "x"), ast.Sub(), _sub(snap, 0)),
                         ast.BinOp(_attr(c, "y"), ast.Sub(), _sub(snap, 1)))
        return _call("_wrap", ast.BinOp(_attr(c, "yaw"), ast.Sub(), _sub(snap, 2)))
    if isinstance(node, E.Call):
        return _call(F.helper(node.func), *(to_py(a) for a in node.args))
    if isinstance(node, E.Neg):
        return ast.UnaryOp(op=ast.USub(), operand=to_py(node.operand))
    if isinstance(node, E.Arith):
        left, right = to_py(node.left), to_py(node.right)
        if node.op == "/":
            return _call("_div", left, right)
        if node.op == "%":
            return _call("_mod", left, right)
        return ast.BinOp(left, _ARITH[node.op](), right)
    if isinstance(node, E.Compare):
        return ast.Compare(left=to_py(node.operands[0]), ops=[_CMP[o]() for o in node.ops],
                           comparators=[to_py(o) for o in node.operands[1:]])
    if isinstance(node, E.Not):
        return ast.UnaryOp(op=ast.Not(), operand=to_py(node.operand))
    if isinstance(node, E.BoolOp):
        return ast.BoolOp(op=ast.And() if node.op == "and" else ast.Or(),
                          values=[to_py(o) for o in node.operands])
    raise TypeError(f"no translation for {type(node).__name__}")  # pragma: no cover


class _LocalTranslator:
    """to_py with locals: the leaves differ, the operators are translated by to_py itself."""

    def visit(self, node):
        if isinstance(node, E.Var):
            return _name(LOCAL_VAR[node.name])
        if isinstance(node, E.SensorColour):
            return _name(f"g{node.index}")
        if isinstance(node, E.SensorRaw):
            return _name(f"r{node.index}")
        if isinstance(node, E.Field):
            return _sub(_sub(_name("snap"), node.index), _FIELD_INDEX[node.field])
        if isinstance(node, E.SnapshotFn):
            snap = _sub(_name("snap"), node.index)
            if node.func == "dist":
                return _call("_hypot", ast.BinOp(_name("x"), ast.Sub(), _sub(snap, 0)),
                             ast.BinOp(_name("y"), ast.Sub(), _sub(snap, 1)))
            return _call("_wrap", ast.BinOp(_name("yaw"), ast.Sub(), _sub(snap, 2)))
        if isinstance(node, (E.Num, E.Bool, E.Param, E.ColourConst)):
            return to_py(node)
        # an operator: rebuild it with translated children
        if isinstance(node, E.Call):
            return to_py(E.Call(node.func, tuple(_Leaf(self.visit(a)) for a in node.args)))
        if isinstance(node, E.Neg):
            return ast.UnaryOp(op=ast.USub(), operand=self.visit(node.operand))
        if isinstance(node, E.Arith):
            return to_py(E.Arith(node.op, _Leaf(self.visit(node.left)), _Leaf(self.visit(node.right))))
        if isinstance(node, E.Compare):
            return ast.Compare(left=self.visit(node.operands[0]), ops=[_CMP[o]() for o in node.ops],
                               comparators=[self.visit(o) for o in node.operands[1:]])
        if isinstance(node, E.Not):
            return ast.UnaryOp(op=ast.Not(), operand=self.visit(node.operand))
        if isinstance(node, E.BoolOp):
            return ast.BoolOp(op=ast.And() if node.op == "and" else ast.Or(),
                              values=[self.visit(o) for o in node.operands])
        raise TypeError(f"no translation for {type(node).__name__}")  # pragma: no cover


class _Leaf:
    """An already-translated Python expression standing in a tree."""

    def __init__(self, expr):
        self.expr = expr


def transition_plan(spec):
    """What a generated backend needs to lay out a machine's transitions, in firing order.

    Returns (labels, slots_of, plan): every transition's label by number; the debounce slots each
    state index owns (reset on entering it); and per state, (name, [(transition, slot or None,
    label number), ...]). Slots and numbers are the same in every backend that uses this.
    """
    index = {n: i for i, n in enumerate(spec.states)}
    labels, slots_of, plan, n_slots = [], {}, [], 0
    for name in spec.states:
        rows = []
        for tr in spec.transitions_from(name):
            slot = None
            if tr.debounce is not None:
                slot = n_slots
                n_slots += 1
                slots_of.setdefault(index[name], []).append(slot)
            labels.append(tr.label)
            rows.append((tr, slot, len(labels) - 1))
        plan.append((name, rows))
    return labels, slots_of, plan


def source(node) -> str:
    """The Python text of a tree, for ``thymio-fsm show --source`` and for reading."""
    return ast.unparse(ast.fix_missing_locations(to_py(node)))


def function(node, name: str = "expr"):
    """A callable ``f(c) -> value`` for one checked tree."""
    body = ast.Expression(body=ast.Lambda(
        args=ast.arguments(posonlyargs=[], args=[ast.arg(arg="c")], kwonlyargs=[], kw_defaults=[],
                           defaults=[]),
        body=to_py(node)))
    code = compile(ast.fix_missing_locations(body), f"<thymio_fsm {name}>", "eval")
    namespace = {"__builtins__": {}, **HELPERS}
    return eval(code, namespace)  # noqa: S307 - a tree we built ourselves, with an empty builtins
