"""Expression text -> a checked, typed tree. The only parser of user expressions.

A small hand-written Pratt parser over an allow-listed grammar: numbers, names,
snapshot fields (``lane_end.yaw``), calls of a fixed set of functions, arithmetic,
comparisons and and/or/not. Anything else (strings, subscripts, lambdas, ``**``,
attribute access on anything but a snapshot) is rejected with its column. Nothing
here ever reaches Python's eval: see codegen.py for how a tree becomes a callable.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

from . import functions as _F
from ..errors import did_you_mean

MAX_LENGTH = 2000
MAX_DEPTH = 40

NUM, BOOL, COLOUR = "number", "condition", "colour"
SNAPSHOT, SENSOR = _F.SNAPSHOT, _F.SENSOR

# name -> (argument types, result type), from the one function table (thymio_fsm/lang/functions.py).
# SENSOR arguments take a sensor name, SNAPSHOT a snapshot name.
FUNCTIONS: dict[str, tuple[tuple[str, ...], str]] = {
    **{f.name: (f.args, NUM) for f in _F.TABLE.values()},
    **{f.name: (f.args, NUM) for f in _F.SPECIAL.values()},
}
VARIABLES = ("x", "y", "yaw", "t", "dt", "time_in_state", "ticks_in_state")
SNAPSHOT_FIELDS = ("x", "y", "yaw", "t")
KEYWORDS = ("and", "or", "not", "true", "false")


class ExprError(Exception):
    """A problem at character ``offset`` of the expression text."""

    def __init__(self, offset: int, message: str):
        self.offset = offset
        self.message = message
        super().__init__(message)


# ---------------------------------------------------------------- typed tree
@dataclass(frozen=True)
class Num:
    value: float
    type = NUM


@dataclass(frozen=True)
class Bool:
    value: bool
    type = BOOL


@dataclass(frozen=True)
class Var:  # x, y, yaw, t, dt, time_in_state, ticks_in_state
    name: str
    type = NUM


@dataclass(frozen=True)
class Param:  # substituted by its value at compile time; the name is kept for messages and dumps
    name: str
    value: float
    type = NUM


@dataclass(frozen=True)
class SensorColour:  # a sensor's classified colour this tick
    sensor: str
    index: int
    type = COLOUR


@dataclass(frozen=True)
class ColourConst:
    name: str
    index: int
    type = COLOUR


@dataclass(frozen=True)
class Field:  # lane_end.yaw
    snapshot: str
    index: int
    field: str
    type = NUM


@dataclass(frozen=True)
class Call:
    func: str
    args: tuple
    type = NUM


@dataclass(frozen=True)
class SensorRaw:  # raw(left)
    sensor: str
    index: int
    type = NUM


@dataclass(frozen=True)
class SnapshotFn:  # dist(s), turned(s)
    func: str
    snapshot: str
    index: int
    type = NUM


@dataclass(frozen=True)
class Neg:
    operand: object
    type = NUM


@dataclass(frozen=True)
class Arith:
    op: str  # + - * / %
    left: object
    right: object
    type = NUM


@dataclass(frozen=True)
class Compare:
    ops: tuple  # of '==', '!=', '<', '<=', '>', '>='
    operands: tuple
    type = BOOL


@dataclass(frozen=True)
class Not:
    operand: object
    type = BOOL


@dataclass(frozen=True)
class BoolOp:
    op: str  # 'and' / 'or'
    operands: tuple
    type = BOOL


@dataclass(frozen=True)
class Scope:
    """The names an expression may use, and what each one is."""

    sensors: tuple[str, ...]
    colours: tuple[str, ...]
    params: dict  # name -> value
    snapshots: tuple[str, ...]

    def kind_of(self, name: str):
        if name in self.sensors:
            return SENSOR
        if name in self.colours:
            return COLOUR
        if name in self.params:
            return "param"
        if name in self.snapshots:
            return SNAPSHOT
        if name in VARIABLES:
            return "variable"
        return None

    def all_names(self):
        return [*self.sensors, *self.colours, *self.params, *self.snapshots, *VARIABLES, "true", "false"]


# ---------------------------------------------------------------- tokens
_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op>\*\*|==|!=|<=|>=|[-+*/%()<>,.])
  | (?P<bad>.)
""", re.VERBOSE | re.DOTALL)

_FORBIDDEN_CHARS = {
    "[": "subscripts and lists are not part of the language",
    "]": "subscripts and lists are not part of the language",
    "{": "sets and dicts are not part of the language",
    "}": "sets and dicts are not part of the language",
    "'": "strings are not part of the language; colours are bare names like red",
    '"': "strings are not part of the language; colours are bare names like red",
    "=": "'=' is not a comparison; use '=='",
    "!": "use 'not' for negation, '!=' for inequality",
    "&": "use 'and'",
    "|": "use 'or'",
    "~": "use 'not'",
    "^": "there is no power operator; multiply, or use sqrt/hypot",
    ":": "':' has no meaning in an expression (no lambdas, slices or dicts)",
    ";": "one expression only",
    "@": "'@' is not an operator here",
}


@dataclass
class _Tok:
    kind: str  # num, name, op, end
    text: str
    pos: int


def _tokenize(text: str) -> list[_Tok]:
    toks = []
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        if kind == "ws":
            continue
        s = m.group()
        if kind == "bad":
            reason = _FORBIDDEN_CHARS.get(s, "not part of the expression language")
            raise ExprError(m.start(), f"unexpected character {s!r}: {reason}")
        if kind == "op" and s == "**":
            raise ExprError(m.start(), "'**' is not allowed (it can make numbers of unbounded size); "
                                       "multiply, or use sqrt/hypot")
        toks.append(_Tok(kind, s, m.start()))
    toks.append(_Tok("end", "", len(text)))
    return toks


# ---------------------------------------------------------------- parser
_BINARY = {"or": 1, "and": 2, "==": 4, "!=": 4, "<": 4, "<=": 4, ">": 4, ">=": 4,
           "+": 5, "-": 5, "*": 6, "/": 6, "%": 6}
_COMPARE = ("==", "!=", "<", "<=", ">", ">=")


class _Parser:
    def __init__(self, text: str, scope: Scope):
        self.text = text
        self.scope = scope
        self.toks = _tokenize(text)
        self.i = 0
        self.depth = 0

    def peek(self) -> _Tok:
        return self.toks[self.i]

    def next(self) -> _Tok:
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def expect(self, text: str) -> _Tok:
        tok = self.next()
        if tok.text != text:
            got = "the end of the expression" if tok.kind == "end" else repr(tok.text)
            raise ExprError(tok.pos, f"expected {text!r} but found {got}")
        return tok

    def parse(self):
        node, pos = self.expression(0)
        tok = self.peek()
        if tok.kind != "end":
            hint = ""
            if tok.kind == "name" and tok.text in ("if", "for", "in", "lambda", "is"):
                hint = f": {tok.text!r} is Python, not part of this language"
            raise ExprError(tok.pos, f"unexpected {tok.text!r} after a complete expression{hint}")
        return node

    # Pratt loop: returns (node, start position) so type errors point at the operand
    def expression(self, min_prec: int):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExprError(self.peek().pos, f"expression nested deeper than {MAX_DEPTH} levels; "
                                             "split it into params or simpler guards")
        try:
            left, lpos = self.prefix()
            while True:
                tok = self.peek()
                op = tok.text if tok.kind in ("op", "name") else None
                prec = _BINARY.get(op)
                if prec is None or prec < min_prec:
                    break
                if op in _COMPARE:
                    left = self.comparison(left, lpos)
                    continue
                self.next()
                right, rpos = self.expression(prec + 1)
                left = self.binary(op, left, lpos, right, rpos, tok.pos)
            return left, lpos
        finally:
            self.depth -= 1

    def comparison(self, first, fpos):
        ops, operands, positions = [], [first], [fpos]
        while self.peek().text in _COMPARE and self.peek().kind == "op":
            op_tok = self.next()
            right, rpos = self.expression(_BINARY["+"])
            ops.append(op_tok.text)
            operands.append(right)
            positions.append(rpos)
            a, b = operands[-2], operands[-1]
            if op_tok.text in ("==", "!="):
                if a.type != b.type or a.type not in (NUM, COLOUR, BOOL):
                    raise ExprError(op_tok.pos, f"cannot compare a {a.type} with a {b.type} using "
                                                f"{op_tok.text!r}; compare a sensor with a colour "
                                                "(left == red) or a number with a number (raw(left) > 800)")
            else:
                for node, pos in ((a, positions[-2]), (b, rpos)):
                    if node.type != NUM:
                        raise ExprError(pos, f"{op_tok.text!r} needs numbers but this is a {node.type}"
                                        + ("; use raw(sensor) for its reading" if node.type == COLOUR else ""))
        return Compare(tuple(ops), tuple(operands))

    def binary(self, op, left, lpos, right, rpos, op_pos):
        if op in ("and", "or"):
            for node, pos in ((left, lpos), (right, rpos)):
                if node.type != BOOL:
                    raise ExprError(pos, f"{op!r} needs conditions on both sides but this is a {node.type}")
            parts = []
            for node in (left, right):
                parts.extend(node.operands if isinstance(node, BoolOp) and node.op == op else (node,))
            return BoolOp(op, tuple(parts))
        for node, pos in ((left, lpos), (right, rpos)):
            if node.type != NUM:
                raise ExprError(pos, f"{op!r} needs numbers but this is a {node.type}")
        return Arith(op, left, right)

    def prefix(self):
        tok = self.next()
        if tok.kind == "num":
            value = float(tok.text)
            if not math.isfinite(value):
                raise ExprError(tok.pos, f"number {tok.text} is too large (it would be infinite)")
            return Num(value), tok.pos
        if tok.kind == "op" and tok.text == "(":
            if self.peek().text == ")":
                raise ExprError(tok.pos, "empty parentheses: tuples and calls of expressions are not allowed")
            node, _ = self.expression(0)
            self.expect(")")
            return self.postfix_check(node, tok.pos), tok.pos
        if tok.kind == "op" and tok.text in ("-", "+"):
            operand, pos = self.expression(7)
            if operand.type != NUM:
                raise ExprError(pos, f"unary {tok.text!r} needs a number but this is a {operand.type}")
            return (Neg(operand) if tok.text == "-" else operand), tok.pos
        if tok.kind == "name" and tok.text == "not":
            operand, pos = self.expression(3)
            if operand.type != BOOL:
                raise ExprError(pos, f"'not' needs a condition but this is a {operand.type}")
            return Not(operand), tok.pos
        if tok.kind == "name":
            return self.name(tok), tok.pos
        if tok.kind == "end":
            raise ExprError(tok.pos, "the expression ends too early")
        raise ExprError(tok.pos, f"unexpected {tok.text!r}")

    def postfix_check(self, node, pos):
        nxt = self.peek()
        if nxt.text == ".":
            raise ExprError(nxt.pos, "attribute access is only allowed on a snapshot, as in lane_end.yaw")
        if nxt.text == "(":
            raise ExprError(nxt.pos, "only named functions can be called")
        return node

    def name(self, tok: _Tok):
        name = tok.text
        nxt = self.peek()
        if name in ("true", "false"):
            return self.postfix_check(Bool(name == "true"), tok.pos)
        if name in ("and", "or"):
            raise ExprError(tok.pos, f"{name!r} needs a condition before it")
        if nxt.text == "(" and nxt.kind == "op":
            return self.call(tok)
        if nxt.text == "." and nxt.kind == "op":
            return self.field(tok)
        kind = self.scope.kind_of(name)
        if kind == SENSOR:
            return SensorColour(name, self.scope.sensors.index(name))
        if kind == COLOUR:
            return ColourConst(name, self.scope.colours.index(name))
        if kind == "param":
            return Param(name, float(self.scope.params[name]))
        if kind == "variable":
            return Var(name)
        if kind == SNAPSHOT:
            raise ExprError(tok.pos, f"snapshot {name!r} is a pose, not a number; use one of its fields "
                                     f"({', '.join(f'{name}.{f}' for f in SNAPSHOT_FIELDS)}) or dist({name}) "
                                     f"/ turned({name})")
        if name in FUNCTIONS:
            raise ExprError(tok.pos, f"{name!r} is a function; call it, as in {name}(...)")
        if name.startswith("__") or name in ("lambda", "import", "eval", "exec", "open", "getattr"):
            raise ExprError(tok.pos, f"{name!r} is not part of the language")
        raise ExprError(tok.pos, f"unknown name {name!r}; "
                        + did_you_mean(name, self.scope.all_names(), "names"))

    def field(self, tok: _Tok):
        name = tok.text
        dot = self.next()
        if self.scope.kind_of(name) != SNAPSHOT:
            raise ExprError(dot.pos, f"attribute access is only allowed on a snapshot, and {name!r} is not "
                                     "one; " + did_you_mean(name, self.scope.snapshots, "snapshots"))
        attr = self.next()
        if attr.kind != "name" or attr.text not in SNAPSHOT_FIELDS:
            raise ExprError(attr.pos, f"a snapshot has fields {', '.join(SNAPSHOT_FIELDS)}; "
                                      f"found {attr.text!r}")
        node = Field(name, self.scope.snapshots.index(name), attr.text)
        return self.postfix_check(node, tok.pos)

    def call(self, tok: _Tok):
        name = tok.text
        if name not in FUNCTIONS:
            if name.startswith("__") or name in ("eval", "exec", "open", "getattr", "compile", "globals"):
                raise ExprError(tok.pos, f"{name!r} cannot be called: only the language's own functions "
                                         f"can ({', '.join(FUNCTIONS)})")
            raise ExprError(tok.pos, f"unknown function {name!r}; " + did_you_mean(name, FUNCTIONS, "functions"))
        arg_types, _ = FUNCTIONS[name]
        self.expect("(")
        args = []
        if self.peek().text != ")":
            while True:
                args.append(self.argument(name, len(args), arg_types))
                if self.peek().text == ",":
                    self.next()
                    continue
                break
        if len(args) != len(arg_types):
            raise ExprError(tok.pos, f"{name}() takes {len(arg_types)} argument"
                                     f"{'s' if len(arg_types) != 1 else ''}, got {len(args)}")
        self.expect(")")
        if name in ("dist", "turned"):
            node = SnapshotFn(name, args[0], self.scope.snapshots.index(args[0]))
        elif name == "raw":
            node = SensorRaw(args[0], self.scope.sensors.index(args[0]))
        else:
            node = Call(name, tuple(args))
        return self.postfix_check(node, tok.pos)

    def argument(self, func, k, arg_types):
        want = arg_types[k] if k < len(arg_types) else NUM
        if want in (SNAPSHOT, SENSOR):
            tok = self.next()
            if tok.kind != "name" or self.scope.kind_of(tok.text) != want:
                names = self.scope.snapshots if want == SNAPSHOT else self.scope.sensors
                got = tok.text or "nothing"
                raise ExprError(tok.pos, f"{func}() takes a {want} name, got {got!r}; "
                                + did_you_mean(got, names, want + "s"))
            return tok.text
        node, pos = self.expression(0)
        if node.type != NUM:
            raise ExprError(pos, f"{func}() needs a number here but this is a {node.type}")
        return node


def parse(text, scope: Scope, want: str | None = None):
    """Parse and type-check ``text``; ``want`` is NUM or BOOL when the place demands one."""
    if isinstance(text, bool):
        if want == NUM:
            raise ExprError(0, f"expected a number (m/s or rad/s) but got {str(text).lower()}, a condition; a motor "
                               "would take it as full speed")
        return Bool(text)
    if isinstance(text, (int, float)):
        if want == BOOL:
            raise ExprError(0, f"a guard must be a condition (like left == red or true), but {text!r} is a number")
        if not math.isfinite(float(text)):
            raise ExprError(0, f"expected a finite number, got {text!r}")
        return Num(float(text))
    if not isinstance(text, str):
        raise ExprError(0, f"expected an expression, got a {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExprError(0, f"expression longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise ExprError(0, "empty expression")
    node = _Parser(text, scope).parse()
    if want is not None and node.type != want:
        if want == BOOL:
            raise ExprError(0, f"a guard must be a condition (like left == red or dist(lane_end) > 0.2), "
                               f"but this is a {node.type}")
        raise ExprError(0, f"expected a number (m/s or rad/s) but this is a {node.type}")
    return node


def walk(node):
    """Every node of a tree, depth first."""
    yield node
    for child in children(node):
        yield from walk(child)


def children(node):
    if isinstance(node, (Call,)):
        return node.args
    if isinstance(node, (Neg, Not)):
        return (node.operand,)
    if isinstance(node, Arith):
        return (node.left, node.right)
    if isinstance(node, (Compare, BoolOp)):
        return node.operands
    return ()


_PREC = {"or": 1, "and": 2, "not": 3, "cmp": 4, "+": 5, "-": 5, "*": 6, "/": 6, "%": 6, "neg": 7, "atom": 9}


def to_text(node, parent_prec: int = 0) -> str:
    """Canonical text of a tree: parses back to an equal tree (used by dump and diagrams)."""
    def wrap(s, prec):
        return f"({s})" if prec < parent_prec else s

    if isinstance(node, Num):
        v = node.value
        text = str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)
        return text if v >= 0 else f"({text})"
    if isinstance(node, Bool):
        return "true" if node.value else "false"
    if isinstance(node, Var):
        return node.name
    if isinstance(node, Param):
        return node.name
    if isinstance(node, SensorColour):
        return node.sensor
    if isinstance(node, ColourConst):
        return node.name
    if isinstance(node, Field):
        return f"{node.snapshot}.{node.field}"
    if isinstance(node, SnapshotFn):
        return f"{node.func}({node.snapshot})"
    if isinstance(node, SensorRaw):
        return f"raw({node.sensor})"
    if isinstance(node, Call):
        return f"{node.func}({', '.join(to_text(a) for a in node.args)})"
    if isinstance(node, Neg):
        return wrap("-" + to_text(node.operand, _PREC["neg"]), _PREC["neg"])
    if isinstance(node, Not):
        return wrap("not " + to_text(node.operand, _PREC["not"]), _PREC["not"])
    if isinstance(node, Arith):
        p = _PREC[node.op]
        return wrap(f"{to_text(node.left, p)} {node.op} {to_text(node.right, p + 1)}", p)
    if isinstance(node, Compare):
        p = _PREC["cmp"]
        parts = [to_text(node.operands[0], p + 1)]
        for op, operand in zip(node.ops, node.operands[1:]):
            parts.append(f"{op} {to_text(operand, p + 1)}")
        return wrap(" ".join(parts), p)
    if isinstance(node, BoolOp):
        p = _PREC[node.op]
        return wrap(f" {node.op} ".join(to_text(o, p + 1) for o in node.operands), p)
    raise TypeError(node)  # pragma: no cover
