"""A machine as the Aseba program that runs on the Thymio by itself (``thymio-fsm aseba``).

Around the tick (compile.py, the same as the test mode's) it adds what the tethered adapter
(thymio_fsm/adapters/thymio.py) does on the computer:

- **odometry** on ``onevent motor`` (100 Hz), from ``motor.left.speed`` and ``motor.right.speed``
  and the robot's speed scale, into ``x``, ``y`` (mm) and ``yaw`` (binary angle); each step's
  fraction of a unit is kept in an accumulator, so a slow wheel (the report's 0.01 m/s exit,
  0.1 mm a step) still moves the pose;
- **the tick** on ``onevent prox`` (the ground sensors' 10 Hz), or on timer 0 at a given rate;
  ``dt`` and ``t`` come from the motor events' count (10 ms each);
- **the motors**: the command as wheel speeds (v -+ w * wheel_base / 2), each clipped to the
  robot's limit as the firmware and the simulator do, in motor units;
- **a trace**: the event ``trace`` each tick [time in 10 ms (wrapping), state, fired row, the
  readings, x, y, yaw, v, w, the other inputs], which ``thymio-fsm thymio --untethered`` and ``run --sim playground``
  write as a trace CSV;
- **the other inputs** a machine declares, read as each tick begins: ``prox.horizontal[k]``, the
  ``button.*`` variables, and a tap since the last tick (``onevent tap``);
- **start and stop**: the event ``go`` [x mm, y mm, yaw] restarts the machine from that pose;
  ``stop``, or the centre button (unless the machine reads it), stops the motors and the machine. With ``start="load"`` (the
  default) the machine starts at the pose (0, 0, 0) as soon as it is loaded, as a Thymio program does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..thymio2 import SPEED_PER_UNIT, TARGET_LIMIT, WHEEL_BASE
from ..errors import DefinitionError, Location, Problem, UsageError
from ..lang.sensors import aseba_variable
from ..lang.spec import MachineSpec
from . import fixed as X
from .compile import Program, aesl, compile_tick, words_of
from .fixed import Overflow

MOTOR_PERIOD = 0.01  # s: the motor event's period (firmware motor.c), one unit of the program's clock
SPEED_CAP = 1000  # motor units: the firmware accepts targets to +-1000; a measured speed is clamped there


@dataclass(frozen=True)
class RobotTarget:
    """What the program needs to know of the robot (the tethered adapter's options, same names)."""

    speed_per_unit: float = SPEED_PER_UNIT  # m/s per motor unit: calibrate's figure, or a user's own
    wheel_base: float = WHEEL_BASE  # m
    max_wheel_speed: float = TARGET_LIMIT * SPEED_PER_UNIT  # m/s: each wheel is clipped here
    ground: str | None = None  # prox.ground.delta or prox.ground.reflected; None: the machine's ground_value
    sensor_index: tuple | None = None  # prox.ground index of each machine sensor; None: by name (left 0, right 1)
    rate: float | None = None  # Hz of the tick on timer 0; None: on each prox event (10 Hz)
    start: str = "load"  # "load": run once loaded; "go": wait for the go event

    def check(self) -> None:
        for name in ("speed_per_unit", "wheel_base", "max_wheel_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise UsageError(f"{name} must be a positive number, got {value!r}")
        if self.ground not in (None, "delta", "reflected"):
            raise UsageError(f"ground must be 'delta' or 'reflected', got {self.ground!r}")
        if self.start not in ("load", "go"):
            raise UsageError(f"start must be 'load' or 'go', got {self.start!r}")
        if self.rate is not None and not (math.isfinite(self.rate) and 1.0 <= self.rate <= 100.0):
            raise UsageError(f"a tick rate of {self.rate!r} Hz: the timer gives 1 to 100 Hz (its period is whole ms)")


def sensor_indices(spec: MachineSpec, target: RobotTarget) -> tuple[int, ...]:
    if target.sensor_index is not None:
        idx = tuple(int(i) for i in target.sensor_index)
        if len(idx) != len(spec.sensors) or any(i not in (0, 1) for i in idx):
            raise UsageError(f"sensor_index {idx}: one of 0 (left) and 1 (right) for each of the machine's "
                             f"sensors {', '.join(spec.sensors)}")
        return idx
    names = {"left": 0, "right": 1}
    unknown = [s for s in spec.sensors if s not in names]
    if unknown:
        raise DefinitionError([Problem(Location(spec.path, 1, 1),
                                       f"the Thymio's ground sensors are left (0) and right (1); this machine reads "
                                       f"{', '.join(unknown)}: name its sensors so, or give each one's index")])
    return tuple(names[s] for s in spec.sensors)


def _fine(limit: int, per_unit: float) -> tuple[int, int]:
    """(F, K): the accumulator's units per output unit (a power of two) and muldiv's divisor, such
    that ``speed * trig / K`` is one motor period's motion in 1/F units and every sum fits 16 bits."""
    for shift in range(13, -1, -1):
        f = 1 << shift
        k = round(1.0 / (per_unit * f))
        if 1 <= k <= X.INT_MAX and limit * 32767 // k + f <= X.INT_MAX:
            return f, k
    raise Overflow(f"no 16-bit odometry for {per_unit:g} units a step per motor unit")


def odometry(target: RobotTarget) -> tuple[list[str], list[str], list[str]]:
    """The motor event's odometry: (declarations, statements, notes)."""
    s, b = target.speed_per_unit, target.wheel_base
    # a step's travel in mm of (left + right) speed units times a trig value of 32767
    fx, kx = _fine(2 * SPEED_CAP, s * MOTOR_PERIOD / 2 / X.MM / 32767)
    # a step's turn in binary angle units of (right - left) speed units: muldiv(d, P, 1024) / G
    per = s * MOTOR_PERIOD / b / X.BINARY_ANGLE  # binary angle units per unit of right - left
    g = 1
    while g < 4096 and 2 * SPEED_CAP * per * (2 * g) + 2 * g <= X.INT_MAX:  # |af + a step| stays in 16 bits
        g *= 2
    p = round(per * g * 1024)
    if not 1 <= p or 2 * SPEED_CAP * p > 2 ** 31 - 1:
        raise Overflow(f"no 16-bit heading for a speed scale of {s:g} m/s per unit and a wheel base of {b:g} m")
    decl = ["var now = 0", "var ms[2]", "var fr[3]  # the fraction of a unit of x, y and yaw", "var q = 0",
            "var oa[2]", "var ob[2]", "var oc[2]", "var od[2]"]
    body = ["onevent motor  # 100 Hz: the clock and the odometry",
            "    now = now + 1  # 10 ms a step; wraps, and a difference of two stays right",
            "    ms[0] = motor.left.speed", "    ms[1] = motor.right.speed",
            "    for i in 0:1 do", f"        if ms[i] > {SPEED_CAP} then", f"            ms[i] = {SPEED_CAP}",
            f"        elseif ms[i] < -{SPEED_CAP} then", f"            ms[i] = -{SPEED_CAP}", "        end", "    end",
            # math.muldiv works on every element: both are set, since a 0 divisor stops the VM (and a
            # program's variables are not cleared by a load, so a second load would hide it)
            "    oa[0] = ms[1] - ms[0]", "    oa[1] = 0", f"    ob[0] = {p}", "    ob[1] = 0", "    oc[0] = 1024",
            "    oc[1] = 1024", "    call math.muldiv(od, oa, ob, oc)",
            "    fr[2] = fr[2] + od[0]", f"    q = fr[2] / {g}", "    yaw = yaw + q  # wraps as the angle does",
            f"    fr[2] = fr[2] - q * {g}",
            "    oa[0] = yaw", "    oa[1] = yaw - 16384  # cos(yaw - pi / 2) is sin(yaw)", "    call math.cos(ob, oa)",
            "    oa[0] = ms[0] + ms[1]", "    oa[1] = oa[0]", f"    oc[0] = {kx}", f"    oc[1] = {kx}",
            "    call math.muldiv(od, oa, ob, oc)",
            "    for i in 0:1 do", "        fr[i] = fr[i] + od[i]", f"        q = fr[i] / {fx}", "        p[i] = p[i] + q",
            f"        fr[i] = fr[i] - q * {fx}", "        if p[i] > 16383 then", "            p[i] = 16383",
            "        elseif p[i] < -16383 then", "            p[i] = -16383", "        end", "    end"]
    step_mm = 2 * SPEED_CAP * s * MOTOR_PERIOD / 2 / X.MM
    notes = [f"odometry: travel in 1/{fx} mm a motor step (muldiv by {kx}, {abs(1 / kx - s * MOTOR_PERIOD / 2 / X.MM / 32767 * fx) * kx:.3%} "
             f"scale error), heading in 1/{g} binary angle units ({abs(p / 1024 / g - per) / per:.3%} scale error); "
             f"a step moves at most {step_mm:.2f} mm; x and y stay within +-16.383 m"]
    return decl, body, notes


def _ratio(r: float) -> tuple[int, int]:
    """(P, D): r as P / D with D a power of two of at least 2 (motors halves it) and P in 16 bits."""
    d = 1 << 14
    while d > 2 and round(r * d) > X.INT_MAX:
        d >>= 1
    if round(r * d) > X.INT_MAX:
        raise Overflow(f"no 16-bit motor scale for {r:g} motor units per 0.1 mm/s")
    return round(r * d), d


def motors(target: RobotTarget, v_max: int, w_max: int) -> tuple[list[str], list[str], list[str]]:
    """The command in v (0.1 mm/s) and w (mrad/s) as motor targets, each wheel clipped (sim/physics's
    wheel_speeds): (declarations, statements, notes). Both terms are math.muldiv's 32-bit products."""
    s, b = target.speed_per_unit, target.wheel_base
    r_v, r_w = X.UNIT_SPEED / s, X.UNIT_ANGULAR * b / 2 / s  # motor units per 0.1 mm/s of v, per mrad/s of w
    (pv, dv), (pw, dw) = _ratio(r_v), _ratio(r_w)
    # each term within 8000 units, so that twice their sum fits; v beyond that is clipped first, which
    # changes nothing: |w| <= 32.767 rad/s, so such a v already puts both wheels past any limit, on v's side
    v_top, w_top = min(v_max, int(8000 / r_v)), min(w_max, int(8000 / r_w))
    k = int(math.floor(min(target.max_wheel_speed, SPEED_CAP * s) / s))
    out = ["    oa[0] = v", "    oa[1] = w"]
    decl = []
    if (v_top, w_top) != (v_max, w_max):  # else both are within their tops already (the limits, compile.py)
        out += ["    for i in 0:1 do  # each within its top (motors' docstring)",
                "        if oa[i] > mt[i] then", "            oa[i] = mt[i]", "        elseif oa[i] < -mt[i] then",
                "            oa[i] = -mt[i]", "        end", "    end"]
        decl = [f"var mt[2] = [{v_top}, {w_top}]"]
    # in half units (the divisors halved), then rounded half away from 0, as the tethered adapter rounds:
    # truncation would make every turn under one unit (about 7 mrad/s) no turn at all
    out += [f"    ob[0] = {pv}", f"    ob[1] = {pw}",
            f"    oc[0] = {dv // 2}", f"    oc[1] = {dw // 2}", "    call math.muldiv(od, oa, ob, oc)",
            "    oa[0] = od[0] - od[1]", "    oa[1] = od[0] + od[1]", "    for i in 0:1 do",
            "        if oa[i] > 0 then", "            oa[i] = (oa[i] + 1) / 2", "        else",
            "            oa[i] = (oa[i] - 1) / 2", "        end",
            f"        if oa[i] > {k} then", f"            oa[i] = {k}", f"        elseif oa[i] < -{k} then",
            f"            oa[i] = -{k}", "        end", "    end", "    motor.left.target = oa[0]",
            "    motor.right.target = oa[1]"]
    # two truncations of half a unit each, the rounding's half unit, and the two ratios
    err = 1.5 + v_top * abs(pv / dv - r_v) + w_top * abs(pw / dw - r_w)
    return decl, out, [f"motor targets: v x {pv}/{dv} -+ w x {pw}/{dw}, rounded, within {err:.2f} motor units "
                       f"of (v -+ w b / 2) / {s * 1000:g} mm/s, each clipped at {k}"]


def compile_for_robot(spec: MachineSpec, target: RobotTarget = RobotTarget()) -> Program:
    """The program that runs a machine on the Thymio by itself, or DefinitionError at the construct
    (or the size) that does not fit. A target without a rate ticks at the machine's own ``rate:``
    (on timer 0), or on each prox event when the machine gives none or 10 Hz."""
    from dataclasses import replace
    if target.rate is None and spec.rate not in (None, 10.0):
        target = replace(target, rate=spec.rate)
    if target.ground is None:
        target = replace(target, ground=spec.ground_value)
    target.check()
    index = sensor_indices(spec, target)
    tick = compile_tick(spec)
    plan, n = tick.plan, len(spec.sensors)
    try:
        o_decl, o_body, o_notes = odometry(target)
        m_decl, m_body, m_notes = motors(target, *tick.top)
    except Overflow as exc:
        raise DefinitionError([Problem(Location(spec.path, 1, 1), f"cannot compile to Aseba: {exc}")]) from None
    taps = any(kind == "tap" for _, kind in spec.inputs)
    decl = tick.decl + o_decl + m_decl + ["var last = 0", f"var running = {1 if target.start == 'load' else 0}",
                                          *(["var tapped = 0"] if taps else [])]
    words = words_of(spec, decl)
    if target.rate is None:
        head = ["onevent prox  # the tick, at the ground sensors' 10 Hz"]
        init = []
    else:
        head = [f"onevent timer0  # the tick, at {target.rate:g} Hz"]
        init = [f"timer.period[0] = {round(1000 / target.rate)}"]
    body = head + ["    if running == 1 then", "        callsub tick", "    end", ""]
    body += ["sub tick", "    dt = now - last", "    last = now",
             f"    if tt > {X.INT_MAX} - dt then", f"        tt = {X.INT_MAX}", "    else", "        tt = tt + dt", "    end"]
    body += [f"    r[{i}] = prox.ground.{target.ground}[{j}]" for i, j in enumerate(index)]
    body += _read_inputs(spec)
    body += tick.body + m_body
    body += ["    emit trace [now, st, f, " + "".join(f"r[{i}], " for i in range(n)) + "p[0], p[1], yaw, v, w"
             + "".join(f", inp[{k}]" for k in range(len(spec.inputs))) + "]", ""]
    body += o_body + [""]
    body += ["onevent go  # [x mm, y mm, yaw]: the machine starts again from this pose",
             "    p[0] = event.args[0]", "    p[1] = event.args[1]", "    yaw = event.args[2]", "    fr = [0, 0, 0]", f"    st = {plan.initial}", "    started = 0", "    tt = 0", "    last = now",
             "    running = 1", "", "onevent stop", "    callsub halt", ""]
    if ("button_centre", "button") not in spec.inputs:  # a machine that reads the centre button keeps it
        body += ["onevent button.center", "    if button.center == 1 then", "        callsub halt", "    end", ""]
    body += ["sub halt  # motors off, the machine stopped", "    running = 0", "    motor.left.target = 0",
             "    motor.right.target = 0", "", *tick.subs]
    if taps:
        body += ["", "onevent tap  # the accelerometer's: held for the next tick", "    tapped = 1"]
    code = "\n".join([f"# {spec.name}: compiled by thymio-fsm from {spec.path}, to run on the Thymio",
                      "# states: " + ", ".join(f"{i} {st.name}" for i, st in enumerate(plan.states)),
                      f"# robot: {target.speed_per_unit * 1000:g} mm/s per motor unit, wheel base "
                      f"{target.wheel_base * 100:g} cm, wheels clipped at {target.max_wheel_speed * 100:g} cm/s; "
                      f"ground sensors prox.ground.{target.ground}",
                      "# the centre button stops it", *decl, *init, "", *body])
    source = aesl(code, [("trace", n + 8 + len(spec.inputs)), ("go", 3), ("stop", 0)])
    return Program(source, code, words, tick.notes + o_notes + m_notes, tick.drive_error, tuple(spec.sensors),
                   plan.names, tuple(plan.labels), tuple(name for name, _ in spec.inputs))




def _read_inputs(spec: MachineSpec) -> list[str]:
    """The machine's other inputs into ``inp[]``, in its order, as the tick begins: a proximity
    sensor's ``prox.horizontal[k]``, a button's ``button.*`` (1 while held), and a tap since the last
    tick (``onevent tap`` sets it; the tick that reads it clears it)."""
    out = []
    for k, (name, kind) in enumerate(spec.inputs):
        if kind == "tap":
            out += [f"    inp[{k}] = tapped  # tap", "    tapped = 0"]
        else:
            base = name[len("button_"):] if kind == "button" else name
            out.append(f"    inp[{k}] = {aseba_variable(kind, base)}  # {name}")
    return out


__all__ = ["RobotTarget", "compile_for_robot", "odometry", "motors", "MOTOR_PERIOD"]
