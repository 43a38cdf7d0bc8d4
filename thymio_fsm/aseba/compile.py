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

from ..backends.plan import UNKNOWN, Sound, TickPlan, lower
from ..lang import tree as T
from ..lang.outputs import LED_ASEBA, LED_GROUPS, LED_MAX, LED_OFFSET
from ..errors import DefinitionError, Location, Problem
from ..lang.spec import MachineSpec
from . import fixed as X
from .expressions import Emitter, NotCompiled
from .fixed import Overflow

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


def compile_tick(spec: MachineSpec) -> Tick:
    """The tick of a machine in 16-bit fixed point, or DefinitionError at the construct that has no form."""
    plan = lower(spec)
    if spec.vars:
        first = next(iter(spec.vars.values()))
        raise DefinitionError([Problem(first.loc, "cannot compile to Aseba: the machine's variables ('vars:') have "
                                                  "no Aseba form yet; run it tethered (thymio-fsm thymio) or in "
                                                  "the simulator")])
    lights = _constant_lights(spec, plan)
    if spec.inputs:
        raise DefinitionError([Problem(Location(spec.path, 1, 1), "cannot compile to Aseba: the machine's inputs "
                                                                  "besides the ground sensors (proximity, buttons, "
                                                                  "tap) have no Aseba form yet; run it tethered "
                                                                  "(thymio-fsm thymio) or in the simulator")])
    em = Emitter(spec.sensors)
    try:
        rows = _rows(plan, em)
        every = _every_tick(plan)
        drive, errors, top = _drive(plan, em)
        shine = _lights(plan, lights)
    except Overflow as exc:
        raise DefinitionError([Problem(_where(spec, str(exc)), f"cannot compile to Aseba: {exc}")]) from None
    n, s, h = len(spec.sensors), max(1, len(spec.snapshots)), max(1, plan.n_slots)
    decl = [f"var st = {plan.initial}", "var s0 = 0", "var started = 0", "var tis = 0", "var kis = 0",
            "var f = -1", "var ok = 0", f"var r[{n}]", f"var g[{n}]", "var p[2]  # x, y (mm)", "var yaw = 0",
            "var dt = 0", "var tt = 0", f"var sx[{s}]", f"var sy[{s}]", f"var sa[{s}]",
            *([f"var st_t[{s}]"] if "st_t" in em.clocks else []),
            *([f"var age[{s}]"] if "age" in em.clocks else []), f"var held[{h}]", "var v = 0", "var w = 0",
            "var i = 0", "var k = 0", *(["var lit = -1  # the state whose LEDs are shown"] if lights else [])] \
        + [f"var {name}[{size}]" for name, size in em.temps.items()]
    body = [f"    for i in 0:{n - 1} do", "        callsub classify", "    end"]
    body += ["    if started == 0 then  # plan step 2: every snapshot starts at the first pose",
             "        started = 1", "        dt = 0", "        tis = 0", "        kis = 0",
             f"        for i in 0:{s - 1} do", "            k = i", "            callsub snap", "        end",
             f"        for i in 0:{h - 1} do", "            held[i] = -1", "        end",
             *_dark(lights, "        "),
             *_snaps(_sounds(plan.states[plan.initial].entry), "        "),
             "    else",
             f"        if tis > {X.INT_MAX} - dt then", f"            tis = {X.INT_MAX}", "        else",
             "            tis = tis + dt", "        end",
             f"        if kis < {X.INT_MAX} then", "            kis = kis + 1", "        end",
             *(_ages(s) if "age" in em.clocks else []), "    end", "    f = -1", "    s0 = st"]
    limits, top = _limits(plan, top)
    body += rows + every + drive + limits + shine
    subs = ["sub snap  # the pose into snapshot k", "    sx[k] = p[0]", "    sy[k] = p[1]", "    sa[k] = yaw",
            *(["    st_t[k] = tt"] if "st_t" in em.clocks else []), *(["    age[k] = 0"] if "age" in em.clocks else []),
            "", "sub enter  # a state's clocks restart", "    tis = 0",
            "    kis = 0", "", *_classify(plan, n)]
    return Tick(plan, decl, body, subs, em.notes, errors, tuple(top))


def _ages(s: int) -> list[str]:
    return [f"        for i in 0:{s - 1} do  # each snapshot's age, t - s.t (saturating as tis does)",
            f"            if age[i] > {X.INT_MAX} - dt then", f"                age[i] = {X.INT_MAX}", "            else",
            "                age[i] = age[i] + dt", "            end", "        end"]


def _among(var: str, indices) -> str:
    """``var`` is one of ``indices``, as ranges: 2 <= s0 and s0 <= 10 rather than nine comparisons."""
    runs: list[list[int]] = []
    for i in sorted(indices):
        if runs and runs[-1][1] == i - 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    return " or ".join(f"{var} == {a}" if a == b else f"({var} >= {a} and {var} <= {b})" for a, b in runs)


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
    body += tick.body + ["    emit dec [st, f, v, w]", "", *tick.subs]
    code = "\n".join([f"# {spec.name}: compiled by thymio-fsm from {spec.path} (test mode: obs in, dec out)",
                      "# states: " + ", ".join(f"{i} {st.name}" for i, st in enumerate(plan.states)),
                      *tick.decl, "", *body])
    source = aesl(code, [("obs", n + 5), ("dec", 4)])
    return Program(source, code, words, tick.notes, tick.drive_error, tuple(spec.sensors), plan.names,
                   tuple(plan.labels))


def _where(spec: MachineSpec, message: str) -> Location:
    """The place of the construct a message names first ('a->b: ...' a transition, 'state.v: ...' a drive)."""
    head = message.split(":", 1)[0]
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


def _snaps(effects, ind: str) -> list[str]:
    """A plan's effects: a snapshot is one subroutine call (``sub snap``: the pose into snapshot k);
    a sound, the native that plays it (the last one a tick calls is what plays)."""
    out = []
    for e in effects:
        if type(e) is Sound:
            out.append(f"{ind}call sound.system({int(e.value)})" if e.kind == "system" else
                       f"{ind}call sound.freq({int(round(e.value))}, {max(1, min(X.INT_MAX, round(e.duration * 60)))})")
        else:
            out.append(f"{ind}k = {e}\n{ind}callsub snap")
    return out


def _sounds(effects) -> list:
    return [e for e in effects if type(e) is Sound]


# the LED natives of each group of the row: (native, first slot, size)
LED_CALLS = tuple((LED_ASEBA[g], LED_OFFSET[g], n) for g, n in LED_GROUPS.items())


def _constant_lights(spec: MachineSpec, plan: TickPlan) -> dict:
    """Each state's LEDs as the robot shows them ({state index: {slot: 0..32}}), or DefinitionError
    at a state whose intensity is not a constant: one of run-time values has no Aseba form yet."""
    out = {}
    for st in plan.states:
        shown = {}
        for slot, tree in st.leds:
            value = Emitter(spec.sensors).number(tree, f"{st.name}.leds") if not tree_reads(tree) else None
            if not isinstance(value, float):
                raise DefinitionError([Problem(spec.states[st.name].loc, f"cannot compile to Aseba: state {st.name!r} "
                                               "lights an LED by an expression of run-time values, which has no Aseba "
                                               "form yet (a constant intensity compiles); run it tethered (thymio-fsm "
                                               "thymio) or in the simulator")])
            shown[slot] = 0 if value <= 0 else LED_MAX if value >= LED_MAX else int(value)
        if shown:
            out[st.index] = shown
    return out


def tree_reads(tree) -> bool:
    """Whether a tree reads anything that changes as the robot runs (else it is a constant)."""
    return any(not isinstance(n, (T.Num, T.Param, T.Arith, T.Neg, T.Call)) for n in T.walk(tree))


def _lights(plan: TickPlan, lights: dict) -> list[str]:
    """Plan step 5, the LEDs: a state's LEDs are constants, so they are called when the state they
    show changes (``lit``); an LED the state does not set keeps its value, as on the robot."""
    if not lights:
        return []
    out = ["    if st != lit then  # the LEDs of the state now current", "        lit = st"]
    first = True
    for index, shown in lights.items():
        calls = [f"call {native}({', '.join(str(shown[at + k]) for k in range(n))})"
                 for native, at, n in LED_CALLS if at in shown]
        out += [f"        {'if' if first else 'elseif'} st == {index} then  # {plan.states[index].name}",
                *[f"            {c}" for c in calls]]
        first = False
    return out + ["        end", "    end"]


def _dark(lights: dict, ind: str) -> list[str]:
    """The first tick: every LED group the machine lights starts off, and no state's are shown yet."""
    if not lights:
        return []
    used = {at for shown in lights.values() for at in shown}
    return [f"{ind}lit = -1"] + [f"{ind}call {native}({', '.join(['0'] * n)})"
                                  for native, at, n in LED_CALLS if any(at <= s < at + n for s in used)]


def _fire(plan: TickPlan, effects, dest: int, number: int, label: str, ind: str) -> list[str]:
    to = plan.states[dest]
    return ([f"{ind}f = {number}  # {label}"] + _snaps(effects, ind) + [f"{ind}st = {dest}", f"{ind}callsub enter"]
            + [f"{ind}held[{k}] = -1" for k in to.slots] + _snaps(to.entry, ind))


def _guard(em: Emitter, row) -> tuple[str, list[str]]:
    """A row's condition and the statements it needs first."""
    em.pre = []
    cond = em.condition(row.guard, row.label)
    return cond, em.pre


def _row(plan: TickPlan, em: Emitter, st, row, ind: str, where: str = "", guard=None) -> list[str]:
    """One row: its guard (and the statements it needs first), its debounce, its firing."""
    cond, em.pre = guard if guard is not None else _guard(em, row)
    effects, dest = plan.fires(st, row)
    fire = _fire(plan, effects, dest, row.number, row.label, ind + "    " * (2 if em.pre or row.wait else 1))
    if row.wait is None and not em.pre:
        return [f"{ind}if f == -1{where} and ({cond}) then", *fire, f"{ind}end"]
    i2 = ind + "    "
    out = [f"{ind}if f == -1{where} then", *[f"{i2}{line}" for line in em.pre]]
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
        where = f" and ({_among('s0', states)})"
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
            out.extend(_fire(plan, effects, dest, row.number, row.label, ind + "        "))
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


def _every_tick(plan: TickPlan) -> list[str]:
    out = []
    for st in plan.states:
        if st.every_tick:
            out += [f"    if st == {st.index} then", *_snaps(st.every_tick, "        "), "    end"]
    return out


def _out(em: Emitter, tree, unit: float, what: str, label: str, si: str) -> tuple[str, float, int]:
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
    out = X.rescale(value, unit, what)
    return out.code, out.err + unit / 2, max(abs(out.lo), abs(out.hi))


def _drive(plan: TickPlan, em: Emitter):
    """Plan step 5: the current state's drive, in 0.1 mm/s and mrad/s. States that drive alike share one
    branch, and the largest group of constant drives is the ``else`` (the program must fit the VM).
    Also the largest |v| and |w| any state commands."""
    groups: dict = {}
    errors, top = {}, [0, 0]
    for st in plan.states:
        em.pre = []
        v, ev, tv = _out(em, st.v, X.UNIT_SPEED, f"{st.name}.v", "0.1 mm/s", "m/s")
        w, ew, tw = _out(em, st.w, X.UNIT_ANGULAR, f"{st.name}.w", "1 mrad/s", "rad/s")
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
        out += [f"    {'if' if not out else 'elseif'} {_among('st', [st.index for st in states])} then  # {names}",
                *[f"        {line}" for line in pre], f"        v = {v}", f"        w = {w}"]
    if last is not None:
        names = ", ".join(st.name for st in groups[last])
        body = [f"v = {last[1]}", f"w = {last[2]}"]
        out += ([f"    else  # {names}"] + [f"        {line}" for line in body] + ["    end"] if out
                else [f"    {line}  # {names}" for line in body])
    else:
        out.append("    end")
    return out, errors, top


def _limits(plan: TickPlan, top) -> tuple[list[str], list[int]]:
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


__all__ = ["USER_WORDS", "Program", "Tick", "compile_tick", "compile_machine", "words_of", "aesl"]
