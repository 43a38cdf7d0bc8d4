"""Issue 27, first part: a machine compiled to Aseba (thymio_fsm/aseba), proved in fixed point at
compile time, and run on the real Aseba VM in Aseba Playground, where it must take the reference
backend's states and transitions on every tick and give its commands within the compiler's bound.
The Playground tests skip, with the install line, where Debian's aseba package is missing."""
from __future__ import annotations

import math

import pytest
from hypothesis import example, given, settings, strategies as st

import thymio_fsm
from thymio_fsm import DefinitionError
from thymio_fsm.aseba import compile_machine
from thymio_fsm.backends.plan import lower
from thymio_fsm.lang.tree import Num, Param
from thymio_fsm.aseba import fixed as X
from thymio_fsm.aseba.expressions import Emitter
from thymio_fsm.aseba.vm import Playground, missing, on_the_grid, run_trace
from thymio_fsm.testing import sensor_traces
from tests.support import MACHINES
from tests.support.budget import budget

COMPILED = ["square_track", "line_follower", "no_adjust", "fast_exit", "stress_exit_fast", "stress_turn_100", "lost_robot",
            "square_laps", "firmware_line", "square_lit"]


@pytest.mark.parametrize("name", COMPILED)
def test_the_shipped_machines_compile_and_fit_the_robot(name):
    program = compile_machine(thymio_fsm.load_spec(MACHINES / f"{name}.yaml"))
    assert program.words <= 620  # EPFL's Thymio II: words of user variables
    assert "onevent obs" in program.code and "emit dec [st, f, v, w" in program.code  # then LEDs and sound, if any
    assert "<=" not in program.source.split("<node", 1)[1]  # the code is XML-escaped inside the .aesl


def test_the_compiler_reports_each_thresholds_quantisation():
    notes = compile_machine(thymio_fsm.load_spec(MACHINES / "square_track.yaml")).notes
    assert "advance->turn: dist(lane_end) >= 0.197 m -> 197.0 mm, compared as squares in units of 16 mm^2" \
           " (error under 5.0 mm)" in notes
    assert any(n.startswith("exit->align: 915.667 -> 915 units of 1") and n.endswith("exact") for n in notes)


@pytest.mark.parametrize("name", [n for n in COMPILED if n != "firmware_line"])  # its one drive is an if()
def test_every_constant_drive_of_a_shipped_machine_keeps_nine_tenths_of_itself_on_the_vm(name):
    """The drive's worst-case error is small beside the drive itself, not merely bounded: square_track's
    align creeps at 0.5 mm/s, which the VM's first unit of 1 mm/s made 0 (its reported error was the
    whole creep), and without the creep the align cannot see the heading (docs/aseba.md)."""
    spec = thymio_fsm.load_spec(MACHINES / f"{name}.yaml")
    program, plan = compile_machine(spec), lower(spec)
    checked = 0
    for st in plan.states:
        for tree, error in zip((st.v, st.w), program.drive_error[st.name]):
            value = tree.value if isinstance(tree, (Num, Param)) else 0  # a constant drive
            if value != 0:
                assert error <= 0.1 * abs(value), (st.name, value, error)
                checked += 1
    assert checked >= 2


def test_a_constant_drive_that_the_vm_would_round_to_no_motion_is_refused_at_its_place():
    text = "sensors: [left]\nstates:\n  s:\n    drive: {v: 0.00002, w: 0}\n    terminal: true\n"
    with pytest.raises(DefinitionError) as info:
        compile_machine(thymio_fsm.loads_spec(text, "creep.yaml"))
    assert "creep.yaml:3:3: cannot compile to Aseba: s.v: the drive 2e-05 m/s is 0 in the VM's units of 0.1 mm/s, " \
           "so the robot would not move at all; make it at least 5e-05 m/s, or 0" in str(info.value)


@pytest.mark.parametrize("name, where, why", [
    ("clock.yaml", "clock.yaml:7:9", "t, the absolute time, outgrows 16 bits after 327 s on the VM, so it "
                                     "compiles only compared with a constant or as t - s.t (the time since "
                                     "snapshot s); compare time_in_state instead"),
    ("product.yaml", "product.yaml:3:3", "s.v: 1e-06 * raw(left) * raw(left) multiplies two run-time quantities"),
    ("mod.yaml", "mod.yaml:3:3", "s.v: raw(left) % 7.5: '%' compiles only of an exact quantity by a constant "
                                 "that is a whole number of its units (raw(left) % 100)"),
])
def test_what_cannot_be_compiled_is_an_error_at_its_place_saying_why(name, where, why):
    inline = {"clock.yaml": "sensors: [left]\nparams: {late: 5 s}\nstates:\n  s:\n    drive: {v: 0, w: 0}\n"
                            "    transitions:\n      - to: s\n        when: t * 2 >= late\n",
              "product.yaml": "sensors: [left]\nstates:\n  s:\n    drive: {v: \"0.000001 * raw(left) * raw(left)\", w: 0}\n"
                            "    terminal: true\n",
              "mod.yaml": "sensors: [left]\nstates:\n  s:\n    drive: {v: 0.001 * (raw(left) % 7.5), w: 0}\n"
                          "    terminal: true\n"}
    with pytest.raises(DefinitionError) as info:
        spec = thymio_fsm.loads_spec(inline[name], name) if name in inline else \
            thymio_fsm.load_spec(MACHINES / f"{name}.yaml")
        compile_machine(spec)
    message = str(info.value)
    assert message.endswith(f"{where}: cannot compile to Aseba: " + message.split(": cannot compile to Aseba: ")[1])
    assert why in message


@budget(ci=300, dev=2000, soak=20000)
@given(scale=st.sampled_from([X.MM, X.BINARY_ANGLE, X.CENTISECOND, X.COUNT, 0.003, 1 / 150]),
       c=st.floats(-500, 500, allow_nan=False), op=st.sampled_from(["<", "<=", ">", ">="]),
       i=st.integers(-2000, 2000))
@example(scale=X.COUNT, c=915.6666666666666, op="<=", i=915)
@example(scale=X.MM, c=math.inf, op="<", i=3)  # found on the VM run: a param of 1 / 0 crashed the compiler
@example(scale=X.MM, c=-math.inf, op=">=", i=3)
@example(scale=X.MM, c=math.nan, op="<=", i=3)
@example(scale=X.MM, c=0.197, op=">=", i=197)
def test_a_comparison_with_a_constant_is_exact_in_the_vms_integers(scale, c, op, i):
    """i * scale op c decides as the compiled integer comparison does, for every integer the
    quantity can take: the constant is rounded the way that keeps the answer."""
    x = X.Fx("q", scale, -2000, 2000)
    code = Emitter(("left",)).against(x, op, c, "row")
    want = {"<": i * scale < c, "<=": i * scale <= c, ">": i * scale > c, ">=": i * scale >= c}[op]
    got = eval(code.replace("q", str(i)).replace("1 == 1", "True").replace("1 == 0", "False"))  # noqa: S307 - ours
    if not (math.isfinite(c) and math.isclose(i * scale, c, rel_tol=1e-12, abs_tol=1e-12)):  # a tie: float rounding
        assert got == want, (code, i * scale, c)


def test_a_sum_that_would_outgrow_16_bits_is_computed_in_coarser_units_never_wrapped():
    a = X.Fx("a", X.MM, 0, 30000)
    out = X.add(a, a, "v")
    assert (out.code, out.scale, out.lo, out.hi) == ("((a / 2) + (a / 2))", 2 * X.MM, 0, 30000)
    assert out.err == pytest.approx(4 * X.MM)  # a unit of 2 mm lost on each side


needs_playground = pytest.mark.skipif(missing() is not None, reason=str(missing()))


def _decide(spec, program, traces):
    """Every trace's ticks on the VM (one Playground, the program loaded afresh for each trace) and
    on the reference, side by side."""
    names, rows = list(spec.states), []
    with Playground() as pg:
        for trace in traces:
            pg.load(program.source)
            grid = on_the_grid(trace)
            with pg.link() as link:
                decisions = run_trace(link, grid)
            ref = thymio_fsm.Controller(spec)
            for obs, (state, fired, v, w, *outputs) in zip(grid, decisions):
                cmd = ref.step(obs)
                rows.append((obs, cmd, names[state], fired, v * X.UNIT_SPEED, w * X.UNIT_ANGULAR, outputs))
    return rows


def outputs_of(cmd, lit: bool, sounds: bool) -> list[int]:
    """What the test mode's dec reports after the drive (compile.dec_outputs), from a reference Command."""
    out = list(cmd.leds.row) if lit else []
    if sounds:
        s = cmd.sound
        out += [0, 0, 0] if s is None else [1, int(s.value), 0] if s.kind == "system" else \
            [2, int(round(s.value)), max(1, min(32767, round(s.duration * 60)))]
    return out


@needs_playground
def test_a_machine_with_no_colours_compiles_to_a_program_the_vm_loads_and_runs():
    """Found by the VM conformance run: a machine that classifies nothing has one colour run (none),
    and its classify was an 'else' with no 'if' ("Expecting string, found else")."""
    spec = thymio_fsm.loads_spec("states:\n  a:\n    drive: {v: 0.0001 * raw(left), w: 0}\n"
                                 "    transitions: [{to: b, when: raw(left) > 500}]\n  b: {terminal: true}\n")
    assert spec.colours == {}
    program = compile_machine(spec)
    trace = [thymio_fsm.Observation(0.1 * k, (400 + 50 * k, 400), (0.0, 0.0, 0.0)) for k in range(4)]
    with Playground() as pg:
        pg.load(program.source)
        with pg.link() as link:
            decisions = run_trace(link, on_the_grid(trace))
    assert [lower(spec).states[d[0]].name for d in decisions] == ["a", "a", "a", "b"]


@needs_playground
@pytest.mark.conformance  # CI runs it (.ci/run): 2,880 ticks on the VM, about a minute
@pytest.mark.parametrize("name", ["square_track", "line_follower", "no_adjust", "fast_exit", "lost_robot",
                                  "firmware_line", "square_laps", "square_lit"])
def test_on_the_real_vm_a_machine_takes_the_references_states_and_transitions_on_every_tick(name):
    """... and, where it has them, its variables (read back through what they decide), its LEDs
    and its sounds, exactly: every write to a variable is exact on the VM (memory.py)."""
    spec = thymio_fsm.load_spec(MACHINES / f"{name}.yaml")
    program = compile_machine(spec)
    traces = []

    @settings(max_examples=4, database=None, deadline=None, derandomize=True)
    @given(sensor_traces(spec, length=180))
    def draw(trace):
        traces.append(trace)
    draw()
    labels = lower(spec).labels  # the VM reports a fired row by its number in the tick plan
    rows = _decide(spec, program, traces)
    assert len(rows) >= 600  # four traces of 180 ticks
    lit, sounds = any(st.leds for st in spec.states.values()), spec.plays_sounds
    for k, (obs, cmd, state, fired, v, w, outputs) in enumerate(rows):
        where = f"tick {k} at t={obs.t:.2f} with readings {obs.ground}"
        assert state == cmd.state, f"{where}: the VM is in {state}, the reference in {cmd.state}"
        assert (labels[fired] if fired >= 0 else None) == cmd.fired, f"{where}: fired row {fired} against {cmd.fired}"
        ev, ew = program.drive_error[cmd.state]
        assert abs(v - cmd.v) <= ev + 1e-9 and abs(w - cmd.w) <= ew + 1e-9, \
            f"{where}: command ({v}, {w}) against ({cmd.v}, {cmd.w}) beyond the bound ({ev:g}, {ew:g})"
        assert outputs == outputs_of(cmd, lit, sounds), f"{where}: LEDs and sound {outputs} against {cmd.leds}, {cmd.sound}"


class CInt(int):
    """An integer with the VM's arithmetic: division and % truncate toward zero, as C's do."""

    def _wrap(self, v):
        return CInt(v)

    def __add__(self, o): return CInt(int(self) + int(o))
    def __radd__(self, o): return CInt(int(o) + int(self))
    def __sub__(self, o): return CInt(int(self) - int(o))
    def __rsub__(self, o): return CInt(int(o) - int(self))
    def __mul__(self, o): return CInt(int(self) * int(o))
    def __rmul__(self, o): return CInt(int(o) * int(self))
    def __neg__(self): return CInt(-int(self))
    def __truediv__(self, o): return CInt(int(math.copysign(abs(int(self)) // abs(int(o)), int(self) * int(o))))
    def __mod__(self, o): return CInt(int(math.fmod(int(self), int(o))))


@budget(ci=300, dev=2000, soak=20000)
@given(lo=st.integers(-32768, 32767), span=st.integers(0, 65535), scale=st.sampled_from([X.MM, X.BINARY_ANGLE, 0.003]),
       target=st.sampled_from([X.MM, X.BINARY_ANGLE, X.CENTISECOND, 0.0005, 0.01, 7e-5]), data=st.data())
def test_a_rescale_stays_in_its_proved_bounds_and_within_its_error(lo, span, scale, target, data):
    """The integer code a rescale emits, run with the VM's arithmetic on any value of its input,
    lands in the bounds the compiler proved, and within ``err`` of the exact real value."""
    hi = min(32767, lo + span)
    try:
        out = X.rescale(X.Fx("a", scale, lo, hi), target, "q")
    except X.Overflow:
        return  # refused, with its reason: nothing to check
    i = data.draw(st.integers(lo, hi))
    got = int(eval(out.code, {"a": CInt(i)}))  # noqa: S307 - the compiler's own arithmetic, on one integer
    assert out.lo <= got <= out.hi and -32768 <= got <= 32767, (out, i, got)
    assert abs(got * out.scale - i * scale) <= out.err + 1e-12, (out, i, got)


@budget(ci=300, dev=2000, soak=20000)
@given(a=st.tuples(st.integers(-32768, 32767), st.integers(0, 65535)),
       b=st.tuples(st.integers(-32768, 32767), st.integers(0, 65535)), sign=st.sampled_from([1, -1]), data=st.data())
def test_a_sum_stays_in_16_bits_whatever_its_inputs_by_coarser_units_never_by_wrapping(a, b, sign, data):
    (alo, aspan), (blo, bspan) = a, b
    x = X.Fx("a", X.MM, alo, min(32767, alo + aspan))
    y = X.Fx("b", X.MM, blo, min(32767, blo + bspan))
    out = X.add(x, y, "q", sign)
    i, j = data.draw(st.integers(x.lo, x.hi)), data.draw(st.integers(y.lo, y.hi))
    got = int(eval(out.code, {"a": CInt(i), "b": CInt(j)}))  # noqa: S307
    assert out.lo <= got <= out.hi and -32768 <= got <= 32767
    assert abs(got * out.scale - (i + sign * j) * X.MM) <= out.err + 1e-12


@needs_playground
@pytest.mark.conformance  # CI runs it (.ci/run): random machines of the compiled subset, about a minute
def test_on_the_real_vm_random_machines_take_the_references_states_and_transitions():
    from thymio_fsm.testing import machines
    found = []

    @settings(max_examples=300, database=None, deadline=None, derandomize=True,
              suppress_health_check=list(__import__("hypothesis").HealthCheck))
    @given(st.data())
    def draw(data):  # both halves: with variables, inputs, LEDs and sounds, and without
        spec = thymio_fsm.loads_spec(data.draw(machines()))
        trace = data.draw(sensor_traces(spec, length=180))
        try:
            found.append((spec, compile_machine(spec), trace))
        except DefinitionError:
            pass  # outside the compiled subset: said, at its place, by the compiler
    draw()
    assert len(found) >= 12
    ticks = with_memory = 0
    with Playground() as pg:
        for spec, program, trace in found:
            pg.load(program.source)
            grid = on_the_grid(trace)
            with pg.link() as link:
                decisions = run_trace(link, grid)
            ref, names, labels = thymio_fsm.Controller(spec), list(spec.states), lower(spec).labels
            lit, sounds = any(st.leds for st in spec.states.values()), spec.plays_sounds
            for k, (obs, (state, fired, v, w, *outputs)) in enumerate(zip(grid, decisions)):
                try:
                    cmd = ref.step(obs)
                except thymio_fsm.ThymioFSMError:
                    break  # the reference faults (a non-finite drive): the VM has no such tick
                ticks += 1
                ev, ew = program.drive_error[cmd.state]
                assert (names[state], labels[fired] if fired >= 0 else None) == (cmd.state, cmd.fired), (spec.name, k)
                assert abs(v * X.UNIT_SPEED - cmd.v) <= ev + 1e-9 and abs(w * X.UNIT_ANGULAR - cmd.w) <= ew + 1e-9
                assert outputs == outputs_of(cmd, lit, sounds), (spec.name, k, outputs, cmd.leds, cmd.sound)
                with_memory += bool(spec.vars)
    print(f"{len(found)} of 300 random machines compiled; {ticks} ticks agree on the VM, {with_memory} of them "
          "of machines with variables")
    assert with_memory >= 500
    assert ticks >= 2000  # the issue's floor for CI


@budget(ci=60, dev=1000, soak=10000)
@given(st.data())
def test_any_machine_compiles_or_is_refused_at_its_place_never_a_crash(data):
    """The compiler is total over the language: a Program, or a DefinitionError at a place of the
    machine's file (the conformance suite's random machines draw every construct)."""
    from thymio_fsm.testing import machines
    spec = thymio_fsm.loads_spec(data.draw(machines()), "random.yaml")
    try:
        program = compile_machine(spec)
    except DefinitionError as exc:
        assert all(p.loc.path == "random.yaml" and p.loc.line >= 1 for p in exc.problems)
        assert "cannot compile to Aseba: " in str(exc)
        return
    assert program.words <= 620 and program.code.count("onevent obs") == 1


def test_a_killed_harness_leaves_no_playground_behind():
    """Playground ends with the process that started it (PR_SET_PDEATHSIG), and at exit."""
    if missing() is not None:
        pytest.skip(missing())
    import subprocess
    import sys
    import time
    code = ("from thymio_fsm.aseba.vm import Playground\nimport os, sys, time\npg = Playground(speed_up=None)\n"
            "print(pg.proc.pid, flush=True)\ntime.sleep(60)\n")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(child.stdout.readline())
    finally:
        child.kill()
        child.wait(timeout=10)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/stat") as fh:
                if fh.read().split()[2] == "Z":
                    break  # a zombie of a dead parent: it has exited
        except FileNotFoundError:
            break
        time.sleep(0.1)
    else:
        pytest.fail(f"Playground {pid} outlived the killed harness")


@budget(ci=200, dev=2000, soak=20000)
@given(text=st.sampled_from(["0.5 - yaw", "yaw - 0.5", "yaw + 3.2", "-2 + yaw", "yaw - s.yaw", "s.yaw - yaw + 1"]),
       yaw=st.integers(-32768, 32767), snap=st.integers(-32768, 32767))
@example(text="0.5 - yaw", yaw=1000, snap=0)  # c - x was compiled as -(x + c): sin(0.5 - yaw) had the wrong sign
def test_an_angle_in_cos_or_sin_is_its_binary_angle_mod_one_turn(text, yaw, snap):
    """The angle the VM gives math.sin, wrapped to 16 bits as the VM's arithmetic does, is the exact
    angle modulo a turn, within its reported error."""
    doc = f"snapshots: [s]\nstates:\n  a:\n    drive: {{v: 0, w: \"sin({text})\"}}\n    terminal: true\n"
    tree = thymio_fsm.loads_spec(doc).states["a"].w.args[0]
    angle = Emitter(("left", "right")).periodic(tree, "a.w")
    got = int(eval(angle.code, {"yaw": CInt(yaw), "sa": [CInt(snap)]}))  # noqa: S307 - the compiler's own code
    got = (got + 32768) % 65536 - 32768
    exact = eval(text.replace("s.yaw", "SNAP"), {"yaw": yaw * X.BINARY_ANGLE, "SNAP": snap * X.BINARY_ANGLE})  # noqa: S307
    diff = math.remainder(got * X.BINARY_ANGLE - exact, 2 * math.pi)
    assert abs(diff) <= angle.err + 1e-9, (text, angle.code, got, exact)


def _vm_sqrt(pre: list[str], u: int) -> int:
    """The statements Emitter.sqrt emits, run with the VM's integer arithmetic for the input ``u``."""
    m = int(pre[0].split(" * ")[1]) if " * " in pre[0] else 1
    shift = int(pre[1].split("= ")[1])
    src, j = u * m, shift
    assert -32768 <= src <= 32767
    while src < 8192 and j > 0:
        src, j = src * 4, j - 1
        assert src <= 32767  # the loop only multiplies what is below 8192
    out = math.isqrt(src) << j
    assert out <= 32767
    return out


@budget(ci=300, dev=3000, soak=30000)
@given(lo=st.integers(0, 32767), span=st.integers(0, 32767), scale=st.sampled_from([X.MM, X.CENTISECOND, 1e-5, 0.37]),
       data=st.data())
@example(lo=0, span=0, scale=X.MM, data=None).via("a root of 0 alone once looped for ever in the compiler")
def test_a_square_root_on_the_vm_stays_in_its_bounds_and_within_its_absolute_and_relative_error(lo, span, scale, data):
    hi = min(32767, lo + span)
    em = Emitter(("left",))
    root = em.sqrt(X.Fx("u", scale, lo, hi), "sqrt(u)", "s.w")
    u = data.draw(st.integers(lo, hi), label="u") if data is not None else lo
    got = _vm_sqrt(em.pre, u)
    exact = math.sqrt(u * scale)
    assert root.lo <= got <= root.hi
    assert abs(got * root.scale - exact) <= root.err + 1e-12
    if root.rel:
        assert abs(got * root.scale - exact) <= root.rel * exact + 1e-12
