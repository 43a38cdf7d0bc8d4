"""Plan step 5's drive as Aseba: each state's v and w in the VM's units (0.1 mm/s, mrad/s; fixed.py),
with its worst-case error against exact arithmetic, and the limits' clamps where a proved bound can
pass them. States that drive alike share one branch, so that the program fits the Thymio."""
from __future__ import annotations

import math

from ..backends.plan import TickPlan
from . import fixed as X
from .expressions import Emitter, NotCompiled
from .fixed import Fx, Overflow


def among(var: str, indices) -> str:
    """``var`` is one of ``indices``, as ranges: 2 <= s0 and s0 <= 10 rather than nine comparisons."""
    runs: list[list[int]] = []
    for i in sorted(indices):
        if runs and runs[-1][1] == i - 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    return " or ".join(f"{var} == {a}" if a == b else f"({var} >= {a} and {var} <= {b})" for a, b in runs)


def _out(em: Emitter, tree, unit: float, what: str, label: str, si: str, limit: float) -> tuple[str, float, int]:
    """A drive as an integer in ``unit`` (0.1 mm/s, mrad/s): its code, its worst-case error in real units,
    and the largest magnitude the integer can take."""
    value = em.number(tree, what)
    if isinstance(value, float):
        k = X.const_int(value, unit, what) if math.isfinite(value) else None
        if k is None:
            raise NotCompiled(f"{what}: the drive is the constant {value}, which no motor command is")
        if k == 0 and value != 0:  # a creep that rounds to no motion is a different behaviour, not an error bound
            raise NotCompiled(f"{what}: the drive {value:g} {si} is 0 in the VM's units of {label}, "
                              f"so the robot would not move at all; make it at least {unit / 2:g} {si}, or 0")
        return str(k), abs(value - k * unit), abs(k)
    try:
        out = X.rescale(value, unit, what)
    except Overflow:
        c = math.ceil(limit / value.scale) if math.isfinite(limit) else None
        if c is None or c >= max(abs(value.lo), abs(value.hi)):
            raise Overflow(f"{what}: it can reach {value.lo * value.scale:g} to {value.hi * value.scale:g} {si}, which "
                           f"has no 16-bit form in units of {label}; give the machine limits "
                           f"(limits: {{{what[-1]}: ...}}), or bounds to the variables it reads") from None
        # beyond the limit the drive is clamped to it (plan step 5): clamp first, in its own units, so
        # that the rescale fits (a variable's +-16383 units times a gain outgrow 16 bits)
        held = em.temp()
        em.pre += [f"{held}[0] = {value.code}", f"if {held}[0] > {c} then", f"    {held}[0] = {c}",
                   f"elseif {held}[0] < -{c} then", f"    {held}[0] = -{c}", "end"]
        out = X.rescale(Fx(f"{held}[0]", value.scale, max(value.lo, -c), min(value.hi, c), value.err), unit, what)
    return out.code, out.err + unit / 2, max(abs(out.lo), abs(out.hi))


def drive(plan: TickPlan, em: Emitter):
    """Plan step 5: the current state's drive, in 0.1 mm/s and mrad/s. States that drive alike share one
    branch, and the largest group of constant drives is the ``else`` (the program must fit the VM).
    Also the largest |v| and |w| any state commands."""
    groups: dict = {}
    errors, top = {}, [0, 0]
    for st in plan.states:
        em.pre = []
        v, ev, tv = _out(em, st.v, X.UNIT_SPEED, f"{st.name}.v", "0.1 mm/s", "m/s", plan.limits[0])
        w, ew, tw = _out(em, st.w, X.UNIT_ANGULAR, f"{st.name}.w", "1 mrad/s", "rad/s", plan.limits[1])
        groups.setdefault((tuple(em.pre), v, w), []).append(st)
        errors[st.name] = (ev, ew)
        top = [max(top[0], tv), max(top[1], tw)]
    plain = [key for key in groups if not key[0]]
    last = max(plain, key=lambda key: len(groups[key])) if plain else None
    out = []
    for key, states in groups.items():
        if key == last:
            continue
        pre, v, w = key
        names = ", ".join(st.name for st in states)
        out += [f"    {'if' if not out else 'elseif'} {among('st', [st.index for st in states])} then  # {names}",
                *[f"        {line}" for line in pre], f"        v = {v}", f"        w = {w}"]
    if last is not None:
        names = ", ".join(st.name for st in groups[last])
        body = [f"v = {last[1]}", f"w = {last[2]}"]
        out += ([f"    else  # {names}"] + [f"        {line}" for line in body] + ["    end"] if out
                else [f"    {line}  # {names}" for line in body])
    else:
        out.append("    end")
    return out, errors, top


def limits(plan: TickPlan, top) -> tuple[list[str], list[int]]:
    """The limits' clamps, where some state's drive can pass them; and the largest |v|, |w| after them."""
    out, after = [], list(top)
    for i, (name, limit, unit) in enumerate((("v", plan.limits[0], X.UNIT_SPEED),
                                             ("w", plan.limits[1], X.UNIT_ANGULAR))):
        if math.isfinite(limit) and limit / unit < X.INT_MAX:
            k = int(math.floor(limit / unit))
            if top[i] > k:
                out += [f"    if {name} > {k} then", f"        {name} = {k}", f"    elseif {name} < -{k} then",
                        f"        {name} = -{k}", "    end"]
                after[i] = k
    return out, after


__all__ = ["among", "drive", "limits"]
