"""A checked expression tree as Aseba source, in fixed point (fixed.py), or an error saying why not.

Numbers become ``Fx`` (run-time) or floats (constants: params and literals, folded). A
comparison of a run-time quantity with a constant is exact: the constant is compared in the
quantity's integer units with the rounding that keeps ``i * scale >= c`` true exactly when it
is. ``dist(s)`` compiles where it is compared with a constant, as a comparison of squares
(``math.dot``, 32-bit), each coordinate first clamped to twice the constant so the squares fit.
Native calls (``math.cos``, ``math.sin``, ``math.dot``) are statements in Aseba, so they go into
``pre``, the lines run before the expression that reads their result.
"""
from __future__ import annotations

import math

from ..lang import tree as T
from . import fixed as X
from .fixed import Fx, Overflow

SHIFT = 7  # a root is normalised by up to 4 ** SHIFT, and kept 2 ** SHIFT finer (sqrt)


class NotCompiled(Overflow):
    """A construct the Aseba compiler cannot (yet) express, with why and the way out."""


class Emitter:
    """Translates the trees of one machine; ``pre`` collects the statements an expression needs,
    ``temps`` the scratch arrays it declares, ``notes`` each threshold's quantisation."""

    def __init__(self, sensors, memory=None):
        self.sensors = sensors
        self.memory = memory if memory is not None else {}  # variable index -> memory.Slot
        self.counts = False  # whether the program counts entries(s) (compile.py)
        self.reports_sound = False  # whether a sound is kept in snd for the test mode's dec
        self.pre: list[str] = []
        self.temps: dict[str, int] = {}  # name -> size of each scratch array
        self.notes: list[str] = []
        self.clocks: set[str] = set()  # what the program must keep: "age" (t - s.t), "st_t" (s.t compared)

    def temp(self, size: int = 1) -> str:
        name = f"tmp{len(self.temps) + 1}"
        self.temps[name] = size
        return name

    # ------------------------------------------------------------ numbers
    def number(self, n, what: str):
        """A number tree: a float (a constant) or an Fx."""
        if isinstance(n, T.Num):
            return float(n.value)
        if isinstance(n, T.Param):
            return float(n.value)
        if isinstance(n, T.Var):
            return self.var(n.name, what)
        if isinstance(n, T.SensorRaw):
            return Fx(f"r[{n.index}]", X.COUNT, 0, 1023)
        if isinstance(n, T.Memory):
            if n.index not in self.memory:
                raise NotCompiled(f"{what}: the variable {n.name} is read where the compiler has no place for it")
            return self.memory[n.index].fx()
        if isinstance(n, T.InputValue):  # a proximity reading: whole, 0 up to the 16 bits (lang/sensors.py)
            return Fx(f"inp[{n.index}]", X.COUNT, 0, X.INT_MAX)
        if isinstance(n, T.Entries):  # counted where a state is entered (compile.py), saturating
            return Fx(f"ent[{n.index}]", X.COUNT, 0, X.INT_MAX)
        if isinstance(n, T.Choose):
            return self.choose(n, what)
        if isinstance(n, T.Field):
            if n.field == "t":
                raise NotCompiled(f"{what}: a snapshot's time {n.snapshot}.t is an absolute time, which outgrows 16 "
                                  "bits after 327 s on the VM, so it compiles only compared with a constant or as "
                                  f"t - {n.snapshot}.t (the time since it); compare time_in_state, or a debounce "
                                  "'for:', instead")
            return (Fx(f"sx[{n.index}]", X.MM, -16383, 16383) if n.field == "x" else
                    Fx(f"sy[{n.index}]", X.MM, -16383, 16383) if n.field == "y" else
                    Fx(f"sa[{n.index}]", X.BINARY_ANGLE, X.INT_MIN, X.INT_MAX))
        if isinstance(n, T.SnapshotFn):
            if n.func == "turned":  # the 16-bit difference of binary angles wraps as the angle does
                return Fx(f"(yaw - sa[{n.index}])", X.BINARY_ANGLE, X.INT_MIN, X.INT_MAX)
            raise NotCompiled(f"{what}: dist({n.snapshot}) compiles only compared with a constant "
                              f"(dist({n.snapshot}) >= 0.2); its value itself has no 16-bit form")
        if isinstance(n, T.Neg):
            v = self.number(n.operand, what)
            return -v if isinstance(v, float) else X.times(v, -1.0)
        if isinstance(n, T.Arith):
            return self.arith(n, what)
        if isinstance(n, T.Call):
            return self.call(n, what)
        raise NotCompiled(f"{what}: {T.to_text(n)} has no Aseba form yet")

    def var(self, name: str, what: str) -> Fx:
        if name == "t":
            raise NotCompiled(f"{what}: t, the absolute time, outgrows 16 bits after 327 s on the VM, so it "
                              "compiles only compared with a constant or as t - s.t (the time since snapshot s); "
                              "compare time_in_state instead")
        return {"x": Fx("p[0]", X.MM, -16383, 16383), "y": Fx("p[1]", X.MM, -16383, 16383),
                "yaw": Fx("yaw", X.BINARY_ANGLE, X.INT_MIN, X.INT_MAX),
                "time_in_state": Fx("tis", X.CENTISECOND, 0, X.INT_MAX),
                "ticks_in_state": Fx("kis", X.COUNT, 0, X.INT_MAX),
                "dt": Fx("dt", X.CENTISECOND, 0, X.INT_MAX)}[name]

    def arith(self, n: T.Arith, what: str):
        age = _age(n)
        if age is not None:  # t - s.t, the time since a snapshot: its own saturating clock (compile.py)
            self.clocks.add("age")
            out = Fx(f"age[{age[0]}]", X.CENTISECOND, 0, X.INT_MAX)
            return out if age[1] > 0 else X.times(out, -1.0)
        a, b = self.number(n.left, what), self.number(n.right, what)
        if isinstance(a, float) and isinstance(b, float):
            return {"+": a + b, "-": a - b, "*": a * b, "/": a / b if b else math.copysign(math.inf, a) if a else
                    math.nan, "%": math.fmod(a, b) if b else math.nan}[n.op]
        if n.op in "+-":
            sign = 1 if n.op == "+" else -1
            if isinstance(a, float):  # c - x is -(x - c)
                return X.add(X.times(b, float(sign)), a, what)
            return X.add(a, b, what, sign)
        if n.op == "*":
            if isinstance(a, float) or isinstance(b, float):
                return X.times(b, a) if isinstance(a, float) else X.times(a, b)
            raise NotCompiled(f"{what}: {T.to_text(n)} multiplies two run-time quantities; write one of them as "
                              "a param, or the product has no 16-bit form here yet")
        if n.op == "/":
            if isinstance(b, float) and b != 0:
                return X.times(a, 1.0 / b)
            if isinstance(b, Fx):
                return self.divide(a, b, T.to_text(n), what)
            raise NotCompiled(f"{what}: {T.to_text(n)} divides by zero")
        if isinstance(b, float) and isinstance(a, Fx) and b != 0:
            k = b / a.scale
            if math.isclose(k, round(k), rel_tol=1e-9) and 0 < abs(round(k)) <= X.INT_MAX and a.err == 0:
                k = abs(int(round(k)))  # the VM's % truncates as fmod does: the result has the dividend's sign
                return Fx(f"({a.code} % {k})", a.scale, max(a.lo, -(k - 1)) if a.lo < 0 else 0,
                          min(a.hi, k - 1) if a.hi > 0 else 0)
        raise NotCompiled(f"{what}: {T.to_text(n)}: '%' compiles only of an exact quantity by a constant that is a "
                          "whole number of its units (raw(left) % 100)")

    def divide(self, a, b: Fx, text: str, what: str) -> Fx:
        """``a / b`` by math.muldiv (a 32-bit product): a * K / b, K as large as the result allows,
        for a divisor whose interval excludes 0 (a divisor that can be 0 is refused)."""
        if b.lo <= 0 <= b.hi:
            raise NotCompiled(f"{what}: {text} divides by a quantity that can be 0 ({b.lo * b.scale:g} to "
                              f"{b.hi * b.scale:g}); keep the divisor away from 0, e.g. 1 + ... or a max(.., c)")
        if isinstance(a, float):  # a constant c is the integer +-16384 in units of |c| / 16384: exact
            if not math.isfinite(a):
                raise NotCompiled(f"{what}: {text}: the constant {a} over a run-time quantity is not a number")
            if a == 0:
                return Fx("0", 1.0, 0, 0)
            k = 16384 if a > 0 else -16384
            a = Fx(str(k), abs(a) / 16384, k, k)
        amax, bmin = max(abs(a.lo), abs(a.hi), 1), min(abs(b.lo), abs(b.hi))
        k = min(X.INT_MAX, (X.INT_MAX * bmin) // amax)
        if k < 1:
            raise Overflow(f"{what}: {text} can exceed 16 bits ({amax} over {bmin} units)")
        num, den, out = self.temp(), self.temp(), self.temp()
        self.pre += [f"{num}[0] = {a.code}", f"{den}[0] = {b.code}", f"{out}[0] = {k}",
                     f"call math.muldiv({out}, {num}, {out}, {den})"]
        scale = a.scale / b.scale / k
        lo, hi = -((amax * k) // bmin), (amax * k) // bmin  # |a| * K / |b| at most
        real_b = bmin * b.scale
        if 0 < b.rel < 1:  # a divisor known to within a fraction of itself: the quotient too
            err = scale + a.err / real_b + amax * a.scale / real_b * b.rel / (1 - b.rel)
        else:
            err = scale + a.err / real_b + amax * a.scale * b.err / real_b ** 2
        return Fx(f"{out}[0]", scale, lo, hi, err).fits(what)

    def call(self, n: T.Call, what: str):
        if n.func in ("cos", "sin") and not _constant(n.args[0]):
            angle = self.periodic(n.args[0], what)
            src, dst = self.temp(), self.temp()
            self.pre += [f"{src}[0] = {angle.code}", f"call math.{n.func}({dst}, {src})"]
            return Fx(f"{dst}[0]", X.TRIG, -32767, 32767, angle.err)
        args = [self.number(a, what) for a in n.args]
        if all(isinstance(a, float) for a in args):
            from ..lang import functions as F
            return float(F.TABLE[n.func].scalar(*args))
        if n.func in ("min", "max", "clamp"):
            return self.bounded(n.func, args, what)
        if n.func == "sqrt":
            return self.sqrt(args[0], T.to_text(n), what)
        if n.func == "abs":
            a = args[0]
            return Fx(f"abs({a.code})", a.scale, 0 if a.lo <= 0 <= a.hi else min(abs(a.lo), abs(a.hi)),
                      max(abs(a.lo), abs(a.hi)), a.err).fits(what)
        raise NotCompiled(f"{what}: {n.func}() of a run-time quantity has no Aseba form yet (the VM has cos and "
                          "sin; the others are to come)")

    def sqrt(self, a: Fx, text: str, what: str) -> Fx:
        """The VM's integer square root (math.sqrt, the floor), of the quantity first multiplied by
        the largest power of 4 that keeps it in 16 bits, then by 4 again while it is below 8192 (at
        most SHIFT times), so that every root has at least 90 steps: within 1.1 % of the value. The
        root is then put back in one scale, 2 ** SHIFT finer than a plain root's."""
        if a.lo < 0:
            raise NotCompiled(f"{what}: {text} takes the root of a quantity that can be negative ({a.lo * a.scale:g} "
                              f"to {a.hi * a.scale:g}); keep it at or above 0, e.g. max(.., 0)")
        m = 1
        while 0 < a.hi * m * 4 <= X.INT_MAX:  # (a root of 0 alone: no scaling; found by the property)
            m *= 4
        src, dst, j = self.temp(), self.temp(), self.temp()
        self.pre += [f"{src}[0] = {a.code}" + (f" * {m}" if m > 1 else ""), f"{j}[0] = {SHIFT}",
                     f"while {src}[0] < 8192 and {j}[0] > 0 do", f"    {src}[0] = {src}[0] * 4",
                     f"    {j}[0] = {j}[0] - 1", "end", f"call math.sqrt({dst}, {src})",
                     f"{dst}[0] = {dst}[0] << {j}[0]"]
        scale = math.sqrt(a.scale / m) / 2 ** SHIFT
        hi = math.isqrt(a.hi * m) << SHIFT
        # the floor: one step of at least 90 (1 / sqrt(8192)); the argument's error e: |sqrt(u + e) - sqrt(u)|
        # is at most sqrt(e), and at most e / (2 sqrt(u)) relative to a root of u >= lo
        err = math.sqrt(a.err) + math.sqrt(a.scale / m)
        rel = 1 / math.sqrt(8192) + (a.err / (2 * a.lo * a.scale) if a.lo > 0 else math.inf)
        # any argument of 1 unit or more reaches 8192 within SHIFT steps (4 ** 7 > 8192): its root has the
        # 90 steps, and is at least (1 - 1 / 90.5) of the exact root in the fine units
        lo = math.floor(math.sqrt(a.lo * m) * 2 ** SHIFT * (1 - 1 / math.sqrt(8192))) if a.lo > 0 else 0
        return Fx(f"{dst}[0]", scale, lo, hi, err, rel if math.isfinite(rel) else 0.0)

    def periodic(self, tree, what: str) -> Fx:
        """An angle as the argument of cos or sin, in binary angle units, where a sum or difference
        may wrap: the functions are periodic, so the wrapped angle gives the same value."""
        if isinstance(tree, T.Arith) and tree.op in "+-":
            a, b = self.periodic_term(tree.left, what), self.periodic_term(tree.right, what)
            return Fx(f"({a.code} {tree.op} {b.code})", X.BINARY_ANGLE, X.INT_MIN, X.INT_MAX, a.err + b.err)
        return self.periodic_term(tree, what)

    def periodic_term(self, tree, what: str) -> Fx:
        """One term of a periodic angle in binary angle units; a constant is wrapped to 16 bits."""
        if isinstance(tree, T.Arith) and tree.op in "+-" and not _constant(tree):
            return self.periodic(tree, what)  # a sum inside the sum wraps as well
        value = self.number(tree, what)
        if isinstance(value, float):
            q = value / X.BINARY_ANGLE
            if not math.isfinite(q):
                raise NotCompiled(f"{what}: the angle {value} in cos or sin is not a number")
            k = round(q)
            wrapped = (k + 32768) % 65536 - 32768  # the same angle, one turn in 16 bits
            return Fx(str(wrapped), X.BINARY_ANGLE, wrapped, wrapped, abs(q - k) * X.BINARY_ANGLE)
        return value if math.isclose(value.scale, X.BINARY_ANGLE) else X.rescale(value, X.BINARY_ANGLE, what)

    def bounded(self, func: str, args, what: str) -> Fx:
        """min, max and clamp, as statements on a scratch variable, in the first run-time argument's units."""
        ref = next(a for a in args if isinstance(a, Fx))
        ints, err = [], 0.0
        for a in args:
            if isinstance(a, float):
                k = X.const_int(a, ref.scale, what)
                ints.append((str(k), k, k))
                err = max(err, abs(a - k * ref.scale))
            else:
                a = X.rescale(a, ref.scale, what)
                ints.append((a.code, a.lo, a.hi))
                err = max(err, a.err)
        out = self.temp()
        first = ints[0]
        self.pre.append(f"{out}[0] = {first[0]}")
        lo, hi = first[1], first[2]
        tests = [(">", ints[1]), ("<", ints[2])] if func == "clamp" else [("<" if func == "min" else ">", ints[1])]
        for op, (code, c_lo, c_hi) in tests:  # max(.., b): below b becomes b; min: above b becomes b
            keep = "<" if op == ">" else ">"
            self.pre += [f"if {out}[0] {keep} {code} then", f"    {out}[0] = {code}", "end"]
            lo, hi = (max(lo, c_lo), max(hi, c_hi)) if op == ">" else (min(lo, c_lo), min(hi, c_hi))
        return Fx(f"{out}[0]", ref.scale, lo, hi, err)

    def choose(self, n: T.Choose, what: str):
        """``if(c, a, b)``: both branches are computed (neither has an effect), then the one the
        condition picks is kept, in one scale that holds both exactly where one does (``common``)."""
        cond = self.condition(n.test, what)
        a, b = self.number(n.then, what), self.number(n.other, what)
        if cond in ("1 == 1", "1 == 0"):
            return a if cond == "1 == 1" else b
        (ca, cb), scale, err = X.common([a, b], what)
        out = self.temp()
        self.pre += [f"if {cond} then", f"    {out}[0] = {ca.code}", "else", f"    {out}[0] = {cb.code}", "end"]
        return Fx(f"{out}[0]", scale, min(ca.lo, cb.lo), max(ca.hi, cb.hi), err)

    # ------------------------------------------------------------ conditions
    def condition(self, n, what: str) -> str:
        if isinstance(n, T.Bool):
            return "1 == 1" if n.value else "1 == 0"
        if isinstance(n, T.InputFlag):  # a button held, or a tap, this tick: 0 or 1
            return f"inp[{n.index}] != 0"
        if isinstance(n, T.Not):
            return f"not ({self.condition(n.operand, what)})"
        if isinstance(n, T.BoolOp):
            return f" {n.op} ".join(f"({self.condition(o, what)})" for o in n.operands)
        if isinstance(n, T.Compare):
            parts = [self.compare(n.operands[i], op, n.operands[i + 1], what) for i, op in enumerate(n.ops)]
            return " and ".join(f"({p})" for p in parts)
        raise NotCompiled(f"{what}: {T.to_text(n)} is no condition the compiler knows")

    def compare(self, a, op: str, b, what: str) -> str:
        for x, y, o in ((a, b, op), (b, a, _FLIP[op])):
            if _is_clock(x) and _constant(y):
                return self.clock_against(x, o, float(self.number(y, what)), what)
        if a.type == T.COLOUR:
            ia, ib = self.colour(a), self.colour(b)
            return f"{ia} {'==' if op == '==' else '!='} {ib}"
        if isinstance(a, T.SnapshotFn) and a.func == "dist" or isinstance(b, T.SnapshotFn) and b.func == "dist":
            return self.dist(a, op, b, what)
        x, y = self.number(a, what), self.number(b, what)
        if isinstance(x, float) and isinstance(y, float):
            return "1 == 1" if _cmp(x, op, y) else "1 == 0"
        if isinstance(x, float):  # c op y is y (flipped op) c
            x, y, op = y, x, _FLIP[op]
        if isinstance(y, float):
            return self.against(x, op, y, what)
        d = X.add(x, y, what, -1)  # x op y is (x - y) op 0
        return f"{d.code} {op} 0"

    def clock_against(self, n, op: str, c: float, what: str) -> str:
        """``t`` or a snapshot's ``.t`` against a constant: the VM's clock saturates at 327.67 s, after
        which ``t > c`` stays true and ``t < c`` false, the right answers, for any c below it."""
        limit = X.INT_MAX * X.CENTISECOND
        if c != c or c == -math.inf:
            return "1 == 1" if _cmp(0.0, op, c) else "1 == 0"  # NaN: only != holds; -inf: t is above it
        if not c < limit:
            raise NotCompiled(f"{what}: {T.to_text(n)} compared with {c:g} s: the VM's clock saturates at "
                              f"{limit:g} s; compare time_in_state, or a debounce 'for:', instead")
        code = "tt" if isinstance(n, T.Var) else f"st_t[{n.index}]"
        if code != "tt":
            self.clocks.add("st_t")
        return self.against(Fx(code, X.CENTISECOND, X.INT_MIN, X.INT_MAX), op, c, what)

    def against(self, x: Fx, op: str, c: float, what: str) -> str:
        """``x op c`` exactly, in x's integer units: i * s >= c iff i >= ceil(c / s), and so on. A
        constant that is not finite (a param of 1 / 0) decides the comparison alone, as in IEEE."""
        if not math.isfinite(c):
            return "1 == 1" if _cmp(0.0, op, c) else "1 == 0"
        q = c / x.scale
        lo, hi = x.lo, x.hi
        if op in (">=", ">"):
            k = math.ceil(q) if op == ">=" else math.floor(q) + 1
            k = min(max(k, lo), hi + 1)
            self.notes.append(_note(what, c, x, k, q))
            return "1 == 0" if k > hi else "1 == 1" if k <= lo else f"{x.code} >= {k}"
        if op in ("<=", "<"):
            k = math.floor(q) if op == "<=" else math.ceil(q) - 1
            k = min(max(k, lo - 1), hi)
            self.notes.append(_note(what, c, x, k, q))
            return "1 == 0" if k < lo else "1 == 1" if k >= hi else f"{x.code} <= {k}"
        if not float(q).is_integer():
            return "1 == 0" if op == "==" else "1 == 1"
        return f"{x.code} {op} {int(q)}"

    def colour(self, n) -> str:
        if isinstance(n, T.SensorColour):
            return f"g[{n.index}]"
        return str(n.index)

    def dist(self, a, op: str, b, what: str) -> str:
        if isinstance(b, T.SnapshotFn):
            a, b, op = b, a, _FLIP[op]
        c = self.number(b, what)
        if not isinstance(c, float):
            raise NotCompiled(f"{what}: dist({a.snapshot}) compiles only compared with a constant")
        if op not in (">=", ">", "<=", "<"):
            raise NotCompiled(f"{what}: dist({a.snapshot}) {op} ... : only <, <=, > and >= compile")
        if c < 0 or (c == 0 and op in (">=", "<")):  # a distance is never below 0
            return "1 == 1" if op in (">=", ">") else "1 == 0"
        cm = c / X.MM  # the threshold in mm
        lim = int(min(16383, math.ceil(2 * cm) + 1))  # beyond it on either axis the answer is already known
        shift = max(0, math.ceil(math.log2(max(1.0, 2 * lim * lim / X.INT_MAX))))
        d, q = self.temp(2), self.temp()
        k = a.index
        self.pre += [f"{d}[0] = p[0] - sx[{k}]", f"{d}[1] = p[1] - sy[{k}]"]
        for i in (0, 1):
            self.pre += [f"if {d}[{i}] > {lim} then", f"    {d}[{i}] = {lim}", "end",
                         f"if {d}[{i}] < -{lim} then", f"    {d}[{i}] = -{lim}", "end"]
        self.pre.append(f"call math.dot({q}, {d}, {d}, {shift})")
        square = cm * cm / 2 ** shift
        self.notes.append(f"{what}: dist({a.snapshot}) {op} {c:g} m -> {cm:.1f} mm, compared as squares in units of "
                          f"{2 ** shift} mm^2 (error under {math.sqrt(2 ** shift) + 1:.1f} mm)")
        k2 = math.ceil(square) if op in (">=", ">") else math.floor(square)
        return f"{q}[0] {op} {k2}"


def _age(n: T.Arith):
    """(snapshot index, sign) when ``n`` is ``t - s.t`` (+1) or ``s.t - t`` (-1), else None."""
    if n.op != "-":
        return None
    now = [isinstance(o, T.Var) and o.name == "t" for o in (n.left, n.right)]
    snap = [isinstance(o, T.Field) and o.field == "t" for o in (n.left, n.right)]
    if now[0] and snap[1]:
        return n.right.index, 1
    if snap[0] and now[1]:
        return n.left.index, -1
    return None


def _is_clock(n) -> bool:
    return isinstance(n, T.Var) and n.name == "t" or isinstance(n, T.Field) and n.field == "t"


def _constant(tree) -> bool:
    """Whether a tree reads nothing of the run: params and literals only."""
    return not any(isinstance(n, (T.Var, T.SensorRaw, T.Field, T.SnapshotFn, T.Memory, T.InputValue, T.InputFlag,
                                  T.Entries, T.SensorColour)) for n in T.walk(tree))


_FLIP = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "==": "==", "!=": "!="}


def _cmp(a, op, b) -> bool:
    return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b, "==": a == b, "!=": a != b}[op]


def _note(what, c, x: Fx, k, q) -> str:
    """A threshold's quantisation: exact when the quantity itself is (an input on the VM's grid), since
    the constant is rounded the way that keeps the comparison's answer; else within the quantity's error."""
    how = "exact" if x.err == 0 else f"within {x.err:.3g} of the real value"
    return f"{what}: {c:g} -> {k} units of {x.scale:.6g} ({q:.3f}), {how}"


__all__ = ["NotCompiled", "Emitter"]
