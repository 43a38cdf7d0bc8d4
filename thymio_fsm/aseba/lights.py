"""Plan step 5's LEDs, and the sounds that effects play, as Aseba (docs/aseba.md, "LEDs and sounds").

- ``led[]`` holds the machine's LED row (lang/outputs.py) as the robot shows it: each intensity
  rounded down and held to 0..32. The test mode reports it in ``dec``, so the VM is checked LED
  for LED against the reference.
- A state whose intensities are all constants sets its slots, and calls its groups' natives,
  when it becomes the state shown (``lit``): its values never change while it is current. The
  constants are a table in variable memory (``lt``, a row per state, -1 where the state leaves an
  LED as it is), read by one loop: code for each state's LEDs would not fit the Thymio's bytecode
  (square_lit's 12 lit states did not).
- A state with an intensity of run-time values (``leds: {top: [0, "pulse", 0]}``) computes it on
  every tick it is current and calls the natives of the groups it sets, as the firmware does.
- An LED the current state does not set keeps its value. On the first tick every LED is 0 and
  every group the machine lights is switched off.
- ``sound system N`` is ``call sound.system(N)``, ``tone F D`` is ``call sound.freq(F, D x 60)``;
  ``snd`` keeps the tick's last sound [kind: 0 none, 1 system, 2 tone; N or F; D in 1/60 s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..backends.plan import Sound, TickPlan
from ..lang.outputs import LED_ASEBA, LED_GROUPS, LED_MAX, LED_OFFSET, N_LEDS
from . import fixed as X
from .expressions import Emitter, NotCompiled

# the LED natives of each group of the row: (native, first slot, size)
LED_CALLS = tuple((LED_ASEBA[g], LED_OFFSET[g], n) for g, n in LED_GROUPS.items())


@dataclass
class Lights:
    """Each state's LEDs: ``constant`` {state index: {slot: 0..32}}; ``computed`` {state index:
    (statements, the slots they set)}; ``used``, every slot some state sets."""

    constant: dict = field(default_factory=dict)
    computed: dict = field(default_factory=dict)
    used: set = field(default_factory=set)
    notes: list = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.used)

    def words(self, n_states: int) -> list[str]:
        if not self:
            return []
        out = [f"var led[{N_LEDS}]  # the LED row as shown, 0..32", "var lit = -1  # the state whose constant LEDs are shown"]
        cols = self.columns()
        if cols:
            table = [self.constant.get(i, {}).get(slot, -1) for i in range(n_states) for slot in cols]
            out += [f"var ls[{len(cols)}] = [{', '.join(map(str, cols))}]  # the slots the constant LEDs set",
                    f"var lt[{len(table)}] = [{', '.join(map(str, table))}]  # per state: each one's value, -1 kept",
                    "var lj = 0"]
        return out

    def columns(self) -> list[int]:
        """The slots some state's constant LEDs set, in order: the table's columns."""
        return sorted({slot for shown in self.constant.values() for slot in shown})


def plan_lights(plan: TickPlan, em: Emitter) -> Lights:
    """The LEDs of every state, computed in fixed point where they are not constants."""
    out = Lights()
    for st in plan.states:
        if not st.leds:
            continue
        values = {}
        for slot, tree in st.leds:
            em.pre = []
            value = em.number(tree, f"{st.name}.leds")
            values[slot] = (value, list(em.pre))
        out.used |= set(values)
        for slot, (v, _) in values.items():
            if isinstance(v, float) and not math.isfinite(v):
                raise NotCompiled(f"{st.name}.leds: intensity {slot} is the constant {v}, which is a fault on every "
                                  "backend (docs/language.md); give it a number")
        if all(isinstance(v, float) for v, _ in values.values()):
            out.constant[st.index] = {slot: _shown(v) for slot, (v, _) in values.items()}
            continue
        lines = []
        for slot, (value, pre) in values.items():
            if isinstance(value, float):
                lines.append(f"led[{slot}] = {_shown(value)}")
                continue
            whole = X.rescale(value, 1.0, f"{st.name}.leds")  # truncated toward 0: the floor of what is >= 0
            lines += pre + [f"led[{slot}] = {whole.code}"]
            if whole.lo < 0:
                lines += [f"if led[{slot}] < 0 then", f"    led[{slot}] = 0", "end"]
            if whole.hi > LED_MAX:
                lines += [f"if led[{slot}] > {LED_MAX} then", f"    led[{slot}] = {LED_MAX}", "end"]
            if whole.err >= 1e-9:
                out.notes.append(f"{st.name}.leds[{slot}]: an intensity within {whole.err:.3g} of exact arithmetic, "
                                 "so within 1 of the reference's where it is that near a whole number")
        out.computed[st.index] = (lines, set(values))
    return out


def _shown(value: float) -> int:
    if math.isnan(value):
        return 0
    return 0 if value <= 0 else LED_MAX if value >= LED_MAX else int(value)


def _calls(slots, ind: str) -> list[str]:
    return [f"{ind}call {native}({', '.join(f'led[{at + k}]' for k in range(n))})"
            for native, at, n in LED_CALLS if any(at <= s < at + n for s in slots)]


def emit_lights(plan: TickPlan, lights: Lights) -> list[str]:
    """Plan step 5, the LEDs of the state now current (``st``)."""
    if not lights:
        return []
    out = []
    cols = lights.columns()
    if cols:
        u = len(cols)
        out += ["    if st != lit then  # constant LEDs, from the table (a state without any has a row of -1)",
                "        lit = st", f"        for i in 0:{u - 1} do", f"            lj = lt[st * {u} + i]",
                "            if lj >= 0 then", "                led[ls[i]] = lj", "            end", "        end",
                *_calls(cols, "        "), "    end"]
    for index, (lines, slots) in lights.computed.items():
        out += [f"    if st == {index} then  # {plan.states[index].name}: LEDs of run-time values, each tick",
                *[f"        {line}" for line in lines], *_calls(slots, "        "), "        lit = -1", "    end"]
    return out


def dark(lights: Lights, ind: str) -> list[str]:
    """The first tick: every LED 0, and every group the machine lights switched off."""
    if not lights:
        return []
    return [f"{ind}lit = -1", f"{ind}for i in 0:{N_LEDS - 1} do", f"{ind}    led[i] = 0", f"{ind}end",
            *_calls(lights.used, ind)]


def sound(e: Sound, ind: str, report: bool) -> list[str]:
    """The native an effect's sound calls; with ``report``, ``snd`` keeps it for the test mode."""
    if e.kind == "system":
        out = [f"{ind}call sound.system({int(e.value)})"]
        kept = (1, int(e.value), 0)
    else:
        d = max(1, min(X.INT_MAX, round(e.duration * 60)))
        out = [f"{ind}call sound.freq({int(round(e.value))}, {d})"]
        kept = (2, int(round(e.value)), d)
    return out + ([f"{ind}snd = [{', '.join(map(str, kept))}]"] if report else [])


__all__ = ["LED_CALLS", "Lights", "plan_lights", "emit_lights", "dark", "sound"]
