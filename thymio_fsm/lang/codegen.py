"""Checked expression trees -> Python callables, built as Python AST objects.

The user's text never reaches ``compile``: the tree from expr.py is translated node by
node into ``ast`` objects whose only names are this module's own (the controller ``c``
and the helper functions below) and whose only constants are floats and ints. User
names (params, colours, sensors, snapshots) are resolved to numbers and indices first.
"""
from __future__ import annotations

import ast
import math

from ..lang import functions as F
from . import translate as T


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
# the operators' total forms, and every function of the one table (thymio_fsm/lang/functions.py)
HELPERS = {"_div": _div, "_mod": _mod, "_hypot": math.hypot, "_wrap": F.wrap, **F.SCALAR_HELPERS}


def _follow(name: str) -> None:  # a function added to (or removed from) the table at run time
    HELPERS.pop(F.helper(name), None)
    if name in F.TABLE:
        HELPERS[F.helper(name)] = F.TABLE[name].scalar


F.watch(_follow)


def to_py(node, local: bool = False) -> ast.expr:
    """Translate one checked tree into a Python expression (thymio_fsm/lang/translate.py).

    By default it reads the controller ``c`` (``c.x``, ``c.colour[0]``, ``c.snap[1][2]``); with
    ``local=True`` it reads the locals of the compiled backend's step (``x``, ``g0``, ``snap[1][2]``).
    """
    return (T.StepLocals() if local else T.ControllerAttrs()).visit(node)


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


__all__ = ["HELPERS", "to_py", "source", "function"]
