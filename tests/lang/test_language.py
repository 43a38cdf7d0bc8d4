"""The language's features, each on a small document: what loads, what it means, what warns."""
from __future__ import annotations

import math
import textwrap

import pytest

import thymio_fsm
from thymio_fsm import DefinitionError, Observation


def doc(text: str) -> str:
    return textwrap.dedent(text)


def obs(t, left=862, right=862, pose=(0.0, 0.0, 0.0)):
    return Observation(t, {"left": left, "right": right}, pose)


def test_states_named_like_yaml11_booleans_stay_names():
    ctrl = thymio_fsm.loads(doc("""
        states:
          on:
            transitions: [{to: off, when: left == red}]
          off:
            transitions: [{to: yes, when: left == blue}]
          yes:
            transitions: [{to: on, when: true}]
        """))
    assert list(ctrl.spec.states) == ["on", "off", "yes"]
    assert ctrl.step(obs(0, left=730)).state == "off"
    assert ctrl.step(obs(0.1, left=862)).state == "yes"
    assert ctrl.step(obs(0.2)).state == "on"


def test_params_with_units_are_converted_to_si():
    spec = thymio_fsm.loads_spec(doc("""
        params: {a: 0.01 m/s, b: 20 deg, c: 0.3 rad, d: 5 cm, e: 300 ms, f: 2}
        states:
          s:
            drive: {v: a + d / e * f, w: (b + c) / e}
            terminal: true
        """))
    p = {k: v.value for k, v in spec.params.items()}
    assert p == pytest.approx({"a": 0.01, "b": math.radians(20), "c": 0.3, "d": 0.05, "e": 0.3, "f": 2.0})
    assert spec.params["a"].dimension == "speed" and spec.params["f"].dimension is None


SPEED_DOC = doc("""
    params: {exit_speed: 0.01 m/s, gain: 2}
    states:
      s:
        drive: {v: exit_speed * gain, w: 0}
        terminal: true
    """)


@pytest.mark.parametrize("value, expected", [(0.1, 0.2), ("0.1", 0.2), ("10 cm/s", 0.2), ("5 mm/s", 0.01)])
def test_overrides_replace_params(value, expected):
    ctrl = thymio_fsm.loads(SPEED_DOC, overrides={"exit_speed": value})
    assert ctrl.step(obs(0)).v == pytest.approx(expected)


@pytest.mark.parametrize("overrides, fragment", [
    ({"exit_sped": 0.1}, "did you mean 'exit_speed'"),
    ({"exit_speed": "fast"}, "expected a number"),
    ({"exit_speed": "20 deg"}, "is a speed (m/s), not an angle (rad)"),
    ({"gain": "3 m"}, "is a plain number, not a length (m)"),
    ({"exit_speed": True}, "bool"),
])
def test_bad_overrides_are_definition_errors(overrides, fragment):
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.loads(SPEED_DOC, "speed.yaml", overrides=overrides)
    assert fragment in str(info.value)
    assert str(info.value).startswith("speed.yaml:")


def test_sensor_names_mean_classified_colours_and_raw_gives_readings():
    ctrl = thymio_fsm.loads(doc("""
        colour_tolerance: 40
        states:
          s:
            drive: {v: raw(left) / 1000, w: 0}
            transitions: [{to: red_seen, when: left == red and right != red}]
          red_seen: {terminal: true}
        """))
    cmd = ctrl.step(obs(0, left=771, right=862))  # 41 from red: outside tolerance, so not red
    assert cmd.state == "s" and cmd.v == pytest.approx(0.771)
    assert ctrl.colour_of("left") == "unknown"
    assert ctrl.step(obs(0.1, left=769, right=862)).state == "red_seen"


def test_nearest_colour_wins_when_tolerances_overlap():
    spec = thymio_fsm.loads_spec(doc("""
        colours: {blue: 862, red: 730, green: 672, floor: 1023}
        colour_tolerance: 100
        states: {s: {terminal: true}}
        """))
    ctrl = thymio_fsm.Controller(spec)
    ctrl.step(obs(0, left=705, right=690))  # red 730, green 672: 705 is nearer red, 690 nearer green
    assert (ctrl.colour_of("left"), ctrl.colour_of("right")) == ("red", "green")
    close = [w.message for w in spec.warnings if "apart" in w.message]
    assert any("'red' (730) and 'green' (672) are 58 apart" in m for m in close), "issue 10: validate says so"


def test_snapshots_copy_the_pose_and_expose_fields():
    ctrl = thymio_fsm.loads(doc("""
        params: {per_s: 1 s}   # the drive shows a length and an angle: a drive takes m/s and rad/s
        snapshots: [mark]
        states:
          s:
            drive: {v: dist(mark) / per_s, w: turned(mark) / per_s}
            transitions: [{to: s, when: left == red, do: [snapshot mark]}]
        """))
    ctrl.step(obs(0, pose=(1.0, 2.0, 0.5)))  # snapshots start at the first pose
    cmd = ctrl.step(obs(1, pose=(4.0, 6.0, 0.7)))
    assert (cmd.v, cmd.w) == pytest.approx((5.0, 0.2))
    ctrl.step(obs(2, left=730, pose=(4.0, 6.0, 3.0)))  # re-snapshot at this pose
    assert ctrl.snap[0] == [4.0, 6.0, 3.0, 2.0]
    cmd = ctrl.step(obs(3, pose=(4.0, 6.0, -3.0)))
    assert cmd.w == pytest.approx(2 * math.pi - 6.0), "turned() wraps across +-pi"


def test_debounce_in_ticks_and_seconds():
    ctrl = thymio_fsm.loads(doc("""
        states:
          a:
            transitions: [{to: b, when: left == red, for: 3 ticks}]
          b:
            transitions: [{to: a, when: left == blue, for: 0.3 s}]
        """))
    states = [ctrl.step(obs(k / 10, left=730 if k in (0, 1, 3, 4, 5) else 862)).state for k in range(7)]
    # red on 0,1 (broken by 2), then red on 3,4,5: fires on the third consecutive tick
    assert states[:6] == ["a", "a", "a", "a", "a", "b"]
    # blue from t=0.6: holds at 0.6, 0.7, 0.8, 0.9 -> 0.3 s after it began, at t=0.9
    more = [ctrl.step(obs(k / 10, left=862)).state for k in range(7, 10)]
    assert more == ["b", "b", "a"]


def test_always_transitions_come_first_and_respect_exceptions():
    ctrl = thymio_fsm.loads(doc("""
        always:
          - {to: safe, when: left == floor and right == floor, except: [safe]}
        states:
          run:
            transitions: [{to: other, when: left == floor}]
          other:
            transitions: [{to: run, when: true}]
          safe:
            transitions: [{to: run, when: left == blue}]
        """))
    assert ctrl.step(obs(0, 1023, 1023)).state == "safe"  # the always transition wins over run->other
    assert ctrl.step(obs(0.1, 1023, 1023)).fired is None   # excepted in 'safe'
    assert ctrl.step(obs(0.2)).state == "run"


def test_time_and_ticks_in_state():
    ctrl = thymio_fsm.loads(doc("""
        params: {per_s: 1 s}   # the drive shows a time and a count: a drive takes m/s and rad/s
        states:
          a:
            drive: {v: time_in_state / per_s, w: ticks_in_state / per_s}
            transitions: [{to: b, when: ticks_in_state >= 2}]
          b:
            drive: {v: time_in_state / per_s, w: ticks_in_state / per_s}
            transitions: [{to: a, when: time_in_state >= 0.5}]
        """))
    cmds = [ctrl.step(obs(k * 0.25)) for k in range(6)]
    assert [c.state for c in cmds] == ["a", "a", "b", "b", "a", "a"]
    assert [(c.v, c.w) for c in cmds[:3]] == [(0.0, 0), (0.25, 1), (0.0, 0)]


def test_extends_merges_and_null_deletes(machine_file):
    machine_file(doc("""
        params: {speed: 0.1 m/s, unused_later: 1}
        states:
          a:
            drive: {v: speed, w: unused_later}
            transitions: [{to: b, when: left == red}]
          b:
            transitions: [{to: a, when: left == blue}]
        """), "base.yaml")
    child = machine_file(doc("""
        extends: base.yaml
        params: {speed: 0.2 m/s, unused_later: null}
        states:
          a:
            drive: {w: 0}
        """), "child.yaml")
    spec = thymio_fsm.load_spec(child)
    assert spec.params["speed"].value == 0.2 and "unused_later" not in spec.params
    assert spec.states["a"].transitions[0].dest == "b"


def test_errors_in_a_base_file_name_the_base_file(machine_file):
    machine_file("states:\n  a:\n    transitions: [{to: nowhere}]\n", "base.yaml")
    child = machine_file("extends: base.yaml\n", "child.yaml")
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.load(child)
    assert str(info.value).startswith(str(child.parent / "base.yaml") + ":3:")


def test_extends_cycle_is_reported(machine_file):
    machine_file("extends: b.yaml\nstates: {s: {terminal: true}}\n", "a.yaml")
    b = machine_file("extends: a.yaml\n", "b.yaml")
    with pytest.raises(DefinitionError, match="cycle"):
        thymio_fsm.load(b)


@pytest.mark.parametrize("text, fragment", [
    ("""
     params: {p: 1, q: 2}
     states: {s: {drive: {v: p}, terminal: true}}
     """, "param 'q' is never used"),
    ("""
     params: {per_s: 1 s}
     snapshots: [m]
     states: {s: {drive: {v: dist(m) / per_s}, terminal: true}}
     """, "snapshot 'm' is never taken"),
    ("""
     states:
       s:
         transitions:
           - {to: u, when: left == red}
           - {to: u, when: left == red and right == red}
       u: {}
     """, "can never fire"),
    ("""
     states:
       s:
         transitions: [{to: u}, {to: s, when: left == red}]
       u: {}
     """, "state 'u' has no way out"),
])
def test_warnings_do_not_stop_loading(text, fragment):
    spec = thymio_fsm.loads_spec(doc(text))
    assert any(fragment in w.message for w in spec.warnings), spec.warnings


def test_terminal_state_silences_no_way_out():
    spec = thymio_fsm.loads_spec(doc("""
        states:
          s: {transitions: [{to: done, when: left == red}]}
          done: {terminal: true}
        """))
    assert spec.warnings == ()


def test_no_silent_bool_keys():
    spec = thymio_fsm.loads_spec(doc("""
        params: {on: 1, no: 2}
        states: {s: {drive: {v: on, w: no}, terminal: true}}
        """))
    assert set(spec.params) == {"on", "no"}


def test_a_machine_of_one_state_is_a_reactive_controller_and_is_not_warned_it_has_no_way_out():
    """machines/explorer.yaml is one state with no transition, and runs for ever as the firmware's
    explorer does; a state with no way out among others still gets the warning (above)."""
    spec = thymio_fsm.loads_spec("states:\n  only:\n    drive: {v: 0.05, w: 0}\n")
    assert not [w for w in spec.warnings if "no way out" in w.message]
    two = thymio_fsm.loads_spec("states:\n  a:\n    transitions: [{to: b, when: t > 1}]\n  b: {}\n")
    assert [w for w in two.warnings if "state 'b' has no way out" in w.message]
