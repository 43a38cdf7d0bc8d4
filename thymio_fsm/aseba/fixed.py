"""Fixed-point arithmetic for the Aseba VM's 16-bit integers, with every bound proved at compile time.

A run-time quantity on the VM is an integer ``i`` standing for the real value ``i * scale``,
known to lie in ``[lo, hi]``. Each operation below returns the same for its result, checks that
the result and every intermediate fit 16 bits (32 for ``math.dot``'s
products, as the VM computes them), and adds to ``err``, a bound on the absolute error of the
real value against exact arithmetic. Constants (a machine's params, folded at compile time) stay
floats until they meet a run-time quantity, so an expression of params costs nothing and loses
nothing.

The scales the inputs come in (docs/aseba.md): lengths in mm, angles as binary angles (32768 is pi
rad, so that 16-bit wrap-around is the angle's own wrap), times in units of 10 ms, readings and
ticks as counts; the drive goes out in 0.1 mm/s and mrad/s.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from ..errors import ThymioFSMError

INT_MIN, INT_MAX = -32768, 32767
MM, BINARY_ANGLE, CENTISECOND, COUNT = 0.001, math.pi / 32768, 0.01, 1.0
UNIT_SPEED, UNIT_ANGULAR = 0.0001, 0.001  # what the drive is emitted in: 0.1 mm/s (an align creep of 0.5 mm/s must not round to 0), mrad/s
TRIG = 1.0 / 32767  # math.cos and math.sin give their value times 32767


class Overflow(ThymioFSMError):
    """A quantity or an intermediate that does not fit the VM's 16-bit integers."""


class Fx(NamedTuple):
    """A run-time quantity: the VM integer ``code`` stands for ``code * scale``, in ``[lo, hi]``."""

    code: str
    scale: float
    lo: int
    hi: int
    err: float = 0.0  # a bound on the real value's absolute error
    rel: float = 0.0  # when > 0, also a bound on its error relative to the value (a root's: expressions.py)

    def fits(self, what: str) -> Fx:
        if self.lo < INT_MIN or self.hi > INT_MAX:
            raise Overflow(f"{what}: it can reach {self.lo}..{self.hi} on the VM, outside its 16-bit range "
                           f"{INT_MIN}..{INT_MAX}")
        return self


def const_int(c: float, scale: float, what: str) -> int:
    """A constant in a quantity's units (rounded to the nearest), checked to fit."""
    q = c / scale
    if not math.isfinite(q) or not INT_MIN <= round(q) <= INT_MAX:
        raise Overflow(f"{what}: the constant {c:g} is {q:g} in the VM's units, outside 16 bits")
    return int(round(q))


def add(a: Fx, b, what: str, sign: int = 1) -> Fx:
    """``a + b`` (``a - b`` with sign -1); ``b`` a float constant or an Fx. Both are brought to the
    finer of the two scales where the coarser is a whole multiple of it and both still fit 16 bits
    (exact), else to the coarser (a rescale divides, never multiplies past 16 bits); a sum that would
    still leave 16 bits is computed in units 2, 4, ... 256 times coarser, its error growing to match."""
    if not isinstance(b, Fx):
        for shift in range(9):
            x = a if shift == 0 else halve(a, shift, what)
            try:
                k = const_int(sign * b, x.scale, what)
                err = x.err + abs(sign * b - k * x.scale)
                return Fx(f"({x.code} + {k})" if k >= 0 else f"({x.code} - {-k})", x.scale, x.lo + k, x.hi + k,
                          err).fits(what)
            except Overflow:
                continue
        raise Overflow(f"{what}: {b:g} added to a quantity of {a.lo}..{a.hi} units leaves 16 bits at any scale")
    target = max(a.scale, b.scale)
    fine, k = min(a.scale, b.scale), target / min(a.scale, b.scale)
    if math.isclose(k, round(k), rel_tol=1e-12) and all(  # the finer scale, where the coarser is a whole
            max(abs(x.lo), abs(x.hi)) * (round(k) if x.scale == target else 1) <= INT_MAX for x in (a, b)):
        target = fine  # multiple of it and both fit: exact (a variable in halves plus a reading stays exact)
    a, b = rescale(a, target, what), rescale(b, target, what)
    for shift in range(9):
        x, y = (a, b) if shift == 0 else (halve(a, shift, what), halve(b, shift, what))
        lo, hi = (x.lo + y.lo, x.hi + y.hi) if sign > 0 else (x.lo - y.hi, x.hi - y.lo)
        if INT_MIN <= lo and hi <= INT_MAX:
            return Fx(f"({x.code} {'+' if sign > 0 else '-'} {y.code})", x.scale, lo, hi, x.err + y.err)
    raise Overflow(f"{what}: it can reach {lo}..{hi} on the VM even in units 256 times coarser")


def halve(a: Fx, shift: int, what: str) -> Fx:
    """``a`` in units ``2 ** shift`` times coarser (a truncating division: one unit of error)."""
    d = 2 ** shift
    return Fx(f"({a.code} / {d})", a.scale * d, -(-a.lo // d) if a.lo < 0 else a.lo // d,
              a.hi // d if a.hi >= 0 else -(-a.hi // d), a.err + a.scale * d)


def times(a: Fx, c: float) -> Fx:
    """``a * c`` for a constant: the scale takes it, the integer is unchanged (and exact)."""
    if c == 0:
        return Fx("0", a.scale, 0, 0, 0.0)
    if c > 0:
        return Fx(a.code, a.scale * c, a.lo, a.hi, a.err * c)
    return Fx(f"(-{a.code})", a.scale * -c, -a.hi, -a.lo, a.err * -c)


def rescale(a: Fx, scale: float, what: str) -> Fx:
    """``a`` in units of ``scale``: exact when the ratio is an integer, else by a rational ratio."""
    r = a.scale / scale
    if math.isclose(r, 1.0, rel_tol=1e-12):
        return a
    if math.isclose(r, round(r), rel_tol=1e-12) and round(r) != 0:
        k = int(round(r))
        return Fx(f"({a.code} * {k})", scale, min(a.lo * k, a.hi * k), max(a.lo * k, a.hi * k),
                  a.err).fits(what)
    span = max(abs(a.lo), abs(a.hi), 1)
    for q in (16384, 8192, 4096, 2048, 1024, 512, 256, 128, 64, 32, 16, 8, 4, 2, 1):
        p = round(r * q)
        if p != 0 and span * abs(p) <= INT_MAX:  # the product (a * p) fits before the division
            lo, hi = sorted((math.floor(a.lo * p / q), math.ceil(a.hi * p / q)))
            return Fx(f"({a.code} * {p} / {q})", scale, lo, hi,
                      a.err + scale + span * abs(a.scale - p / q * scale)).fits(what)
    if r < 1:  # divide first, then multiply: a coarser result, one unit of a / q of error more
        for q in (2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384):
            p = round(r * q)
            if p != 0 and (span // q + 1) * abs(p) <= INT_MAX:
                lo, hi = sorted((math.floor(a.lo / q) * p, math.ceil(a.hi / q) * p))
                return Fx(f"({a.code} / {q} * {p})", scale, lo, hi,
                          a.err + scale * abs(p) + span * abs(a.scale - p / q * scale)).fits(what)
    raise Overflow(f"{what}: no 16-bit product rescales {span} units by {r:g}")


def common(values, what: str):
    """Numbers (floats and Fx) in one scale: the finest run-time one, made finer still by powers of
    2 (up to 256 times) while that makes a constant exact; the coarsest where a finer one cannot
    hold them all in 16 bits. Returns (each as an Fx, the scale, the largest error)."""
    fxs = [v for v in values if isinstance(v, Fx)]
    base = min((f.scale for f in fxs), default=1.0)
    floor = max((f.err for f in fxs), default=0.0)
    best = None
    for k in range(9):
        scale = base / 2 ** k
        try:
            parts = [rescale(v, scale, what) if isinstance(v, Fx) else _const(v, scale, what) for v in values]
        except Overflow:
            break
        err = max(p.err for p in parts)
        if best is None or err < best[2]:
            best = (parts, scale, err)
        if err <= floor:
            break
    if best is None:  # even the finest run-time scale overflows: the coarsest, with its rounding
        if not fxs:
            raise Overflow(f"{what}: the constants {', '.join(f'{v:g}' for v in values)} have no common 16-bit form")
        scale = max(f.scale for f in fxs)
        parts = [rescale(v, scale, what) if isinstance(v, Fx) else _const(v, scale, what) for v in values]
        best = (parts, scale, max(p.err for p in parts))
    return best


def _const(c: float, scale: float, what: str) -> Fx:
    if not math.isfinite(c):
        raise Overflow(f"{what}: the constant {c} has no 16-bit form")
    k = const_int(c, scale, what)
    return Fx(str(k), scale, k, k, abs(c - k * scale))


__all__ = ["INT_MIN", "INT_MAX", "MM", "BINARY_ANGLE", "CENTISECOND", "COUNT", "UNIT_SPEED", "UNIT_ANGULAR", "TRIG",
           "Overflow", "Fx", "const_int", "add", "halve", "times", "rescale", "common"]
