"""Derived params: a param whose value is an expression of other params and of colours.

``edge_reading: (red + blue) / 2`` or ``advance: lane_width / 2 + sensor_lead``. The formulas are
parsed by the one expression parser, ordered by what they use (a cycle is an error naming it),
checked for dimension (a length plus a speed is an error), and evaluated once at load time
through the one expression compiler, after overrides, so ``--set lane_width=0.2m`` moves every
param derived from it.
"""
from __future__ import annotations

from . import dims as Dims
from . import expr as E

def _name(dim) -> str:
    return Dims.name(dim)


def dependencies(tree) -> list[str]:
    return [n.name for n in E.walk(tree) if isinstance(n, E.Param)]


def not_constant(tree):
    """The first node of a formula that changes while the robot runs, or None."""
    for n in E.walk(tree):
        if isinstance(n, (E.Var, E.Memory, E.SensorColour, E.SensorRaw, E.Field, E.SnapshotFn, E.ColourConst)):
            return n
    return None


def evaluate(tree) -> float:
    from .codegen import function
    return float(function(tree, "param")(None))


def value_of(formula: str, values: dict, dims: dict) -> float:
    """A formula's value given the values of the params and colours it uses: the one evaluation, for
    a file's params and for each robot of a batch whose overrides move them (lang/overrides.py)."""
    return evaluate(E.parse(formula, E.Scope((), (), values, (), dims), E.NUM))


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


__all__ = ["dependencies", "not_constant", "evaluate", "value_of", "order"]
