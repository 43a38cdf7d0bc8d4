"""MachineSpec -> a ``transitions.Machine`` whose model is the Controller.

Conditions and callbacks are compiled callables, never strings, so transitions' name
resolution (which can import modules) is never asked to look anything up.
"""
from __future__ import annotations

import functools
import logging

from transitions import Machine, State

from . import codegen
from .spec import Action, MachineSpec

# transitions logs several debug lines per trigger; with no handler configured the calls
# still cost time, so its logger stays above DEBUG unless the user turns it on.
logging.getLogger("transitions.core").setLevel(logging.WARNING)


def take_snapshots(actions: tuple[Action, ...]):
    """``f(ctrl)`` copying the current odometry pose into each named snapshot (report §III 'deepcopies')."""
    indices = tuple(a.index for a in actions)

    def take(c):
        snap = c.snap
        for i in indices:
            snap[i] = [c.x, c.y, c.yaw, c.t]
    return take


class CompiledSpec:
    """Per-machine callables shared by every controller of that machine."""

    def __init__(self, spec: MachineSpec):
        self.spec = spec
        self.drive = {name: (codegen.function(st.v, f"{name}.v"), codegen.function(st.w, f"{name}.w"))
                      for name, st in spec.states.items()}
        self.guards = {tr.label: codegen.function(tr.guard, tr.label) for tr in spec.all_transitions()}
        self.every_tick = {name: take_snapshots(st.every_tick)
                           for name, st in spec.states.items() if st.every_tick}
        first = spec.states[spec.initial].on_enter
        self.on_enter_initial = take_snapshots(first) if first else None


def _debounced(ctrl, guard, slot: int, debounce):
    """A condition that holds only after ``guard`` held for N consecutive ticks or S seconds."""
    held = ctrl.held  # per-transition: ticks held, or time it started holding (None: not holding)
    if debounce.unit == "ticks":
        need = int(debounce.amount)

        def cond():
            if guard(ctrl):
                held[slot] = (held[slot] or 0) + 1
                return held[slot] >= need
            held[slot] = None
            return False
    else:
        need_s = debounce.amount - 1e-9  # a tick exactly 0.3 s after the first counts

        def cond():
            if guard(ctrl):
                if held[slot] is None:
                    held[slot] = ctrl.t
                return ctrl.t - held[slot] >= need_s
            held[slot] = None
            return False
    return cond


def build_machine(ctrl, compiled: CompiledSpec) -> Machine:
    spec = compiled.spec
    states = []
    for name, st in spec.states.items():
        on_enter = [ctrl._entered]
        if st.on_enter:
            on_enter.append(functools.partial(take_snapshots(st.on_enter), ctrl))
        on_exit = [functools.partial(take_snapshots(st.on_exit), ctrl)] if st.on_exit else []
        states.append(State(name, on_enter=on_enter, on_exit=on_exit))
    machine = Machine(model=ctrl, states=states, initial=spec.initial, auto_transitions=False,
                      send_event=False, ignore_invalid_triggers=True, model_override=False)
    n_debounced = sum(1 for name in spec.states for tr in spec.transitions_from(name) if tr.debounce)
    ctrl.held[:] = [None] * n_debounced  # mutated in place: the conditions close over this list
    slot = 0
    ctrl._debounce_slots = {}
    for name in spec.states:
        for tr in spec.transitions_from(name):
            guard = compiled.guards[tr.label]
            if tr.debounce is None:
                cond = functools.partial(guard, ctrl)
            else:
                cond = _debounced(ctrl, guard, slot, tr.debounce)
                ctrl._debounce_slots.setdefault(name, []).append(slot)
                slot += 1
            before = [functools.partial(ctrl._fire, tr.label)]
            if tr.actions:
                before.append(functools.partial(take_snapshots(tr.actions), ctrl))
            machine.add_transition("tick", source=name, dest=tr.dest, conditions=[cond], before=before)
    return machine
