"""Variables (``vars:``) and the machine's rate (``rate:``): what loads, what each write means on
every backend, and each mistake refused at its place (docs/language.md, "Variables")."""
from __future__ import annotations

import math
import textwrap

import pytest

import thymio_fsm
from tests.support.refusals import refused_at
from thymio_fsm import DefinitionError, Observation

COUNTER = textwrap.dedent("""
    vars:
      laps_done: {value: 0, min: 0, max: 3}
      last_side: 0
      level: {value: 300, min: 0, max: 1023}
    states:
      drive:
        drive: {v: 0.01 * laps_done, w: 0.001 * last_side}
        on_enter: [add laps_done 1]
        every_tick: [set last_side = raw(left) - level]
        transitions:
          - to: corner
            when: left == red
            do: [set level = raw(right), set last_side = last_side + 1]
      corner:
        drive: {v: 0, w: 0.5}
        transitions:
          - to: drive
            when: left == blue
    """)


def obs(t, left=862, right=862):
    return Observation(t, (left, right), (0.0, 0.0, 0.0))


@pytest.mark.parametrize("backend", thymio_fsm.BACKENDS)
def test_writes_run_in_the_plans_order_and_are_held_to_their_bounds_on_every_backend(backend):
    ctrl = thymio_fsm.backend_class(backend)(thymio_fsm.loads_spec(COUNTER))
    # first tick: the initial state's entry write runs (0 -> 1), then every_tick reads the reading
    cmd = ctrl.step(obs(0.0, left=862))
    assert list(ctrl.mem) == [1.0, 562.0, 300.0]
    assert math.isclose(cmd.v, 0.01) and math.isclose(cmd.w, 0.562)
    # the row's 'do' runs in order, each write seeing the one before: level, then last_side + 1
    ctrl.step(obs(0.1, left=730, right=700))
    assert list(ctrl.mem) == [1.0, 563.0, 700.0]
    for k in range(8):  # each return to 'drive' adds one, but laps_done stops at its max, 3
        ctrl.step(obs(0.2 + 0.2 * k, left=862))
        ctrl.step(obs(0.3 + 0.2 * k, left=730, right=700))
    assert ctrl.mem[0] == 3.0


@pytest.mark.parametrize("backend", thymio_fsm.BACKENDS)
def test_reset_puts_every_variable_back_to_its_initial_value(backend):
    ctrl = thymio_fsm.backend_class(backend)(thymio_fsm.loads_spec(COUNTER))
    ctrl.step(obs(0.0))
    ctrl.step(obs(0.1, left=730))
    ctrl.reset()
    assert list(ctrl.mem) == [0.0, 0.0, 300.0]


def test_a_reload_keeps_the_values_of_the_variables_it_still_has(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text(COUNTER)
    ctrl = thymio_fsm.load(str(path))
    ctrl.step(obs(0.0))
    ctrl.step(obs(0.1, left=730, right=700))
    path.write_text(COUNTER.replace("  level: {value: 300, min: 0, max: 1023}\n",
                                    "  level: {value: 300, min: 0, max: 1023}\n  spare: 7\n")
                    .replace("drive: {v: 0.01 * laps_done,", "drive: {v: 0.01 * laps_done + 0 * spare,")
                    .replace("on_enter: [add laps_done 1]", "on_enter: [add laps_done 1, set spare = 1]"))
    ctrl.reload(str(path))
    assert list(ctrl.mem) == [1.0, 563.0, 700.0, 7.0]


def test_add_without_an_amount_adds_one_and_a_var_with_a_unit_is_that_dimension():
    spec = thymio_fsm.loads_spec(textwrap.dedent("""
        params: {step: 5 cm, period: 100 s}
        vars: {count: 0, travelled: 0 m}
        states:
          a:
            drive: {v: "0.001 * count + travelled / period", w: 0}
            every_tick: [add count, add travelled step]
        """))
    assert spec.vars["travelled"].dimension == "length"
    ctrl = thymio_fsm.backend_class("transitions")(spec)
    ctrl.step(obs(0.0))
    ctrl.step(obs(0.1))
    assert list(ctrl.mem) == [2.0, pytest.approx(0.1)]


def test_the_machines_rate_is_read_in_hertz():
    spec = thymio_fsm.loads_spec("rate: 50 Hz\nstates: {a: {}}\n")
    assert spec.rate == 50.0
    assert thymio_fsm.loads_spec("states: {a: {}}\n").rate is None


BAD = [
    ("a length into an angle",
     "vars: {heading: 0 rad}\nstates:\n  a:\n    every_tick: [set heading = dist(s)]\n    drive: {v: 0, w: 0.1 * heading / 1 s}\nsnapshots: [s]\n",
     4, 32, "is a length (m), but variable 'heading' is an angle"),
    ("an undeclared variable",
     "vars: {count: 0}\nstates:\n  a:\n    every_tick: [add cuont 1]\n    drive: {v: 0.01 * count, w: 0}\n",
     4, 22, "unknown variable 'cuont'; did you mean 'count'"),
    ("'add' of a length without its amount",
     "vars: {gone: 0 m}\nstates:\n  a:\n    every_tick: [add gone]\n    drive: {v: gone / 1 s, w: 0}\n",
     4, 18, "'add gone' adds 1, but gone is a length"),
    ("a var named like a param",
     "params: {k: 1}\nvars: {k: 0}\nstates: {a: {drive: {v: 0.01 * k, w: 0}}}\n",
     1, 1, "'k' is both a param and a variable"),
    ("an initial value that is a reading",
     "vars: {level: raw(left)}\nstates: {a: {}}\n",
     1, 15, "a variable starts at a constant"),
    ("an initial value outside its bounds",
     "vars: {n: {value: 5, min: 0, max: 3}}\nstates: {a: {every_tick: [add n 1], drive: {v: 0.01 * n, w: 0}}}\n",
     1, 19, "variable 'n' = 5 is outside its range"),
    ("a 'set' without '='",
     "vars: {n: 0}\nstates: {a: {every_tick: [set n 1], drive: {v: 0.01 * n, w: 0}}}\n",
     2, 27, "write 'set NAME = EXPR'"),
    ("a bad expression in a write, its column",
     "vars: {n: 0}\nstates: {a: {every_tick: [set n = 1 +], drive: {v: 0.01 * n, w: 0}}}\n",
     2, 38, "every_tick"),
    ("a rate that is not one",
     "rate: 50 m\nstates: {a: {}}\n", 1, 7, "'rate' must be a rate from 1 Hz to 1000 Hz"),
    ("a rate too fast",
     "rate: 5000 Hz\nstates: {a: {}}\n", 1, 7, "from 1 Hz to 1000 Hz"),
]


@pytest.mark.parametrize("what, text, line, col, fragment", BAD, ids=[b[0] for b in BAD])
def test_each_mistake_is_refused_at_its_place_saying_what_would_be_right(what, text, line, col, fragment):
    refused_at(text, line, col, fragment)


def test_unused_variables_warn():
    spec = thymio_fsm.loads_spec("vars: {a: 0, b: 0, c: 0}\nstates:\n  s:\n    every_tick: [add b 1]\n"
                                 "    drive: {v: 0.01 * c, w: 0}\n")
    said = " | ".join(p.message for p in spec.warnings)
    assert "variable 'a' is never written nor read" in said
    assert "variable 'b' is written but never read" in said
    assert "variable 'c' is never written" in said and "make it a param" in said


def test_variables_compile_to_aseba_in_units_that_make_every_write_exact():
    """Each variable's scale is its dimension's unit made finer until every write is a whole number
    of it; the range is its bounds, or +-16383 units, saturating, where it declares none."""
    from thymio_fsm.aseba.compile import compile_tick
    notes = compile_tick(thymio_fsm.loads_spec(COUNTER, "counter.yaml")).notes
    assert "var laps_done: units of 1, 0 to 3 (its bounds), every write exact" in notes
    assert "var last_side: units of 1, -16383 to 16383 (no bounds declared: held there, saturating), every write exact" \
        in notes
    halves = compile_tick(thymio_fsm.loads_spec(COUNTER.replace("set level = raw(right)",
                                                                "set level = (raw(left) + raw(right)) / 2"))).notes
    assert "var level: units of 0.5, 0 to 1023 (its bounds), every write exact" in halves


@pytest.mark.parametrize("write, why", [
    ("set level = raw(right) / 3", "no whole number of the variable's"),  # thirds: no power of 2 holds them
    ("set level = 1000 / (1 + raw(right))", "its error is up to"),  # a muldiv's quotient rounds
])
def test_a_write_that_would_round_on_the_vm_is_refused_at_its_variable(write, why):
    from thymio_fsm.aseba.compile import compile_tick
    spec = thymio_fsm.loads_spec(COUNTER.replace("set level = raw(right)", write), "counter.yaml")
    with pytest.raises(DefinitionError) as err:
        compile_tick(spec)
    message = str(err.value)
    assert message.startswith("counter.yaml:14:14: cannot compile to Aseba: var level: a write to it is not exact")  # at the action
    assert why in message and "only exact writes compile" in message
