"""``Backend``: what every single-robot backend shares, and the contract a new one implements.

A backend turns a tick plan (thymio_fsm/backends/plan.py) into ``step(observation) -> Command``.
The base reads and checks observations (thymio_fsm/observe.py), runs the first tick, keeps the
public fields (``t``, ``x``, ``y``, ``yaw``, ``raw``, ``colour``, ``snap``, ``time_in_state``,
``coverage``, ``faults``, ``trace``), stops on faults, resets and reloads. A subclass implements:

``backend``          its registry name (``thymio_fsm.register_backend``)
``_build(plan)``     make the tick from the plan; called at start and on reload, and it must not
                     change anything the running machine uses before it can no longer fail
``state``            the current state's name
``_state_index()``   the current state's index in ``plan.states``
``_set_state(i)``    put the machine in state ``i`` without running any action
``step(obs)``        one tick, in the plan's order: ``self._take(obs)`` first (it returns the stop
                     command of a bad observation), ``self._start()`` on the first tick, and
                     ``self._finish(state, fired, v, w)`` last (faults, limits, trace)

``thymio_fsm.testing.conformance(name)`` holds a new backend to the transitions backend.
"""
from __future__ import annotations

from collections import Counter

from ..errors import DefinitionError, Location, ObservationError, Problem, ThymioFSMError, UsageError
from ..lang.spec import MachineSpec
from ..observe import check_ground, check_pose, check_time
from ..runtime import Command, Observation, TraceEntry
from . import reading
from .plan import UNKNOWN, TickPlan, lower


class Backend:
    """One robot's behaviour, ticked once per control step; see the module doc for the contract."""

    backend = ""

    def __init__(self, spec: MachineSpec, *, trace: bool = False):
        self.coverage: Counter = Counter()
        self.faults: list[str] = []
        self.trace: list[TraceEntry] | None = [] if trace else None
        self._install(lower(spec))
        self.reset()

    # ---------------------------------------------------------------- the contract
    def _build(self, plan: TickPlan) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    # ``state``, the current state's name, is an attribute or a property of the subclass: the
    # transitions backend's Machine sets it on its model, so the base cannot declare it

    def _state_index(self) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    def _set_state(self, index: int) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def step(self, obs: Observation) -> Command:  # pragma: no cover - abstract
        raise NotImplementedError

    # ---------------------------------------------------------------- shared
    def _install(self, plan: TickPlan) -> None:
        self._build(plan)  # first: a failure leaves the running machine as it was
        self.plan = plan
        self.spec = plan.spec
        self._sensors = plan.spec.sensors
        self._n_sensors = len(plan.spec.sensors)
        self._table = plan.colour_table
        self._fast_read = reading.reader(len(plan.spec.sensors), plan.colour_table)
        self._colour_names = list(plan.spec.colours)
        self._lim_v, self._lim_w = plan.limits
        self.held = [None] * plan.n_slots
        self._slots = [s.slots for s in plan.states]  # the debounce counters each state clears on entry

    def reset(self) -> None:
        """Back to the initial state, as if never ticked; coverage counts are kept."""
        self._set_state(self.plan.initial)
        self.t = self.x = self.y = self.yaw = 0.0
        self.dt = 0.0
        self.raw = [0.0] * self._n_sensors
        self.colour = [UNKNOWN] * self._n_sensors
        self.snap = [[0.0, 0.0, 0.0, 0.0] for _ in self.spec.snapshots]
        self.time_in_state = 0.0
        self.ticks_in_state = 0
        self.fired = None
        self.ticks = 0
        self._entered_t = 0.0
        self._entered_tick = 0
        self._started = False
        self.held[:] = [None] * len(self.held)
        if self.trace is not None:
            self.trace.clear()

    def _read(self, obs: Observation) -> None:
        """Copy an observation in, checking every field; raise ObservationError naming the bad one.

        The fast path takes the common shape (a tuple or list of int/float readings, a float
        pose) and checks the same things as the full path below: types, range, NaN, finiteness
        and time order. Anything else goes to the full path, which names the bad field.
        """
        if self._fast_read(self, obs):
            return
        if not all(hasattr(obs, f) for f in ("t", "ground", "pose")):
            raise ObservationError("observation", f"expected an Observation(t, ground, pose), got "
                                                  f"{type(obs).__name__} {obs!r:.60}")
        t = check_time(obs.t, self.t, self._started)
        raw = check_ground(obs.ground, self._sensors)
        x, y, yaw = check_pose(obs.pose)
        self._store(t, x, y, yaw, raw)

    def _store(self, t, x, y, yaw, raw) -> None:
        self.dt = t - self.t if self._started else 0.0
        self.t, self.x, self.y, self.yaw = t, x, y, yaw
        self.raw = raw
        table = self._table
        self.colour = [table[int(r + 0.5)] for r in raw]

    def _take(self, obs: Observation) -> Command | None:
        """Read an observation in; on a bad one, the stop command (on_bad_input: stop) or the error."""
        try:
            self._read(obs)
        except ObservationError as exc:
            if self.spec.on_bad_input == "stop":
                return self._stop(str(exc))
            raise
        return None

    def _entered(self) -> None:
        """On entering a state (or re-entering it): its clocks restart and its debounce counters clear."""
        self._entered_t = self.t
        self._entered_tick = self.ticks
        self.time_in_state = 0.0
        self.ticks_in_state = 0
        held = self.held
        for i in self._slots[self._state_index()]:
            held[i] = None

    def _start(self) -> None:
        """First tick: snapshots start at the first pose, and the initial state is entered."""
        self._started = True
        pose = [self.x, self.y, self.yaw, self.t]
        # every snapshot starts at the first pose, and so do the initial state's entry snapshots
        self.snap = [list(pose) for _ in self.spec.snapshots]
        self._entered()

    def _finish(self, state: str, fired: str | None, v: float, w: float) -> Command:
        """The end of every tick (plan step 5): a non-finite drive is a fault, else clamp and trace."""
        if v - v != 0.0 or w - w != 0.0:  # NaN or infinite
            msg = f"state {state!r} computed a non-finite command v={v}, w={w}"
            if self.spec.on_bad_input == "stop":
                return self._stop(msg)
            raise ThymioFSMError(msg + " (set 'on_bad_input: stop' to stop the robot instead)")
        lim_v, lim_w = self._lim_v, self._lim_w
        if v > lim_v:
            v = lim_v
        elif v < -lim_v:
            v = -lim_v
        if w > lim_w:
            w = lim_w
        elif w < -lim_w:
            w = -lim_w
        if self.trace is not None:
            self.trace.append(TraceEntry(self.t, state, fired, v, w))
        return Command(v, w, state, fired)

    def _stop(self, message: str) -> Command:
        self.faults.append(message)
        cmd = Command(0.0, 0.0, self.state, None, message)
        if self.trace is not None:
            self.trace.append(TraceEntry(self.t, self.state, None, 0.0, 0.0))
        return cmd

    def colour_of(self, sensor: str) -> str:
        """Name of the colour a sensor read on the last tick ('unknown' when none is within tolerance)."""
        i = self.colour[self._sensors.index(sensor)]
        return "unknown" if i == UNKNOWN else self._colour_names[i]

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.spec.name!r} state={self.state!r} t={self.t:g}>"

    # ---------------------------------------------------------------- hot reload
    def reload(self, source, overrides: dict | None = None) -> str:
        """Swap in an edited machine while running; returns the state it continues in.

        ``source`` is a path or a MachineSpec. The current state is kept if the new machine still has
        it, otherwise the robot moves to the new machine's ``reload_state``; snapshots keep their
        values where the name still exists (new ones start at the current pose). An invalid edit
        raises DefinitionError and the old machine keeps running, untouched.
        """
        from ..lang.loader import load_spec
        if not isinstance(source, MachineSpec) and (source is None or isinstance(source, (int, float, bool, bytes))):
            raise UsageError(f"reload takes a machine file path or a MachineSpec, got {source!r} "
                             f"({type(source).__name__})")
        spec = source if isinstance(source, MachineSpec) else load_spec(source, overrides)
        where = Location(spec.path, 1, 1)
        if spec.sensors != self.spec.sensors:
            raise DefinitionError([Problem(where, f"a reload cannot change the sensors ({', '.join(self.spec.sensors)}"
                                                  f" -> {', '.join(spec.sensors)})")])
        old_state = self.state
        state = old_state if old_state in spec.states else spec.reload_state
        if state is None:
            raise DefinitionError([Problem(where, f"the running state {old_state!r} is not in the edited machine, "
                                                  "which declares no 'reload_state:' to continue in")])
        snaps = dict(zip(self.spec.snapshots, self.snap))
        pose = [self.x, self.y, self.yaw, self.t]
        keep = {k: getattr(self, k) for k in ("t", "x", "y", "yaw", "dt", "raw", "colour", "ticks", "_started",
                                               "_entered_t", "_entered_tick", "time_in_state", "ticks_in_state")}
        self._install(lower(spec))
        for k, v in keep.items():
            setattr(self, k, v)
        snap = [list(snaps.get(n, pose)) for n in spec.snapshots]
        index = self.plan.index(state)
        self._set_state(index)
        if state != old_state:
            self._entered()
            for i in self.plan.states[index].entry:
                snap[i] = list(pose)
        self.snap = snap  # assigned once: a backend may keep its snapshots elsewhere (numpy)
        return state


__all__ = ["Backend", "UNKNOWN"]
