"""A MachineSpec lowered once into the tick plan: what one control tick does, as data.

Every backend is an emitter of this plan (transitions builds a Machine from it, compiled
generates one Python function, numpy generates array code), so the meaning of a tick is
written here and in docs/language.md ("Order within one tick"), nowhere else:

1. read the observation (thymio_fsm/observe.py) and classify each reading (``colour_table``);
2. on the first tick every snapshot starts at the first pose, then the initial state's
   ``entry`` snapshots are taken;
3. the rows of the current state are tried in order; the first whose guard holds (for long
   enough: its ``Wait``) fires. Firing runs the row's ``do`` snapshots, then the old state's
   ``exit``, then enters ``dest``: its clocks restart, its debounce ``slots`` clear, and its
   ``entry`` snapshots are taken (the order transitions itself uses: before, exit, enter);
4. the current state's ``every_tick`` snapshots;
5. its drive ``v``, ``w``; a non-finite one is a fault; otherwise it is clamped to ``limits``.

A snapshot effect is a snapshot index: ``snap[i] = (x, y, yaw, t)``.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..lang.spec import MachineSpec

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
class Row:
    """One transition, as the tick tries it."""

    label: str
    number: int  # index into TickPlan.labels (what ``fired`` reports)
    guard: object  # a checked condition tree
    wait: Wait | None
    do: tuple[int, ...]  # snapshots taken when it fires, before the state's exit
    dest: int


@dataclass(frozen=True)
class StatePlan:
    name: str
    index: int
    rows: tuple[Row, ...]  # in firing order: machine-wide ('always') transitions first
    entry: tuple[int, ...]  # on_enter snapshots
    exit: tuple[int, ...]  # on_exit snapshots
    every_tick: tuple[int, ...]
    slots: tuple[int, ...]  # the debounce counters of this state's rows, cleared on entering it
    v: object  # checked number trees
    w: object


@dataclass(frozen=True)
class TickPlan:
    spec: MachineSpec
    states: tuple[StatePlan, ...]
    initial: int
    labels: tuple[str, ...]
    n_slots: int
    colour_table: tuple[int, ...]  # colour index for every integer reading 0..1023 (UNKNOWN: none)
    limits: tuple[float, float]  # max |v| (m/s), max |w| (rad/s)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states)

    def index(self, state: str) -> int:
        return self.names.index(state)

    def fires(self, state: StatePlan, row: Row) -> tuple[tuple[int, ...], int]:
        """(the snapshots firing ``row`` takes, in order, before entering; the destination index)."""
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


def _snaps(actions) -> tuple[int, ...]:
    return tuple(a.index for a in actions)


def lower(spec: MachineSpec) -> TickPlan:
    """The one lowering of a checked MachineSpec into its tick plan."""
    index = {n: i for i, n in enumerate(spec.states)}
    labels: list[str] = []
    states = []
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
            rows.append(Row(tr.label, len(labels) - 1, tr.guard, wait, _snaps(tr.actions), index[tr.dest]))
        states.append(StatePlan(name, index[name], tuple(rows), _snaps(st.on_enter), _snaps(st.on_exit),
                                _snaps(st.every_tick), tuple(slots), st.v, st.w))
    return TickPlan(spec, tuple(states), index[spec.initial], tuple(labels), n_slots, colour_table(spec),
                    (spec.limits["v"], spec.limits["w"]))


__all__ = ["TickPlan", "StatePlan", "Row", "Wait", "lower", "colour_table", "UNKNOWN"]
