"""A machine's LEDs and sounds in its Aseba program (thymio_fsm/aseba/lights.py): constant
intensities are set when the state shown changes, run-time ones on every tick, each group through
its native; the sound actions call theirs. An LED a state does not set keeps its value; every LED
starts off. On the VM (Aseba Playground), the test mode reports the LED row and the tick's sound,
and they are the reference's on every tick; a lit machine's robot program laps and decides as the
reference does."""
from __future__ import annotations

import json
import textwrap

import pytest

import thymio_fsm
from thymio_fsm.aseba.compile import compile_machine
from thymio_fsm.aseba.robot import compile_for_robot
from tests.backends.test_aseba_robot import MACHINES, _cli, decisions_and_commands, needs_playground

LIT = textwrap.dedent("""
    extends: LINE
    name: line_lit
    states:
      look_left: {leds: {top: [32, 32, 0]}, on_enter: [snapshot look_start, sound system 3]}
      follow_left: {leds: {top: [0, 32, 0], circle: [0, 0, 0, 0, 0, 0, 40, -1]}}
      follow_right:
        leds: {top: [0, 0, 32], circle: [0, 0, 32, 0, 0, 0, 0, 0]}
        transitions:
          - {to: search_right, when: raw(left) > line_seen and raw(right) > line_seen, do: ["tone 440 Hz 0.5 s"]}
    """).replace("LINE", str(MACHINES / "line_follower.yaml"))


@pytest.fixture
def lit(tmp_path):
    path = tmp_path / "line_lit.yaml"
    path.write_text(LIT)
    return path


def test_constant_leds_and_sounds_compile_to_the_natives(lit):
    code = compile_for_robot(thymio_fsm.load_spec(lit)).code
    # the first tick: every LED 0 and every group the machine lights called dark, then the entry sound
    start = code[code.index("if started == 0 then"):code.index("    else", code.index("if started == 0 then"))]
    assert "led[i] = 0" in start and "call leds.top(led[0], led[1], led[2])" in start
    assert "call leds.circle(led[9], led[10], led[11], led[12], led[13], led[14], led[15], led[16])" in start
    assert "call sound.system(3)" in start
    # a state's constant LEDs are set from a table when the state shown changes, as the robot shows them
    # (40 -> 32, -1 -> 0), -1 where the state keeps an LED as it is
    assert "if st != lit then" in code and "led[ls[i]] = lj" in code
    assert "var ls[11] = [0, 1, 2, 9, 10, 11, 12, 13, 14, 15, 16]" in code
    table = [int(v) for v in code.split("var lt[")[1].split("= [")[1].split("]")[0].split(",")]
    names = list(thymio_fsm.load_spec(lit).states)
    row = table[names.index("follow_left") * 11:][:11]
    assert row == [0, 32, 0, 0, 0, 0, 0, 0, 0, 32, 0]
    assert table[names.index("wander") * 11:][:11] == [-1] * 11
    assert "leds.bottom" not in code  # no state lights them
    assert "call sound.freq(440, 30)" in code  # 0.5 s in 1/60 s


def test_an_led_of_run_time_values_is_computed_every_tick_rounded_down_and_held_to_0_32(lit, tmp_path):
    bad = tmp_path / "computed.yaml"
    bad.write_text(LIT.replace("top: [0, 32, 0]", 'top: [0, "raw(left) / 16 - 8", 0]'))
    code = compile_machine(thymio_fsm.load_spec(bad)).code
    block = code[code.index("LEDs of run-time values, each tick"):]
    assert "led[1] = ((r[0] - 128) * 32 / 512)" in block  # 1/16 exactly, truncated: the floor of what is >= 0
    assert "if led[1] < 0 then" in block and "if led[1] > 32 then" in block
    assert "call leds.top(led[0], led[1], led[2])" in block


@needs_playground
@pytest.mark.fidelity  # a lap on the VM (CI runs it)
def test_a_lit_machine_runs_on_the_vm_and_decides_as_the_reference(lit, tmp_path):
    trace = tmp_path / "oval.csv"
    r = _cli("run", str(lit), "--track", "oval", "--robot", "thymio2_enki", "--sim", "playground", "--laps", "1",
             "--json", "--trace", str(trace), timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["laps"] == 1
    program = compile_for_robot(thymio_fsm.load_spec(lit))
    n, decided, beyond = decisions_and_commands(str(lit), str(trace), {}, program)
    assert n > 300 and decided == 0 and not beyond, (n, decided, beyond[:3])
