"""Expressions: the compiled code agrees with an evaluator written here; escapes are always rejected."""
from __future__ import annotations

import math

import pytest
from hypothesis import example, given, strategies as st

from thymio_fsm.lang import codegen
from thymio_fsm.lang import expr as E
from tests.support.references import ref_div, ref_func, ref_wrap, safe
from thymio_fsm.testing import condition_trees, number_trees, render
from tests.support.budget import budget

SCOPE = E.Scope(("left", "right"), ("blue", "red", "green", "floor"), {"p0": 0.1, "p1": -2.5, "p2": 7.0},
                ("s0", "s1"))
COLOURS = {"blue": 0, "red": 1, "green": 2, "floor": 3}


class Ctx:
    """What the controller offers compiled expressions: plain attributes."""


contexts = st.builds(
    lambda x, y, yaw, t, dt, tis, kis, raw, colour, snaps: (x, y, yaw, t, dt, tis, kis, raw, colour, snaps),
    *(st.floats(-10, 10) for _ in range(3)), st.floats(0, 1e3), st.floats(0, 1), st.floats(0, 100),
    st.integers(0, 1000), st.lists(st.integers(0, 1023), min_size=2, max_size=2),
    st.lists(st.integers(-1, 3), min_size=2, max_size=2),
    st.lists(st.lists(st.floats(-10, 10), min_size=4, max_size=4), min_size=2, max_size=2))


def make_ctx(v):
    c = Ctx()
    (c.x, c.y, c.yaw, c.t, c.dt, c.time_in_state, c.ticks_in_state, c.raw, c.colour, c.snap) = v
    return c


def ev(tree, c):
    k = tree[0]
    if k == "num":
        return float(tree[1])
    if k == "bool":
        return tree[1]
    if k == "var":
        return getattr(c, tree[1])
    if k == "param":
        return SCOPE.params[tree[1]]
    if k == "raw":
        return c.raw[SCOPE.sensors.index(tree[1])]
    if k == "field":
        return c.snap[SCOPE.snapshots.index(tree[1])][E.SNAPSHOT_FIELDS.index(tree[2])]
    if k == "snapfn":
        s = c.snap[SCOPE.snapshots.index(tree[2])]
        return math.hypot(c.x - s[0], c.y - s[1]) if tree[1] == "dist" else ref_wrap(c.yaw - s[2])
    if k == "bin":
        a, b = ev(tree[2], c), ev(tree[3], c)
        op = tree[1]
        if op == "/":
            return ref_div(a, b)
        if op == "%":
            return safe(math.fmod)(a, b)
        return {"+": a + b, "-": a - b, "*": a * b}[op]
    if k == "neg":
        return -ev(tree[1], c)
    if k == "choose":
        return ev(tree[2], c) if ev(tree[1], c) else ev(tree[3], c)
    if k == "call":
        return ref_func(tree[1])(ev(tree[2], c))
    if k == "call2":
        return ref_func(tree[1])(ev(tree[2], c), ev(tree[3], c))
    if k == "call3":
        return ref_func(tree[1])(*(ev(t, c) for t in tree[2:]))
    if k == "cmp":
        a, b = ev(tree[2], c), ev(tree[3], c)
        return {"==": a == b, "!=": a != b, "<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}[tree[1]]
    if k == "colour":
        got = c.colour[SCOPE.sensors.index(tree[2])] == COLOURS[tree[3]]
        return got if tree[1] == "==" else not got
    if k == "and":
        return ev(tree[1], c) and ev(tree[2], c)
    if k == "or":
        return ev(tree[1], c) or ev(tree[2], c)
    if k == "not":
        return not ev(tree[1], c)
    raise ValueError(k)


def same(a, b):
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    if a != a and b != b:
        return True
    if math.isinf(a) or math.isinf(b):
        return a == b
    return a == pytest.approx(b, rel=1e-9, abs=1e-12)


@budget(ci=300, dev=2000)
@given(st.one_of(number_trees(SCOPE), condition_trees(SCOPE)), contexts)
@example(("bin", "/", ("num", 1.0), ("num", 0.0)), (0,) * 7 + ([0, 0], [0, 0], [[0.0] * 4] * 2))
@example(("call", "sqrt", ("neg", ("num", 4.0))), (0,) * 7 + ([0, 0], [0, 0], [[0.0] * 4] * 2))
@example(("bin", "%", ("num", 1.0), ("num", 0.0)), (0,) * 7 + ([0, 0], [0, 0], [[0.0] * 4] * 2))
def test_compiled_expression_equals_the_reference(tree, values):
    text = render(tree)
    parsed = E.parse(text, SCOPE)
    c = make_ctx(values)
    assert same(codegen.function(parsed)(c), ev(tree, c)), text


@budget(ci=200, dev=1000)
@given(st.one_of(number_trees(SCOPE), condition_trees(SCOPE)))
def test_canonical_text_parses_back_to_the_same_tree(tree):
    parsed = E.parse(render(tree), SCOPE)
    assert E.parse(E.to_text(parsed), SCOPE) == parsed


FORBIDDEN = ["__import__('os')", "().__class__", "lambda: 1", "[x for x in y]", "x.real", "open(s0)",
             "9**9**9", '"red"', "{}", "s0[0]", "eval(1)", "getattr(x, 1)", "exec", "left.__class__",
             "(lambda x: x)(1)", "globals()", "__builtins__", "x if x else y", "a := 1", "s0.x.real",
             "cos(x).imag", "sys.exit()", "1; 2", "x @ y", "~x", "x | y", "x & y", "x ^ y", "x << 1"]


@pytest.mark.fuzz  # 20 to 30 s of expressions: -m fuzz, which CI runs
@budget(ci=300, dev=2000)
@given(condition_trees(SCOPE), st.sampled_from(FORBIDDEN), st.data())
@example(("bool", True), "exec", None)
def test_a_forbidden_construct_anywhere_is_rejected(tree, bad, data):
    text = render(tree)
    if data is None:
        spliced = f"{bad} and {text}"
    else:
        how = data.draw(st.sampled_from(("operand", "prefix", "insert")))
        if how == "operand":
            spliced = f"({text}) and ({bad} > 0)"
        elif how == "prefix":
            spliced = f"{bad} or {text}"
        else:
            pos = data.draw(st.integers(0, len(text)))
            spliced = text[:pos] + " " + bad + " " + text[pos:]
    with pytest.raises(E.ExprError):
        E.parse(spliced, SCOPE)
