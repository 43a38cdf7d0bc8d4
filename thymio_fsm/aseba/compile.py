"""A machine's tick plan as an Aseba program for the Thymio's virtual machine.

The program runs the plan's steps (thymio_fsm/backends/plan.py) in 16-bit fixed point
(fixed.py, expressions.py): the colour of each reading, the rows of the current state in order
(debounced where they wait), the firing's snapshots (do, exit, entry), the every-tick snapshots
and the drive, clamped to the limits.

This first form is the **test mode** the conformance harness drives (thymio_fsm/aseba/vm.py):
each observation arrives as the event ``obs`` [dt and t in 10 ms (t saturating at 327.67 s), the
readings, x and y in mm, yaw in binary angle units], and the program answers with the event ``dec`` [state index, fired row
number or -1, v in 0.1 mm/s, w in mrad/s]. The program that runs on the robot by itself, with its own
odometry at the motor event's rate, is the next step (docs/aseba.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from xml.sax.saxutils import escape

from ..backends.plan import UNKNOWN, Sound, TickPlan, is_write, lower
from ..lang import tree as T
from ..errors import DefinitionError, Location, Problem
from ..lang.spec import MachineSpec
from . import fixed as X
from .expressions import Emitter, NotCompiled
from .fixed import Overflow
from ..lang.outputs import N_LEDS
from .drive import among, drive, limits
from .lights import dark, emit_lights, plan_lights, sound
from .memory import layout, write

USER_WORDS = 620  # EPFL's Thymio II description: words of user variables


@dataclass
class Program:
    """The compiled program: its source (an .aesl document), and what the compiler proved."""

    source: str  # the .aesl document (the code XML-escaped inside it)
    code: str  # the Aseba code itself
    words: int  # user variable words
    notes: list[str] = field(default_factory=list)  # each threshold's quantisation
    drive_error: dict = field(default_factory=dict)  # state -> (v error m/s, w error rad/s), worst case
    sensors: tuple = ()
    states: tuple = ()  # the state names, by the index the program reports
    labels: tuple = ()  # the transition labels, by the row number the program reports
    inputs: tuple = ()  # the machine's other inputs' names, in the order the program takes and reports them


@dataclass
class Tick:
    """The part of a program every mode shares: the variables and the tick itself (plan steps 1-5),
    which reads ``dt``, ``tt``, ``r[]``, ``x``, ``y`` and ``yaw`` and leaves the command in ``v``, ``w``."""

    plan: TickPlan
    decl: list[str]
    body: list[str]  # the tick's statements, indented for an event handler
    subs: list[str]  # its subroutines
    notes: list[str]
    drive_error: dict
    top: tuple = (X.INT_MAX, X.INT_MAX)  # the largest |v| (0.1 mm/s) and |w| (mrad/s) the tick leaves
    lit: bool = False  # whether it keeps the LED row led[] (lights.py)


def compile_tick(spec: MachineSpec) -> Tick:
    """The tick of a machine in 16-bit fixed point, or DefinitionError at the construct that has no form."""
    plan = lower(spec)
    try:
        slots = layout(spec, plan.writes, lambda slots: Emitter(spec.sensors, slots))
        em = Emitter(spec.sensors, slots)
        em.counts, em.reports_sound = _reads_entries(plan), spec.plays_sounds
        lights = plan_lights(plan, em)
        rows = _rows(plan, em)
        every = _every_tick(plan, em)
        drives, errors, top = drive(plan, em)
        first_entry = _effects(em, plan.states[plan.initial].entry, "        ")
    except Overflow as exc:
        where = getattr(exc, "loc", None) or _where(spec, str(exc))
        raise DefinitionError([Problem(where, f"cannot compile to Aseba: {exc}")]) from None
    m, n_in = len(slots), len(spec.inputs)
    n, s, h = len(spec.sensors), max(1, len(spec.snapshots)), max(1, plan.n_slots)
    decl = [f"var st = {plan.initial}", "var s0 = 0", "var started = 0", "var tis = 0", "var kis = 0",
            "var f = -1", "var ok = 0", f"var r[{n}]", f"var g[{n}]", "var p[2]  # x, y (mm)", "var yaw = 0",
            "var dt = 0", "var tt = 0", f"var sx[{s}]", f"var sy[{s}]", f"var sa[{s}]",
            *([f"var st_t[{s}]"] if "st_t" in em.clocks else []),
            *([f"var age[{s}]"] if "age" in em.clocks else []), f"var held[{h}]", "var v = 0", "var w = 0",
            "var i = 0", "var k = 0", *lights.words(len(plan.states)),
            *([f"var mem[{m}]  # the variables: " + ", ".join(x.name for x in slots.values())] if m else []),
            *([f"var ent[{len(plan.states)}]  # entries(s)"] if em.counts else []),
            *([f"var inp[{n_in}]  # " + ", ".join(name for name, _ in spec.inputs)] if n_in else []),
            *(["var snd[3]  # the tick's last sound: kind, value, duration"] if spec.plays_sounds else [])] \
        + [f"var {name}[{size}]" for name, size in em.temps.items()]
    body = [f"    for i in 0:{n - 1} do", "        callsub classify", "    end"]
    body += ["    if started == 0 then  # plan step 2: every snapshot starts at the first pose",
             "        started = 1", "        dt = 0", "        tis = 0", "        kis = 0",
             f"        for i in 0:{s - 1} do", "            k = i", "            callsub snap", "        end",
             f"        for i in 0:{h - 1} do", "            held[i] = -1", "        end",
             *[f"        mem[{x.index}] = {x.initial}  # {x.name}" for x in slots.values()],
             *([f"        for i in 0:{len(plan.states) - 1} do", "            ent[i] = 0", "        end",
                f"        ent[{plan.initial}] = 1"] if em.counts else []),
             *dark(lights, "        "), *first_entry,
             "    else",
             f"        if tis > {X.INT_MAX} - dt then", f"            tis = {X.INT_MAX}", "        else",
             "            tis = tis + dt", "        end",
             f"        if kis < {X.INT_MAX} then", "            kis = kis + 1", "        end",
             *(_ages(s) if "age" in em.clocks else []), "    end", "    f = -1", "    s0 = st"]
    if spec.plays_sounds:
        body.insert(0, "    snd = [0, 0, 0]")
    clamps, top = limits(plan, top)
    body += rows + every + drives + clamps + emit_lights(plan, lights)
    subs = ["sub snap  # the pose into snapshot k", "    sx[k] = p[0]", "    sy[k] = p[1]", "    sa[k] = yaw",
            *(["    st_t[k] = tt"] if "st_t" in em.clocks else []), *(["    age[k] = 0"] if "age" in em.clocks else []),
            "", "sub enter  # a state's clocks restart", "    tis = 0",
            "    kis = 0", "", *_classify(plan, n)]
    notes = em.notes + [x.note() for x in slots.values()] + lights.notes
    return Tick(plan, decl, body, subs, notes, errors, tuple(top), bool(lights))


def _ages(s: int) -> list[str]:
    return [f"        for i in 0:{s - 1} do  # each snapshot's age, t - s.t (saturating as tis does)",
            f"            if age[i] > {X.INT_MAX} - dt then", f"                age[i] = {X.INT_MAX}", "            else",
            "                age[i] = age[i] + dt", "            end", "        end"]


def words_of(spec: MachineSpec, decl: list[str]) -> int:
    """The variable words a program declares; DefinitionError with the numbers when the Thymio lacks them."""
    words = sum(_size(d) for d in decl)
    if words > USER_WORDS:
        raise DefinitionError([Problem(Location(spec.path, 1, 1), f"the program needs {words} words of variables, "
                                                                  f"more than the Thymio's {USER_WORDS}")])
    return words


def aesl(code: str, events: list[tuple[str, int]]) -> str:
    """An .aesl document (what Aseba Studio and Thymio Suite open) of one Thymio's code and its events."""
    return "\n".join(["<!DOCTYPE aseba-source-code>", "<network>",
                      *[f'<event size="{size}" name="{name}"/>' for name, size in events],
                      '<node nodeId="1" name="thymio-II">', escape(code), "</node>", "</network>", ""])


def compile_machine(spec: MachineSpec) -> Program:
    """The test-mode program of a machine (obs in, dec out), or DefinitionError at the construct that has no form."""
    tick = compile_tick(spec)
    plan, n = tick.plan, len(spec.sensors)
    words = words_of(spec, tick.decl)
    body = ["onevent obs", "    dt = event.args[0]", "    tt = event.args[1]"]
    body += [f"    r[{i}] = event.args[{2 + i}]" for i in range(n)]
    body += [f"    p[0] = event.args[{2 + n}]", f"    p[1] = event.args[{3 + n}]", f"    yaw = event.args[{4 + n}]"]
    body += [f"    inp[{k}] = event.args[{5 + n + k}]  # {name}" for k, (name, _) in enumerate(spec.inputs)]
    out = ["st", "f", "v", "w", *dec_outputs(spec, tick)]
    body += tick.body + [f"    emit dec [{', '.join(out)}]", "", *tick.subs]
    code = "\n".join([f"# {spec.name}: compiled by thymio-fsm from {spec.path} (test mode: obs in, dec out)",
                      "# states: " + ", ".join(f"{i} {st.name}" for i, st in enumerate(plan.states)),
                      *tick.decl, "", *body])
    source = aesl(code, [("obs", n + 5 + len(spec.inputs)), ("dec", len(out))])
    return Program(source, code, words, tick.notes, tick.drive_error, tuple(spec.sensors), plan.names,
                   tuple(plan.labels), tuple(name for name, _ in spec.inputs))


def dec_outputs(spec: MachineSpec, tick: Tick) -> list[str]:
    """What the test mode's ``dec`` reports after [st, f, v, w]: the LED row (lights.py) where the
    machine lights LEDs, then the tick's sound where it plays any."""
    return ([f"led[{k}]" for k in range(N_LEDS)] if tick.lit else []) + \
        (["snd[0]", "snd[1]", "snd[2]"] if spec.plays_sounds else [])


def _where(spec: MachineSpec, message: str) -> Location:
    """The place of the construct a message names first ('a->b: ...' a transition, 'state.v: ...' a drive)."""
    head = message.split(":", 1)[0]
    if head.startswith("var ") and head[4:] in spec.vars:
        return spec.vars[head[4:]].loc
    for tr in spec.all_transitions():
        if tr.label == head:
            return tr.loc
    state = head.rsplit(".", 1)[0]
    if state in spec.states:
        return spec.states[state].loc
    return Location(spec.path, 1, 1)


def _size(decl: str) -> int:
    name = decl.split()[1]
    return int(name[name.index("[") + 1:name.index("]")]) if "[" in name else 1


def _classify(plan: TickPlan, n: int) -> list[str]:
    """Plan step 1: each reading's colour, from the colour table's runs (UNKNOWN is -1)."""
    runs, table = [], plan.colour_table
    for r in range(1024):
        if runs and runs[-1][1] == table[r]:
            runs[-1][0] = r
        else:
            runs.append([r, table[r]])
    out = ["sub classify  # reading r[i] -> colour g[i] (-1: none within tolerance)"]
    if len(runs) == 1:  # one colour for every reading (a machine with no colours: none)
        return out + [f"    g[i] = {runs[0][1] if runs[0][1] != UNKNOWN else -1}"]
    for k, (hi, colour) in enumerate(runs):
        word = "if" if k == 0 else "elseif"
        if k == len(runs) - 1:
            out += ["    else", f"        g[i] = {colour if colour != UNKNOWN else -1}"]
        else:
            out += [f"    {word} r[i] <= {hi} then", f"        g[i] = {colour if colour != UNKNOWN else -1}"]
    return out + ["    end"]


def _effects(em: Emitter, effects, ind: str) -> list[str]:
    """A plan's effects in order, each seeing the ones before it: a snapshot is one subroutine call
    (``sub snap``: the pose into snapshot k); a Write, its value into the variable (memory.py); a
    sound, the native that plays it (the last one a tick calls is what plays)."""
    out = []
    for e in effects:
        if type(e) is Sound:
            out += sound(e, ind, em.reports_sound)
        elif is_write(e):
            out += write(em, e, em.memory[e.index], ind)
        else:
            out.append(f"{ind}k = {e}\n{ind}callsub snap")
    return out


def _reads_entries(plan: TickPlan) -> bool:
    """Whether any tree of the plan reads entries(s): only then does the program count them."""
    trees = [row.guard for st in plan.states for row in st.rows] + [w.value for w in plan.writes]
    trees += [t for st in plan.states for t in (st.v, st.w, *(tree for _, tree in st.leds))]
    return any(isinstance(n, T.Entries) for tree in trees for n in T.walk(tree))


def _fire(plan: TickPlan, em: Emitter, effects, dest: int, number: int, label: str, ind: str) -> list[str]:
    to = plan.states[dest]
    count = ([f"{ind}if ent[{dest}] < {X.INT_MAX} then", f"{ind}    ent[{dest}] = ent[{dest}] + 1", f"{ind}end"]
             if em.counts else [])
    return ([f"{ind}f = {number}  # {label}"] + _effects(em, effects, ind) + [f"{ind}st = {dest}", f"{ind}callsub enter"]
            + [f"{ind}held[{k}] = -1" for k in to.slots] + count + _effects(em, to.entry, ind))


def _guard(em: Emitter, row) -> tuple[str, list[str]]:
    """A row's condition and the statements it needs first."""
    em.pre = []
    cond = em.condition(row.guard, row.label)
    return cond, em.pre


def _row(plan: TickPlan, em: Emitter, st, row, ind: str, where: str = "", guard=None) -> list[str]:
    """One row: its guard (and the statements it needs first), its debounce, its firing."""
    cond, pre = guard if guard is not None else _guard(em, row)
    pre = list(pre)  # the firing's own writes compile into em.pre after it
    effects, dest = plan.fires(st, row)
    fire = _fire(plan, em, effects, dest, row.number, row.label, ind + "    " * (2 if pre or row.wait else 1))
    if row.wait is None and not pre:
        return [f"{ind}if f == -1{where} and ({cond}) then", *fire, f"{ind}end"]
    i2 = ind + "    "
    out = [f"{ind}if f == -1{where} then", *[f"{i2}{line}" for line in pre]]
    if row.wait is None:
        return out + [f"{i2}if {cond} then", *fire, f"{i2}end", f"{ind}end"]
    out += [f"{i2}ok = 0", f"{i2}if {cond} then", *_held(row, i2 + "    "), f"{i2}else",
            f"{i2}    held[{row.wait.slot}] = -1", f"{i2}end", f"{i2}if ok == 1 then", *fire, f"{i2}end", f"{ind}end"]
    return out


def _shared(plan: TickPlan):
    """The rows every state of a group has alike ('always' rows without a debounce or exit snapshots):
    label -> (the states that have it, a row, its state), emitted once before the states' own rows."""
    seen: dict = {}
    for st in plan.states:
        for row in st.rows:
            if row.wait is None:
                key = (row.label, plan.fires(st, row))
                seen.setdefault(key, []).append((st, row))
    return {key: group for key, group in seen.items() if len(group) > 1}


def _rows(plan: TickPlan, em: Emitter) -> list[str]:
    """Plan step 3: the rows of the state the tick began in, in order; the first that holds fires.
    A row many states share (an 'always' row) is one block, tested first, as it is first in each."""
    out, done = [], set()
    shared = _shared(plan)
    for group in shared.values():
        states = [st.index for st, _ in group]
        if any(st.rows[0:len(st.rows)] and st.rows.index(row) != 0 for st, row in group):
            continue  # only a row that is first in every state it is in keeps its order this way
        where = f" and ({among('s0', states)})"
        st, row = group[0]
        out += _row(plan, em, st, row, "    ", where)
        done |= {(s.index, r.number) for s, r in group}
    for st in plan.states:
        rows = [row for row in st.rows if (st.index, row.number) not in done]
        if not rows:
            continue
        out.append(f"    if s0 == {st.index} then  # {st.name}")
        out += _chained(plan, em, st, rows, "        ")
        out.append("    end")
    return out


def _chained(plan: TickPlan, em: Emitter, st, rows, ind: str) -> list[str]:
    """A state's rows in order; a run of rows with no debounce and no statements before their
    guard is one if/elseif chain under a single ``f == -1`` test (the program must fit the VM)."""
    out, chain = [], []

    def flush():
        if not chain:
            return
        out.append(f"{ind}if f == -1 then")
        for i, (cond, row) in enumerate(chain):
            effects, dest = plan.fires(st, row)
            out.append(f"{ind}    {'if' if i == 0 else 'elseif'} {cond} then")
            out.extend(_fire(plan, em, effects, dest, row.number, row.label, ind + "        "))
        out.extend([f"{ind}    end", f"{ind}end"])
        chain.clear()
    for row in rows:
        cond, pre = _guard(em, row)
        if row.wait is None and not pre:
            chain.append((cond, row))
        else:
            flush()
            out += _row(plan, em, st, row, ind, guard=(cond, pre))
    flush()
    return out


def _held(row, ind: str) -> list[str]:
    """A debounced row's counter: ticks held in a row, or 10 ms units since it began to hold."""
    k = row.wait.slot
    if row.wait.unit == "ticks":
        need = int(row.wait.need)
        step = [f"{ind}if held[{k}] == -1 then", f"{ind}    held[{k}] = 1",
                f"{ind}elseif held[{k}] < {X.INT_MAX} then", f"{ind}    held[{k}] = held[{k}] + 1", f"{ind}end"]
    else:
        need = math.ceil(row.wait.need / X.CENTISECOND)
        if need > X.INT_MAX:
            raise NotCompiled(f"{row.label}: a debounce of {row.wait.need:g} s is more than 327 s, the VM's "
                              "longest in 10 ms units")
        step = [f"{ind}if held[{k}] == -1 then", f"{ind}    held[{k}] = 0",
                f"{ind}elseif held[{k}] > {X.INT_MAX} - dt then", f"{ind}    held[{k}] = {X.INT_MAX}",
                f"{ind}else", f"{ind}    held[{k}] = held[{k}] + dt", f"{ind}end"]
    return step + [f"{ind}if held[{k}] >= {need} then", f"{ind}    ok = 1", f"{ind}end"]


def _every_tick(plan: TickPlan, em: Emitter) -> list[str]:
    out = []
    for st in plan.states:
        if st.every_tick:
            out += [f"    if st == {st.index} then", *_effects(em, st.every_tick, "        "), "    end"]
    return out


__all__ = ["USER_WORDS", "Program", "Tick", "compile_tick", "compile_machine", "words_of", "aesl"]
