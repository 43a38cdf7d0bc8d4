"""The machine's variables (``vars:``) on the VM: each one an integer ``mem[i]`` in a scale chosen at
compile time so that every write to it is exact, within a range proved to fit 16 bits.

- **The scale** starts at its dimension's unit (fixed.py: mm, binary angles, 10 ms, 0.1 mm/s,
  mrad/s; a plain number, a reading or a tick count in units of 1), and is made finer, by powers
  of 2 (at most 256 times), until the initial value and every write is a whole number of it:
  ``set black_level = (raw(left) + raw(right)) / 2 + 150`` keeps black_level in halves. A write
  that no such scale makes exact (a muldiv's quotient, a constant like 0.1 rad) is refused at its
  place, because a variable that drifts by rounding would let the VM decide otherwise than the
  reference, tick after tick.
- **The range** is the declared bounds (the writes already hold them, plan.py), in the scale's
  units. A variable without bounds is held within +-16383 of its units (so that the sum of two
  still fits 16 bits), saturating there; the reference has no such limit, so the compiler says
  so in its notes, and a machine that needs more declares its bounds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..lang import dims as D
from . import fixed as X

IMPLICIT = 16383  # an undeclared variable's range on the VM, in its units: the sum of two still fits
FINEST = 8  # a scale at most 2 ** FINEST times finer than its dimension's unit

UNIT_OF = {D.LENGTH: X.MM, D.ANGLE: X.BINARY_ANGLE, D.TIME: X.CENTISECOND, D.SPEED: X.UNIT_SPEED,
           D.ANGULAR: X.UNIT_ANGULAR}


@dataclass(frozen=True)
class Slot:
    """Variable ``index`` on the VM: ``mem[index] * scale`` is its value, in ``[lo, hi]``."""

    name: str
    index: int
    scale: float
    lo: int
    hi: int
    initial: int
    declared: bool  # whether the range is the variable's own bounds (else IMPLICIT, saturating)

    def fx(self) -> X.Fx:
        return X.Fx(f"mem[{self.index}]", self.scale, self.lo, self.hi)

    def note(self) -> str:
        how = "its bounds" if self.declared else "no bounds declared: held there, saturating"
        return (f"var {self.name}: units of {self.scale:.6g}, {self.lo * self.scale:g} to {self.hi * self.scale:g} "
                f"({how}), every write exact")


def unit_of(dimension) -> float:
    return UNIT_OF.get(dimension, X.COUNT)


def exact_shift(value: float, unit: float) -> int | None:
    """The least k <= FINEST for which ``value`` is a whole number of ``unit / 2 ** k``, or None."""
    for k in range(FINEST + 1):
        q = value / (unit / 2 ** k)
        if math.isfinite(q) and abs(q - round(q)) <= 1e-9 * max(1.0, abs(q)):
            return k
    return None


def shift_of(fx: X.Fx, unit: float) -> int | None:
    """The k for which an exact quantity's scale is ``unit / 2 ** k`` or a whole multiple of it
    (k <= FINEST), so that it rescales to that scale exactly; None when it is not exact."""
    if fx.err != 0:
        return None
    for k in range(FINEST + 1):
        r = fx.scale / (unit / 2 ** k)
        if r >= 1 - 1e-12 and math.isclose(r, round(r), rel_tol=1e-12):
            return k
    return None


def slot(name: str, index: int, spec_var, shift: int) -> Slot:
    """Variable ``index`` in units of its dimension's unit over ``2 ** shift``; Overflow when its
    bounds or its initial value do not fit 16 bits there."""
    scale = unit_of(spec_var.dimension) / 2 ** shift
    declared = spec_var.low is not None or spec_var.high is not None
    lo = -IMPLICIT if spec_var.low is None else math.ceil(spec_var.low / scale - 1e-9)
    hi = IMPLICIT if spec_var.high is None else math.floor(spec_var.high / scale + 1e-9)
    if lo < X.INT_MIN or hi > X.INT_MAX:
        raise X.Overflow(f"var {name}: its bounds {spec_var.low:g} to {spec_var.high:g} are {lo} to {hi} in units of "
                         f"{scale:.6g}, outside the VM's 16 bits; narrow them")
    initial = X.const_int(spec_var.value, scale, f"var {name}")
    if not lo <= initial <= hi:
        raise X.Overflow(f"var {name}: its initial value {spec_var.value:g} is outside the {lo * scale:g} to "
                         f"{hi * scale:g} it can hold on the VM; declare its bounds")
    return Slot(name, index, scale, lo, hi, initial, declared)


def layout(spec, writes, emitter) -> dict[int, Slot]:
    """Every variable's Slot: the scale in which its initial value and each of its ``writes``
    (plan.Write) is a whole number of units, found by refining until nothing changes (a write reads
    the variables' scales, so one refinement can call for another). ``emitter(slots)`` is an
    expressions.Emitter that reads the variables so. A write that no scale makes exact is left as
    it is here and refused where it is compiled (``write``)."""
    names = list(spec.vars)
    shifts = {}
    for i, name in enumerate(names):
        p = spec.vars[name]
        k = exact_shift(p.value, unit_of(p.dimension))
        if k is None:
            raise X.Overflow(f"var {name}: its initial value {p.value:g} is no whole number of "
                             f"{unit_of(p.dimension) / 2 ** FINEST:.6g}, the VM's finest units for it")
        shifts[i] = k
    slots = {i: slot(n, i, spec.vars[n], shifts[i]) for i, n in enumerate(names)}
    for _ in range(FINEST * max(1, len(names)) + 1):
        em, changed = emitter(slots), False
        for w in writes:
            em.pre = []
            try:
                value = em.number(w.value, f"var {w.name}")
            except X.Overflow as exc:
                raise WriteError(str(exc), w.loc) from None
            unit = unit_of(spec.vars[w.name].dimension)
            k = exact_shift(value, unit) if isinstance(value, float) else shift_of(value, unit)
            if k is not None and k > shifts[w.index]:
                try:
                    slots[w.index] = slot(w.name, w.index, spec.vars[w.name], k)
                except X.Overflow:
                    continue  # its bounds do not fit so fine a scale: the write is refused where it is compiled
                shifts[w.index], changed = k, True
        if not changed:
            break
    return slots


class WriteError(X.Overflow):
    """A write that has no exact form, at the action's place (``loc``)."""

    def __init__(self, message: str, loc):
        super().__init__(message)
        self.loc = loc


def write(em, w, s: Slot, ind: str) -> list[str]:
    """The statements of one Write (plan.py): its value in the variable's units, exactly, held
    within the variable's range; a WriteError at the action where it cannot be."""
    try:
        return _write(em, w, s, ind)
    except X.Overflow as exc:
        raise WriteError(str(exc), w.loc) from None


def _write(em, w, s: Slot, ind: str) -> list[str]:
    what = f"var {w.name}"
    em.pre = []
    value = em.number(w.value, what)
    if isinstance(value, float):
        k = X.const_int(value, s.scale, what) if math.isfinite(value) else None
        if k is None or abs(value - k * s.scale) > 1e-9 * max(1.0, abs(value)):
            raise X.Overflow(f"{what}: it is set to {value:g}, which is no whole number of its VM units "
                             f"({s.scale:.6g}), so it would round; write a value the units hold exactly")
        k = min(max(k, s.lo), s.hi)
        return [*[f"{ind}{line}" for line in em.pre], f"{ind}mem[{s.index}] = {k}"]
    if shift_of(value, s.scale) != 0:
        why = (f"its error is up to {value.err:.3g}" if value.err else
               f"it comes in units of {value.scale:.6g}, which are no whole number of the variable's {s.scale:.6g}")
        raise X.Overflow(f"{what}: a write to it is not exact on the VM ({why}); a variable that rounds drifts from "
                         "the reference tick after tick, so only exact writes compile: write it of readings, "
                         "counts, other variables and constants in whole or half units, without division by a "
                         "run-time quantity")
    out = X.rescale(value, s.scale, what)
    lines = [f"{ind}{line}" for line in em.pre]
    if out.lo >= s.lo and out.hi <= s.hi:
        return lines + [f"{ind}mem[{s.index}] = {out.code}"]
    # beyond the range the variable can hold (an undeclared one's +-16383 units): saturate there
    return lines + [f"{ind}mem[{s.index}] = {out.code}", f"{ind}if mem[{s.index}] > {s.hi} then",
                    f"{ind}    mem[{s.index}] = {s.hi}", f"{ind}elseif mem[{s.index}] < {s.lo} then",
                    f"{ind}    mem[{s.index}] = {s.lo}", f"{ind}end"]


__all__ = ["IMPLICIT", "FINEST", "Slot", "unit_of", "exact_shift", "shift_of", "slot", "layout", "write", "WriteError"]
