"""backend="transitions": the tick plan as a real ``transitions.Machine`` whose model is the Controller.

Each plan row becomes one ``tick`` transition: its guard (debounced where the row waits) is the
condition, its ``do`` effects (snapshots and writes) the ``before`` callbacks; a state's ``exit``
and ``entry`` effects are the state's own callbacks, so transitions itself runs them in the plan's order.
Conditions and callbacks are compiled callables, never strings, so transitions' name
resolution (which can import modules) is never asked to look anything up; a row's condition
is a _Guard, which calls it as it is.
"""
from __future__ import annotations

import functools

from transitions import Machine, State, Transition
from transitions.core import Condition

from .base import Backend, Evaluated, evaluators
from .plan import Row, StatePlan, TickPlan

def _quiet_transitions_log() -> None:
    """transitions logs many debug lines a trigger, and even discarded they cost about a third of a
    tick. Its logger is set to WARNING when the first controller is built, and only if nobody has
    set it: ``logging.getLogger("transitions.core").setLevel(logging.DEBUG)`` first shows them.
    (Nothing is set at import: importing thymio_fsm changes no one's logging.)"""
    import logging
    log = logging.getLogger("transitions.core")
    if log.level == logging.NOTSET:
        log.setLevel(logging.WARNING)


class _Guard(Condition):
    """A transition's condition. A plan row's guard (a compiled callable of no arguments, marked
    by _plan_guard) is called as it is: Condition.check would first offer it to the machine's name
    resolution and pass it the trigger's arguments, and the ``tick`` trigger has none. Any other
    condition (one a user adds to ``ctrl.machine``) is checked as transitions checks it."""

    def __init__(self, func, target=True):
        super().__init__(func, target)
        self.direct = getattr(func, "_plan_guard", False) is True

    def check(self, event_data):
        if self.direct:
            return self.func() == self.target
        return super().check(event_data)


class _Row(Transition):
    condition_cls = _Guard


class _Machine(Machine):
    """transitions' Machine, its transitions' conditions checked by _Guard (the documented
    ``Transition.condition_cls`` extension point)."""

    transition_cls = _Row


def _condition(ctrl, guard, row: Row):
    """The row's condition: its guard through the base's debounce (Backend.waited)."""
    def cond():
        return ctrl.waited(row, guard(ctrl))
    cond._plan_guard = True  # _Guard calls it as it is
    return cond


class Controller(Evaluated, Backend):
    """One robot's behaviour, ticked once per control step: the reference backend.

    ``ctrl.machine`` is the underlying ``transitions.Machine`` (this object is its model), so
    transitions' own callbacks and extensions can be attached to it.
    """

    backend = "transitions"

    def build(self, plan: TickPlan) -> None:
        _quiet_transitions_log()
        # every callable first: a failure here leaves a running machine as it was
        guards, drives = evaluators(plan)
        for name in [n for n in vars(self) if n == "tick" or n.startswith("is_")]:
            delattr(self, name)  # a previous machine's bindings on this model
        states = []
        for s in plan.states:
            # plan step 3's order is transitions' own: before (the row's do), exit, enter
            on_enter = [self._entered] + ([functools.partial(self._effects, s.entry)] if s.entry else [])
            on_exit = [functools.partial(self._effects, s.exit)] if s.exit else []
            states.append(State(s.name, on_enter=on_enter, on_exit=on_exit))
        machine = _Machine(model=self, states=states, initial=plan.states[plan.initial].name, auto_transitions=False,
                          send_event=False, ignore_invalid_triggers=True, model_override=False)
        for s in plan.states:
            for row in s.rows:
                before = [functools.partial(self._fire, row)]
                if row.do:
                    before.append(functools.partial(self._effects, row.do))
                machine.add_transition("tick", source=s.name, dest=plan.states[row.dest].name,
                                       conditions=[_condition(self, guards[row.number], row)], before=before)
        self.machine = machine
        self._guards, self._drives = guards, drives
        self._index = {s.name: s.index for s in plan.states}
        self._row = None


    def state_index(self) -> int:
        return self._index[self.state]

    def set_state_index(self, index: int) -> None:
        self.machine.set_state(self.plan.states[index].name, model=self)

    def fire_rows(self, state: StatePlan) -> Row | None:
        """The transitions trigger: the first row whose condition holds fires, through the Machine."""
        self._row = None
        if state.rows:
            self.tick()
        return self._row

    def _fire(self, row: Row) -> None:
        self._row = row


__all__ = ["Controller"]
