"""The public runtime: ``Controller.step(observation) -> Command``. No I/O, no simulator."""
from __future__ import annotations

from collections import Counter

from .compile import CompiledSpec, build_machine
from .errors import DefinitionError, Location, ObservationError, Problem, ThymioFSMError
from .runtime import Command, Observation, TraceEntry
from .observe import READING_MAX, READING_MIN, check_ground, check_pose, check_time
from .spec import MachineSpec

UNKNOWN = -1  # classified colour of a reading that is within tolerance of no declared colour


def colour_table(spec: MachineSpec) -> list[int]:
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
    return table


class BaseController:
    """What every backend shares: checking observations, the first tick, faults, the public fields."""

    backend = ""

    def __init__(self, spec: MachineSpec, *, trace: bool = False):
        self.spec = spec
        self._sensors = spec.sensors
        self._n_sensors = len(spec.sensors)
        self._table = colour_table(spec)
        self._colour_names = list(spec.colours)
        self._lim_v = spec.limits["v"]
        self._lim_w = spec.limits["w"]
        self.held: list = []
        self.coverage: Counter = Counter()
        self.faults: list[str] = []
        self.trace: list[TraceEntry] | None = [] if trace else None

    def _reset_fields(self) -> None:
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
        for i in range(len(self.held)):
            self.held[i] = None
        if self.trace is not None:
            self.trace.clear()

    def _read(self, obs: Observation) -> None:
        """Copy an observation in, checking every field; raise ObservationError naming the bad one.

        The fast path takes the common shape (a tuple or list of int/float readings, a float
        pose) and checks the same things as the full path below: types, range, NaN, finiteness
        and time order. Anything else goes to the full path, which names the bad field.
        """
        g = obs.ground
        pose = obs.pose
        t = obs.t
        if (type(g) is tuple or type(g) is list) and len(g) == self._n_sensors and \
                (type(pose) is tuple or type(pose) is list) and len(pose) == 3:
            for v in g:
                tv = type(v)
                if not ((tv is int or tv is float) and READING_MIN <= v <= READING_MAX):
                    break
            else:
                x, y, yaw = pose
                if (type(t) is float or type(t) is int) and type(x) is float and type(y) is float \
                        and type(yaw) is float and t - t == 0.0 and x - x == 0.0 and y - y == 0.0 \
                        and yaw - yaw == 0.0 and (t >= self.t or not self._started):
                    self.dt = t - self.t if self._started else 0.0
                    self.t, self.x, self.y, self.yaw = t, x, y, yaw
                    self.raw = g
                    table = self._table
                    self.colour = [table[int(r + 0.5)] for r in g]
                    return
        self._read_checked(obs)

    def _read_checked(self, obs: Observation) -> None:
        """The full path: every rule of thymio_fsm/observe.py, naming the bad field."""
        t = check_time(getattr(obs, "t", obs), self.t, self._started)
        raw = check_ground(obs.ground, self._sensors)
        x, y, yaw = check_pose(obs.pose)
        self.dt = t - self.t if self._started else 0.0
        self.t, self.x, self.y, self.yaw = t, x, y, yaw
        self.raw = raw
        table = self._table
        self.colour = [table[int(r + 0.5)] for r in raw]

    def _entered(self) -> None:
        """On entering a state (or re-entering it): its clocks restart and its debounce counters clear."""
        self._entered_t = self.t
        self._entered_tick = self.ticks
        self.time_in_state = 0.0
        self.ticks_in_state = 0
        for i in self._current_slots():
            self.held[i] = None

    def _current_slots(self):
        return ()

    def _take(self, obs: Observation) -> Command | None:
        """Read an observation in; on a bad one, the stop command (on_bad_input: stop) or the error."""
        try:
            self._read(obs)
        except ObservationError as exc:
            if self.spec.on_bad_input == "stop":
                return self._stop(str(exc))
            raise
        return None

    def _start(self) -> None:
        """First tick: snapshots start at the first pose, and the initial state is entered."""
        self._started = True
        pose = [self.x, self.y, self.yaw, self.t]
        for s in self.snap:
            s[:] = pose
        self._entered()
        enter = self._on_enter_initial
        if enter:
            enter(self)

    def _stop(self, message: str) -> Command:
        self.faults.append(message)
        cmd = Command(0.0, 0.0, self.state, None, message)
        if self.trace is not None:
            self.trace.append(TraceEntry(self.t, self.state, None, 0.0, 0.0))
        return cmd

    def _non_finite(self, state: str, v: float, w: float) -> Command:
        msg = f"state {state!r} computed a non-finite command v={v}, w={w}"
        if self.spec.on_bad_input == "stop":
            return self._stop(msg)
        raise ThymioFSMError(msg + " (set 'on_bad_input: stop' to stop the robot instead)")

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
        from .loader import load_spec
        if not isinstance(source, MachineSpec):
            if source is None or isinstance(source, (int, float, bool, bytes)):
                from .errors import UsageError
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
        self._rebuild(spec)
        for k, v in keep.items():
            setattr(self, k, v)
        self.snap = [list(snaps.get(n, pose)) for n in spec.snapshots]
        for i in range(len(self.held)):
            self.held[i] = None
        self._set_state(state)
        if state != old_state:
            self._entered()
            for a in spec.states[state].on_enter:
                self.snap[a.index] = list(pose)
        return state


class Controller(BaseController):
    """One robot's behaviour, ticked once per control step: the reference backend.

    ``ctrl.machine`` is the underlying ``transitions.Machine`` (this object is its model), so
    transitions' own callbacks and extensions can be attached to it.
    """

    backend = "transitions"

    def __init__(self, spec: MachineSpec, *, trace: bool = False, compiled: CompiledSpec | None = None):
        super().__init__(spec, trace=trace)
        self._setup(compiled or CompiledSpec(spec))
        self.reset()

    def _setup(self, compiled: CompiledSpec) -> None:
        self._compiled = compiled
        self._drive = compiled.drive
        self._every_tick = compiled.every_tick
        self._on_enter_initial = compiled.on_enter_initial
        self._has_transitions = {n: bool(self.spec.transitions_from(n)) for n in self.spec.states}
        self.machine = build_machine(self, compiled)

    def _rebuild(self, spec: MachineSpec) -> None:
        compiled = CompiledSpec(spec)  # any failure here leaves the running machine as it was
        for name in [n for n in vars(self) if n == "tick" or n.startswith("is_")]:
            delattr(self, name)  # the old machine's bindings on this model
        trace, coverage, faults = self.trace, self.coverage, self.faults
        BaseController.__init__(self, spec, trace=False)
        self.trace, self.coverage, self.faults = trace, coverage, faults
        self._setup(compiled)

    def _set_state(self, state: str) -> None:
        self.machine.set_state(state, model=self)

    def reset(self) -> None:
        """Back to the initial state, as if never ticked; coverage counts are kept."""
        self.machine.set_state(self.spec.initial, model=self)
        self._reset_fields()

    # _entered (BaseController) is called by the machine on entering any state (see compile.py)
    def _current_slots(self):
        return self._debounce_slots.get(self.state, ())

    def _fire(self, label: str) -> None:
        self.fired = label
        self.coverage[label] += 1

    def step(self, obs: Observation) -> Command:
        """Advance one control tick and return what the motors should do until the next one."""
        stopped = self._take(obs)
        if stopped is not None:
            return stopped
        self.ticks += 1
        if not self._started:
            self._start()
        self.time_in_state = self.t - self._entered_t
        self.ticks_in_state = self.ticks - self._entered_tick
        self.fired = None
        if self._has_transitions[self.state]:
            self.tick()  # the transitions trigger: first transition whose guard holds fires
        state = self.state
        every = self._every_tick.get(state)
        if every is not None:
            every(self)
        fv, fw = self._drive[state]
        v, w = fv(self), fw(self)
        if v - v != 0.0 or w - w != 0.0:  # NaN or infinite
            return self._non_finite(state, v, w)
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
            self.trace.append(TraceEntry(self.t, state, self.fired, v, w))
        return Command(v, w, state, self.fired)
