"""A machine file's derived params given their values while loading: each formula parsed and
checked where it is written, evaluated in dependency order, held to its range and its overrides.

The loader's side of derived params (it takes the loader's Builder); the formulas' evaluation
itself is lang/derived.py's, which lang/overrides.py also uses for a batch's per-robot values.
"""
from __future__ import annotations

import math
import re
from dataclasses import replace

from ..errors import did_you_mean
from . import dims as Dims
from . import expr as E
from .derived import _name, dependencies, not_constant, order, value_of
from .overrides import OverrideProblem, range_text
from .overrides import value_of as value_of_override
from .units import UNITS
from .yamlio import expr_loc


def resolve(b, out: dict, colours: dict) -> dict:
    """Give every derived param of ``out`` its value and dimension, in dependency order.

    ``b`` is the loader's Builder: it holds the formulas' YAML nodes and bounds, the overrides of
    derived params, and takes the problems found (each at the formula's place).
    """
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


__all__ = ["resolve"]
