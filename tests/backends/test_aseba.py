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
from thymio_fsm.aseba import fixed as X
from thymio_fsm.aseba.expressions import Emitter
from thymio_fsm.aseba.vm import Playground, missing, on_the_grid, run_trace
from thymio_fsm.testing import sensor_traces
from tests.support import MACHINES
from tests.support.budget import budget

COMPILED = ["square_track", "line_follower", "no_adjust", "stress_exit_fast", "stress_turn_100"]


@pytest.mark.parametrize("name", COMPILED)
def test_the_shipped_machines_compile_and_fit_the_robot(name):
    program = compile_machine(thymio_fsm.load_spec(MACHINES / f"{name}.yaml"))
    assert program.words <= 620  # EPFL's Thymio II: words of user variables
    assert "onevent obs" in program.code and "emit dec [st, f, v, w]" in program.code
    assert "<=" not in program.source.split("<node", 1)[1]  # the code is XML-escaped inside the .aesl


def test_the_compiler_reports_each_thresholds_quantisation():
    notes = compile_machine(thymio_fsm.load_spec(MACHINES / "square_track.yaml")).notes
    assert "advance->turn: dist(lane_end) >= 0.197 m -> 197.0 mm, compared as squares in units of 16 mm^2" \
           " (error under 5.0 mm)" in notes
    assert any(n.startswith("exit->align: 915.667 -> 915 units of 1") and n.endswith("exact") for n in notes)


@pytest.mark.parametrize("name, where, why", [
    ("lost_robot", "machines/lost_robot.yaml:36:9", "t, the absolute time, outgrows 16 bits after 327 s on the VM; "
                                                    "compare time_in_state instead"),
    ("fast_exit", "machines/fast_exit.yaml:20:3", "turn.w: it can reach -16383..49152 on the VM, outside its 16-bit"),
])
def test_what_cannot_be_compiled_is_an_error_at_its_place_saying_why(name, where, why):
    with pytest.raises(DefinitionError) as info:
        compile_machine(thymio_fsm.load_spec(MACHINES / f"{name}.yaml"))
    message = str(info.value)
    assert message.endswith(f"{where}: cannot compile to Aseba: " + message.split(": cannot compile to Aseba: ")[1])
    assert why in message


@budget(ci=300, dev=2000, soak=20000)
@given(scale=st.sampled_from([X.MM, X.BINARY_ANGLE, X.CENTISECOND, X.COUNT, 0.003, 1 / 150]),
       c=st.floats(-500, 500, allow_nan=False), op=st.sampled_from(["<", "<=", ">", ">="]),
       i=st.integers(-2000, 2000))
@example(scale=X.COUNT, c=915.6666666666666, op="<=", i=915)
@example(scale=X.MM, c=0.197, op=">=", i=197)
def test_a_comparison_with_a_constant_is_exact_in_the_vms_integers(scale, c, op, i):
    """i * scale op c decides as the compiled integer comparison does, for every integer the
    quantity can take: the constant is rounded the way that keeps the answer."""
    x = X.Fx("q", scale, -2000, 2000)
    code = Emitter(("left",)).against(x, op, c, "row")
    want = {"<": i * scale < c, "<=": i * scale <= c, ">": i * scale > c, ">=": i * scale >= c}[op]
    got = eval(code.replace("q", str(i)).replace("1 == 1", "True").replace("1 == 0", "False"))  # noqa: S307 - ours
    if not math.isclose(i * scale, c, rel_tol=1e-12, abs_tol=1e-12):  # at a tie, float rounding decides both
        assert got == want, (code, i * scale, c)


def test_a_sum_that_can_outgrow_16_bits_is_refused_not_wrapped():
    a = X.Fx("a", X.MM, 0, 30000)
    with pytest.raises(X.Overflow, match="v: it can reach 0..60000 on the VM, outside its 16-bit range"):
        X.add(a, a, "v")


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
            for obs, (state, fired, v, w) in zip(grid, decisions):
                cmd = ref.step(obs)
                rows.append((obs, cmd, names[state], fired, v * X.UNIT_SPEED, w * X.UNIT_ANGULAR))
    return rows


@needs_playground
@pytest.mark.slow
@pytest.mark.parametrize("name", ["square_track", "line_follower", "no_adjust"])
def test_on_the_real_vm_a_machine_takes_the_references_states_and_transitions_on_every_tick(name):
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
    assert len(rows) >= 600  # three machines: at least 1,800 ticks on the VM in all
    for k, (obs, cmd, state, fired, v, w) in enumerate(rows):
        where = f"tick {k} at t={obs.t:.2f} with readings {obs.ground}"
        assert state == cmd.state, f"{where}: the VM is in {state}, the reference in {cmd.state}"
        assert (labels[fired] if fired >= 0 else None) == cmd.fired, f"{where}: fired row {fired} against {cmd.fired}"
        ev, ew = program.drive_error[cmd.state]
        assert abs(v - cmd.v) <= ev + 1e-9 and abs(w - cmd.w) <= ew + 1e-9, \
            f"{where}: command ({v}, {w}) against ({cmd.v}, {cmd.w}) beyond the bound ({ev:g}, {ew:g})"
