"""A MachineSpec lowered once into the tick plan: what one control tick does, as data.

Every backend is an emitter of this plan (transitions builds a Machine from it, compiled
generates one Python function, numpy generates array code), so the meaning of a tick is
written here and in docs/language.md ("Order within one tick"), nowhere else:

1. read the observation (thymio_fsm/observe.py) and classify each reading (``colour_table``);
2. on the first tick every snapshot starts at the first pose and every variable at its initial
   value, then the initial state's ``entry`` effects run (its snapshots are that pose already);
3. the rows of the current state are tried in order; the first whose guard holds (for long
   enough: its ``Wait``) fires. Firing runs the row's ``do`` effects, then the old state's
   ``exit``, then enters ``dest``: its clocks restart, its debounce ``slots`` clear, and its
   ``entry`` effects run (the order transitions itself uses: before, exit, enter);
4. the current state's ``every_tick`` effects;
5. its drive ``v``, ``w``; a non-finite one is a fault; otherwise it is clamped to ``limits``;
   and its ``leds``, each LED it sets (an LED it does not set keeps its value; a non-finite one
   is a fault too).

An effect is a snapshot index, ``snap[i] = (x, y, yaw, t)``, a ``Write`` of a variable,
``mem[i] = value``, or a ``Sound``, which is what this tick's command plays (the last one a tick
runs). A state's or a row's effects run in the order written, each seeing the ones
before it; guards and drives read the memory as it is when they are computed.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..lang import tree as T
from ..lang.spec import MachineSpec
from ..runtime import Sound  # an effect as it is: what the tick's command plays

UNKNOWN = -1  # classified colour of a reading that is within tolerance of no declared colour
# a time debounce counts a tick exactly on the boundary ("for: 0.3 s" holds at t0 + 0.3 even when
# t0 + 0.3 - t0 rounds below 0.3)
_TIME_SLACK = 1e-9


@dataclass(frozen=True)
class Wait:
    """How long a guard must hold before its row fires: ``ticks`` consecutive ticks, or ``seconds``."""

    unit: str  # "ticks" or "seconds"
    need: float  # ticks: a whole number; seconds: the threshold to compare (t - start) >= need with
    slot: int  # this row's debounce counter (one per debounced row in the machine)


@dataclass(frozen=True)
class Write:
    """An effect: variable ``index`` becomes ``value``, a checked number tree that already holds the
    variable's bounds (``clamp``) and, for ``add``, the variable itself."""

    index: int
    name: str
    value: object
    number: int = field(default=-1, compare=False)  # its place in TickPlan.writes: what a backend keys it by
    loc: object = field(default=None, compare=False)  # the action's place in the machine's file


def is_write(effect) -> bool:
    return type(effect) is Write




@dataclass(frozen=True)
class Row:
    """One transition, as the tick tries it."""

    label: str
    number: int  # index into TickPlan.labels (what ``fired`` reports)
    guard: object  # a checked condition tree
    wait: Wait | None
    do: tuple  # effects (snapshot indices, Writes) when it fires, before the state's exit
    dest: int


@dataclass(frozen=True)
class StatePlan:
    name: str
    index: int
    rows: tuple[Row, ...]  # in firing order: machine-wide ('always') transitions first
    entry: tuple  # on_enter effects
    exit: tuple  # on_exit effects
    every_tick: tuple
    slots: tuple[int, ...]  # the debounce counters of this state's rows, cleared on entering it
    v: object  # checked number trees
    w: object
    leds: tuple = ()  # (slot in the LED row, checked tree): the LEDs it lights (lang/outputs.py)


@dataclass(frozen=True)
class TickPlan:
    spec: MachineSpec
    states: tuple[StatePlan, ...]
    initial: int
    labels: tuple[str, ...]
    n_slots: int
    colour_table: tuple[int, ...]  # colour index for every integer reading 0..1023 (UNKNOWN: none)
    limits: tuple[float, float]  # max |v| (m/s), max |w| (rad/s)
    writes: tuple = ()  # every Write of the plan, each at its ``number``
    outputs: bool = False  # whether a command carries LEDs and a sound (spec.has_outputs)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states)

    def index(self, state: str) -> int:
        return self.names.index(state)

    @property
    def initial_memory(self) -> tuple[float, ...]:
        """Every variable's value before the first tick."""
        return tuple(p.value for p in self.spec.vars.values())

    def fires(self, state: StatePlan, row: Row) -> tuple[tuple, int]:
        """(the effects firing ``row`` runs, in order, before entering; the destination index)."""
        return row.do + state.exit, row.dest


def colour_table(spec: MachineSpec) -> tuple[int, ...]:
    """Colour index for every integer reading 0..1023: the nearest colour within tolerance."""
    values = list(spec.colours.values())
    table = []
    for raw in range(1024):
        best, best_d = UNKNOWN, None
        for i, v in enumerate(values):
            d = abs(raw - v)
            if d <= spec.colour_tolerance and (best_d is None or d < best_d):
                best, best_d = i, d
        table.append(best)
    return tuple(table)


def _effects(actions, spec: MachineSpec, writes: list) -> tuple:
    """The plan's effects of actions: a snapshot's index, or a Write of the value the variable gets
    (numbered, and kept in ``writes``)."""
    out = []
    for a in actions:
        if a.kind == "snapshot":
            out.append(a.index)
            continue
        if a.kind == "sound":
            out.append(Sound(*a.value))
            continue
        value = a.value
        if a.kind == "add":
            value = T.Arith("+", T.Memory(a.target, a.index), value)
        p = spec.vars[a.target]
        # the bounds every write is held to (a NaN stays NaN: a drive that reads it is a fault)
        if p.low is not None and p.high is not None:
            value = T.Call("clamp", (value, T.Num(p.low), T.Num(p.high)))
        elif p.low is not None:
            value = T.Call("max", (value, T.Num(p.low)))
        elif p.high is not None:
            value = T.Call("min", (value, T.Num(p.high)))
        writes.append(Write(a.index, a.target, value, len(writes), a.loc))
        out.append(writes[-1])
    return tuple(out)


def lower(spec: MachineSpec) -> TickPlan:
    """The one lowering of a checked MachineSpec into its tick plan."""
    index = {n: i for i, n in enumerate(spec.states)}
    labels: list[str] = []
    states, writes = [], []
    n_slots = 0
    for name, st in spec.states.items():
        rows, slots = [], []
        for tr in spec.transitions_from(name):
            wait = None
            if tr.debounce is not None:
                if tr.debounce.unit == "ticks":
                    wait = Wait("ticks", float(int(tr.debounce.amount)), n_slots)
                else:
                    wait = Wait("seconds", tr.debounce.amount - _TIME_SLACK, n_slots)
                slots.append(n_slots)
                n_slots += 1
            labels.append(tr.label)
            rows.append(Row(tr.label, len(labels) - 1, tr.guard, wait, _effects(tr.actions, spec, writes), index[tr.dest]))
        states.append(StatePlan(name, index[name], tuple(rows), _effects(st.on_enter, spec, writes),
                                _effects(st.on_exit, spec, writes), _effects(st.every_tick, spec, writes),
                                tuple(slots), st.v, st.w, st.leds))
    return TickPlan(spec, tuple(states), index[spec.initial], tuple(labels), n_slots, colour_table(spec),
                    (spec.limits["v"], spec.limits["w"]), tuple(writes), spec.has_outputs)


__all__ = ["TickPlan", "StatePlan", "Row", "Wait", "Write", "Sound", "is_write", "lower", "colour_table", "UNKNOWN"]
