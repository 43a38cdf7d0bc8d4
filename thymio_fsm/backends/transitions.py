"""backend="transitions": the tick plan as a real ``transitions.Machine`` whose model is the Controller.

Each plan row becomes one ``tick`` transition: its guard (debounced where the row waits) is the
condition, its ``do`` snapshots the ``before`` callbacks; a state's ``exit`` and ``entry``
snapshots are the state's own callbacks, so transitions itself runs them in the plan's order.
Conditions and callbacks are compiled callables, never strings, so transitions' name
resolution (which can import modules) is never asked to look anything up; a row's condition
is a _Guard, which calls it as it is.
"""
from __future__ import annotations

import functools

from transitions import Machine, State, Transition
from transitions.core import Condition

from ..runtime import Command, Observation
from ..lang import codegen
from .base import Backend
from .plan import Row, TickPlan

_new = tuple.__new__  # a Command without NamedTuple's keyword handling: this is every tick's return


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


def take_snapshots(indices: tuple[int, ...]):
    """``f(ctrl)`` copying the current odometry pose into each snapshot (report §III 'deepcopies')."""
    def take(c):
        snap = c.snap
        for i in indices:
            snap[i] = [c.x, c.y, c.yaw, c.t]
    return take


def _condition(ctrl, guard, row: Row):
    """The row's condition: its guard, or its guard held for ``wait`` ticks or seconds (plan.Wait)."""
    cond = _debounced(ctrl, guard, row.wait) if row.wait is not None else functools.partial(guard, ctrl)
    cond._plan_guard = True  # _Guard calls it as it is
    return cond


def _debounced(ctrl, guard, wait):
    """The guard held for ``wait`` ticks or seconds (plan.Wait)."""
    slot, need = wait.slot, wait.need
    if wait.unit == "ticks":
        def cond():
            held = ctrl.held
            if guard(ctrl):
                held[slot] = (held[slot] or 0) + 1
                return held[slot] >= need
            held[slot] = None
            return False
    else:
        def cond():
            held = ctrl.held
            if guard(ctrl):
                if held[slot] is None:
                    held[slot] = ctrl.t
                return ctrl.t - held[slot] >= need
            held[slot] = None
            return False
    return cond


class Controller(Backend):
    """One robot's behaviour, ticked once per control step: the reference backend.

    ``ctrl.machine`` is the underlying ``transitions.Machine`` (this object is its model), so
    transitions' own callbacks and extensions can be attached to it.
    """

    backend = "transitions"

    def _build(self, plan: TickPlan) -> None:
        _quiet_transitions_log()
        # every callable first: a failure here leaves a running machine as it was
        drive = [(codegen.function(s.v, f"{s.name}.v"), codegen.function(s.w, f"{s.name}.w")) for s in plan.states]
        guards = [[codegen.function(r.guard, r.label) for r in s.rows] for s in plan.states]
        for name in [n for n in vars(self) if n == "tick" or n.startswith("is_")]:
            delattr(self, name)  # a previous machine's bindings on this model
        states = []
        for s in plan.states:
            on_enter = [self._entered] + ([functools.partial(take_snapshots(s.entry), self)] if s.entry else [])
            on_exit = [functools.partial(take_snapshots(s.exit), self)] if s.exit else []
            states.append(State(s.name, on_enter=on_enter, on_exit=on_exit))
        machine = _Machine(model=self, states=states, initial=plan.states[plan.initial].name, auto_transitions=False,
                          send_event=False, ignore_invalid_triggers=True, model_override=False)
        for s, gs in zip(plan.states, guards):
            for row, guard in zip(s.rows, gs):
                before = [functools.partial(self._fire, row.label)]
                if row.do:
                    before.append(functools.partial(take_snapshots(row.do), self))
                machine.add_transition("tick", source=s.name, dest=plan.states[row.dest].name,
                                       conditions=[_condition(self, guard, row)], before=before)
        self.machine = machine
        # what a tick needs of its state, found by the state's name in one look-up
        self._ticking = {s.name: (bool(s.rows), take_snapshots(s.every_tick) if s.every_tick else None, *d)
                         for s, d in zip(plan.states, drive)}
        self._index = {s.name: s.index for s in plan.states}

    def _state_index(self) -> int:
        return self._index[self.state]

    def _set_state(self, index: int) -> None:
        self.machine.set_state(self.plan.states[index].name, model=self)

    def _fire(self, label: str) -> None:
        self.fired = label
        self.coverage[label] += 1

    def step(self, obs: Observation) -> Command:
        """Advance one control tick and return what the motors should do until the next one."""
        if not self._fast_read(self, obs):  # the common observation, checked inline (reading.py)
            stopped = self._take(obs)
            if stopped is not None:
                return stopped
        self.ticks += 1
        if not self._started:
            self._start()
        self.time_in_state = self.t - self._entered_t
        self.ticks_in_state = self.ticks - self._entered_tick
        self.fired = None
        state = self.state
        has_rows, every, fv, fw = self._ticking[state]
        if has_rows:
            self.tick()  # the transitions trigger: the first row whose condition holds fires
            if self.fired is not None:
                state = self.state
                has_rows, every, fv, fw = self._ticking[state]
        if every is not None:
            every(self)
        v, w = fv(self), fw(self)
        lim_v, lim_w = self._lim_v, self._lim_w
        if -lim_v <= v <= lim_v and -lim_w <= w <= lim_w and v - v == 0.0 and w - w == 0.0 and self.trace is None:
            return _new(Command, (v, w, state, self.fired, None))  # the common tick: nothing to clamp or record
        return self._finish(state, self.fired, v, w)


__all__ = ["Controller"]
