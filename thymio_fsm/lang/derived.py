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

from . import dims as Dims
from . import expr as E

def _name(dim) -> str:
    return Dims.name(dim)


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


def resolve(b, out: dict, colours: dict) -> dict:
    """Give every derived param of ``out`` its value and dimension, in dependency order.

    ``b`` is the loader's Builder: it holds the formulas' YAML nodes and bounds, the overrides of
    derived params, and takes the problems found (each at the formula's place).
    """
    from .loader import _expr_loc as expr_loc
    from .overrides import OverrideProblem, range_text
    from .overrides import value_of as value_of_override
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
    dims = {**{n: p.dimension for n, p in out.items()}, **{c: Dims.READING for c in colours}}
    placeholders = {**{n: 0.0 for n in out}, **{c: float(v) for c, v in colours.items()}}
    # formulas whose problem is already reported; those derived from them are skipped, not evaluated on NaN
    failed = {n for n, p in out.items() if p.formula and n not in trees}
    for name in names:
        p = out[name]
        if any(dep in failed for dep in formulas[name][1]):
            failed.add(name)
            continue
        try:  # the parser checks dimensions once those of what the formula uses are known
            _, dim = E.parse_typed(p.formula, E.Scope((), (), placeholders, (), dims), E.NUM)
        except E.ExprError as exc:
            b.error(expr_loc(b.formula_nodes[name], exc.offset), f"param {name!r} = {p.formula}: {exc.message}")
            failed.add(name)
            continue
        dims[name] = dim
        for key, q in b.formula_bounds.get(name, {}).items():
            if q.dimension not in (None, dim) and not (dim == Dims.READING and q.dimension is None):
                b.error(p.loc, f"param {name!r} {key} is {_name(q.dimension)}, but its formula gives {_name(dim)}")
        if name in b.overridden_formulas:
            raw = b.overridden_formulas[name]
            try:
                value, text = value_of_override(replace(p, dimension=dim), raw), str(raw)
            except OverrideProblem as exc:
                b.error(p.loc, str(exc))
                failed.add(name)
                continue
        else:
            values = {**{n: q.value for n, q in out.items()}, **{c: float(v) for c, v in colours.items()}}
            value = value_of(p.formula, values, dims)
            text = p.formula
            if not math.isfinite(value):
                b.error(p.loc, f"param {name!r} = {p.formula} = {value} is not a finite number")
                failed.add(name)
                continue
        new = replace(p, value=value, dimension=dim, text=text,
                      formula="" if name in b.overridden_formulas else p.formula)
        if not b.in_range(new, value):
            b.error(p.loc, f"param {name!r} = {p.formula} = {value:g} is outside its range {range_text(p)} (SI units)")
            failed.add(name)  # those derived from it are skipped, not evaluated on its NaN placeholder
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
