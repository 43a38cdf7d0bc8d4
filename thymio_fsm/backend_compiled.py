"""backend="compiled": a machine as one straight-line Python ``step`` function.

The generated source is built from the checked trees (codegen.to_py with locals) and from
this module's own skeleton: its only names are ours, its only constants numbers, indices and
the machine's state and transition names as string literals (validated identifiers). The
semantics are the transitions backend's, tick for tick; tests/test_prop_backends.py checks it.
Read it with ``thymio-fsm show --source``.
"""
from __future__ import annotations

import ast

from . import codegen
from .controller import BaseController
from .errors import ObservationError
from .observe import READING_MAX, READING_MIN
from .runtime import Command, Observation, TraceEntry
from .spec import MachineSpec


def _expr(tree) -> str:
    return ast.unparse(ast.fix_missing_locations(codegen.to_py(tree, local=True)))


def _snaps(actions, indent: str) -> list[str]:
    return [f"{indent}snap[{a.index}] = [x, y, yaw, t]" for a in actions]


def generate(spec: MachineSpec) -> tuple[str, list[str], list[str], dict]:
    """(source of ``step``, state names, transition labels, debounce slots per state index)."""
    names = list(spec.states)
    index = {n: i for i, n in enumerate(names)}
    n = len(spec.sensors)
    rs = ", ".join(f"r{i}" for i in range(n)) + ("," if n == 1 else "")
    good_reading = " and ".join(f"(type(r{i}) is int or type(r{i}) is float) and {READING_MIN!r} <= r{i} <= "
                                f"{READING_MAX!r}" for i in range(n))
    # the common, well-formed observation is checked inline (the same checks as BaseController._read);
    # anything else goes through _read, which names the bad field
    L = ["def step(self, obs):",
         "    g = obs.ground; pose = obs.pose; t = obs.t; ok = False",
         f"    if (type(g) is tuple or type(g) is list) and len(g) == {n} and type(pose) is tuple and len(pose) == 3 \\",
         "            and (type(t) is float or type(t) is int) and t - t == 0.0 and (t >= self.t or not self._started):",
         f"        {rs} = g",
         "        x, y, yaw = pose",
         f"        if {good_reading} and type(x) is float and type(y) is float and type(yaw) is float \\",
         "                and x - x == 0.0 and y - y == 0.0 and yaw - yaw == 0.0:",
         "            dt = t - self.t if self._started else 0.0",
         "            " + "; ".join(f"g{i} = TABLE[int(r{i} + 0.5)]" for i in range(n)),
         "            self.t = t; self.x = x; self.y = y; self.yaw = yaw; self.dt = dt; self.raw = g",
         "            self.colour = (" + ", ".join(f"g{i}" for i in range(n)) + ("," if n == 1 else "") + ")",
         "            ok = True",
         "    if not ok:",
         "        try:",
         "            self._read(obs)",
         "        except ObservationError as exc:",
         "            if self.spec.on_bad_input == 'stop':",
         "                return self._stop(str(exc))",
         "            raise",
         "        t = self.t; x = self.x; y = self.y; yaw = self.yaw; dt = self.dt",
         "        " + "; ".join(f"g{i} = self.colour[{i}]; r{i} = self.raw[{i}]" for i in range(n)),
         "    ticks = self.ticks = self.ticks + 1",
         "    if not self._started:",
         "        self._start()",
         "    snap = self.snap; held = self.held",
         "    tis = t - self._entered_t; kis = ticks - self._entered_tick",
         "    s = self._si",
         "    f = -1"]

    def enter(dest: str, indent: str) -> list[str]:
        i = index[dest]
        out = [f"{indent}s = {i}", f"{indent}self._entered_t = t; self._entered_tick = ticks; tis = 0.0; kis = 0"]
        out += [f"{indent}held[{k}] = None" for k in slots_of.get(i, [])]
        out += _snaps(spec.states[dest].on_enter, indent)
        return out

    # debounce slots first, so entering a state can reset its own
    labels, slots_of, plan = codegen.transition_plan(spec)
    first = True
    for name, rows in plan:
        if not rows:
            continue
        L.append(f"    {'if' if first else 'elif'} s == {index[name]}:  # {name}")
        first = False
        for tr, slot, k in rows:
            # the order transitions itself uses: the transition's 'do' (its 'before'), then on_exit, then on_enter
            fire = [f"f = {k}"] + [ln.strip() for ln in _snaps(tr.actions, "")] \
                + [ln.strip() for ln in _snaps(spec.states[name].on_exit, "")]
            ind = "        "
            if slot is None:
                L.append(f"{ind}if f < 0 and ({_expr(tr.guard)}):")
            else:
                L.append(f"{ind}if f < 0:")
                L.append(f"{ind}    if {_expr(tr.guard)}:")
                if tr.debounce.unit == "ticks":
                    L.append(f"{ind}        held[{slot}] = (held[{slot}] or 0) + 1")
                    L.append(f"{ind}        ok = held[{slot}] >= {int(tr.debounce.amount)}")
                else:
                    L.append(f"{ind}        if held[{slot}] is None:")
                    L.append(f"{ind}            held[{slot}] = t")
                    L.append(f"{ind}        ok = t - held[{slot}] >= {tr.debounce.amount - 1e-9!r}")
                L.append(f"{ind}    else:")
                L.append(f"{ind}        held[{slot}] = None")
                L.append(f"{ind}        ok = False")
                L.append(f"{ind}if f < 0 and ok:")
            L += [f"{ind}    {ln}" for ln in fire] + enter(tr.dest, ind + "    ")
    L.append("    self._si = s")
    every = [(index[n], st.every_tick) for n, st in spec.states.items() if st.every_tick]
    for j, (i, acts) in enumerate(every):
        L.append(f"    {'if' if j == 0 else 'elif'} s == {i}:")
        L += _snaps(acts, "        ")
    for j, (name, st) in enumerate(spec.states.items()):
        L.append(f"    {'if' if j == 0 else 'elif'} s == {index[name]}:  # {name}")
        L.append(f"        v = {_expr(st.v)}")
        L.append(f"        w = {_expr(st.w)}")
    L += ["    self.time_in_state = tis; self.ticks_in_state = kis",
          "    state = NAMES[s]",
          "    fired = None",
          "    if f >= 0:  # counted even if the new state's drive turns out to be a fault: it did fire",
          "        fired = LABELS[f]",
          "        self.coverage[fired] += 1",
          "    self.fired = fired",
          "    if v - v != 0.0 or w - w != 0.0:",
          "        return self._non_finite(state, v, w)",
          "    if v > LIM_V: v = LIM_V",
          "    elif v < -LIM_V: v = -LIM_V",
          "    if w > LIM_W: w = LIM_W",
          "    elif w < -LIM_W: w = -LIM_W",
          "    if self.trace is not None:",
          "        self.trace.append(TraceEntry(t, state, fired, v, w))",
          "    return NEW(Command, (v, w, state, fired, None))"]
    return "\n".join(L) + "\n", names, labels, slots_of


class CompiledController(BaseController):
    """The same behaviour as Controller, as generated straight-line Python: no transitions Machine."""

    backend = "compiled"

    def __init__(self, spec: MachineSpec, *, trace: bool = False):
        super().__init__(spec, trace=trace)
        self._setup(spec)
        self.reset()

    def _rebuild(self, spec: MachineSpec) -> None:
        trace, coverage, faults = self.trace, self.coverage, self.faults
        BaseController.__init__(self, spec, trace=False)
        self.trace, self.coverage, self.faults = trace, coverage, faults
        self._setup(spec)

    def _set_state(self, state: str) -> None:
        self._si = self._names.index(state)

    def _setup(self, spec: MachineSpec) -> None:
        self.source, names, labels, slots_of = generate(spec)
        self._names = names
        self._slots_of = slots_of
        namespace = {"__builtins__": {}, **codegen.HELPERS, "NAMES": tuple(names), "LABELS": tuple(labels),
                     "LIM_V": self._lim_v, "LIM_W": self._lim_w, "Command": Command, "TraceEntry": TraceEntry,
                     "ObservationError": ObservationError, "str": str, "type": type, "int": int,
                     "float": float, "tuple": tuple, "list": list, "len": len, "TABLE": tuple(self._table),
                     "NEW": tuple.__new__}
        code = compile(self.source, f"<thymio_fsm compiled {spec.name}>", "exec")
        exec(code, namespace)  # noqa: S102 - source generated above from checked trees; no user text
        self._step = namespace["step"]
        self.held = [None] * sum(len(v) for v in slots_of.values())
        initial = spec.states[spec.initial]
        idx = tuple(a.index for a in initial.on_enter)

        def on_enter_initial(c):
            for i in idx:
                c.snap[i] = [c.x, c.y, c.yaw, c.t]
        self._on_enter_initial = on_enter_initial if idx else None
        self.machine = None  # the transitions Machine exists only in the transitions backend

    @property
    def state(self) -> str:
        return self._names[self._si]

    def reset(self) -> None:
        self._si = self._names.index(self.spec.initial)
        self._reset_fields()

    def _current_slots(self):
        return self._slots_of.get(self._si, ())

    def step(self, obs: Observation) -> Command:
        """Advance one control tick and return what the motors should do until the next one."""
        return self._step(self, obs)
