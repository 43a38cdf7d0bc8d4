"""Replaying recorded traces through edited machines, and swapping a machine in while it runs."""
from __future__ import annotations

import pytest

import thymio_fsm
from thymio_fsm import DefinitionError, Observation
from thymio_fsm.cli import main
from thymio_fsm.replay import replay
from thymio_fsm.traces import read_trace
from tests.support import MACHINES

SQUARE = MACHINES / "square_track.yaml"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("trace") / "run.csv"
    assert main(["run", str(SQUARE), "--laps", "2", "--seed", "3", "--trace", str(path), "--json"]) == 0
    return path


def test_the_recording_machine_replays_with_no_difference(recorded, capsys):
    assert main(["replay", str(SQUARE), str(recorded)]) == 0
    assert "the same decisions as recorded" in capsys.readouterr().out


def test_an_edit_on_purpose_shows_where_decisions_change(recorded, tmp_path, capsys):
    edited = tmp_path / "edited.yaml"
    edited.write_text(f"extends: {SQUARE}\nparams:\n  advance: 0.15 m\n")
    assert main(["replay", str(edited), str(recorded), "--recorded-with", str(SQUARE), "--limit", "3"]) == 1
    out = capsys.readouterr().out
    ticks = read_trace(str(recorded))
    diffs = replay(thymio_fsm.load(edited), ticks)
    first = diffs[0]
    assert first.recorded.state == "advance" and first.state == "turn" and first.fired == "advance->turn"
    assert f"the first at tick {first.tick}" in out
    assert "when dist(lane_end) >= advance" in out, "the guard that fired"
    before = [d for d in diffs if d.tick < first.tick]
    assert before == [], "nothing differs before the edited guard first fires"


def test_a_bad_trace_file_is_a_located_error(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("t,odom_x\n0,0\n")
    with pytest.raises(DefinitionError, match="lacks"):
        read_trace(str(p))


def drive(ctrl, readings, n, t0=0.0):
    cmd = None
    for k in range(n):
        cmd = ctrl.step(Observation(t0 + k * 0.1, readings, (0.01 * k, 0.0, 0.0)))
    return cmd


@pytest.mark.parametrize("backend", ["transitions", "compiled"])
def test_reload_keeps_the_state_and_snapshots(backend, tmp_path):
    ctrl = thymio_fsm.load(SQUARE, backend=backend)
    drive(ctrl, (862, 862), 5)
    assert ctrl.state == "forward"
    lane_end = list(ctrl.snap[0])
    edited = tmp_path / "edited.yaml"
    edited.write_text(f"extends: {SQUARE}\nparams:\n  cruise_speed: 0.05 m/s\n")
    assert ctrl.reload(edited) == "forward"
    assert ctrl.snap[0] == lane_end
    cmd = ctrl.step(Observation(0.5, (862, 862), (0.05, 0.0, 0.0)))
    assert cmd.state == "forward" and cmd.v == 0.05, "the edit takes effect on the next tick"


@pytest.mark.parametrize("backend", ["transitions", "compiled"])
def test_reload_without_the_running_state_moves_to_reload_state(backend, tmp_path):
    ctrl = thymio_fsm.load(SQUARE, backend=backend)
    drive(ctrl, (862, 862), 3)
    edited = tmp_path / "edited.yaml"
    edited.write_text(SQUARE.read_text().replace("  forward:", "  cruise:").replace("to: forward", "to: cruise")
                      .replace("$schema=../", "$schema=../../"))
    assert ctrl.reload(edited) == "look_around"
    assert ctrl.step(Observation(0.3, (862, 862), (0.03, 0.0, 0.0))).state == "cruise"


@pytest.mark.parametrize("backend", ["transitions", "compiled"])
def test_an_invalid_edit_is_rejected_and_the_old_machine_keeps_running(backend, tmp_path):
    ctrl = thymio_fsm.load(SQUARE, backend=backend)
    drive(ctrl, (862, 862), 3)
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"extends: {SQUARE}\nparams:\n  cruise_speed: fast\n")
    with pytest.raises(DefinitionError, match="cruise_speed"):
        ctrl.reload(bad)
    cmd = ctrl.step(Observation(0.3, (862, 862), (0.03, 0.0, 0.0)))
    assert cmd.state == "forward" and cmd.v == 0.1
    gone = tmp_path / "gone.yaml"
    gone.write_text("states:\n  only: {terminal: true}\n")
    with pytest.raises(DefinitionError, match="reload_state"):
        ctrl.reload(gone)
    assert ctrl.step(Observation(0.4, (862, 862), (0.04, 0.0, 0.0))).state == "forward"


def test_a_machines_other_inputs_are_trace_columns_and_replay_as_they_were(tmp_path, capsys):
    """Found on firmware_line's first replay: its buttons were not in the trace, and replay stopped
    with an observation error. Now each input is an input_<name> column, a pressed button in a robot
    log decides as it did, and a trace without the columns is a UsageError saying which one."""
    path = tmp_path / "line.csv"
    line = MACHINES / "firmware_line.yaml"
    assert main(["run", str(line), "--track", "oval", "--laps", "1", "--trace", str(path), "--json"]) == 0
    head = path.read_text().splitlines()[0].split(",")
    assert head[head.index("ground_right") + 1:head.index("state")] == [
        "input_button_backward", "input_button_forward", "input_button_left", "input_button_right"]
    capsys.readouterr()
    assert main(["replay", str(line), str(path)]) == 0
    assert "the same decisions as recorded" in capsys.readouterr().out
    # backward + forward held from tick 100 on: the recorded run did not press them, so the replay
    # calibrates where the recording followed the line
    rows = path.read_text().splitlines()
    col = head.index("input_button_backward")
    pressed = [",".join(c if i not in (col, col + 1) or k < 100 else "1.0" for i, c in enumerate(r.split(",")))
               for k, r in enumerate(rows[1:])]
    edited = tmp_path / "pressed.csv"
    edited.write_text("\n".join([rows[0], *pressed]) + "\n")
    diffs = replay(thymio_fsm.load(line), read_trace(str(edited)))
    assert diffs and diffs[0].tick == 100 and diffs[0].state == "calibrating"
    # a trace without the columns (written before they were): which column, and what to do
    bare = tmp_path / "bare.csv"
    keep = [i for i, h in enumerate(head) if not h.startswith("input_")]
    bare.write_text("\n".join(",".join(r.split(",")[i] for i in keep) for r in rows) + "\n")
    assert main(["replay", str(line), str(bare)]) == 2
    assert "the trace has no input_button_backward column, and the machine reads button_backward" \
        in capsys.readouterr().err
