"""Issue 25: ``thymio-fsm compare`` on two traces and on a machine against its edit: both lap tables,
and the first tick where the runs' decisions differ (checked here against the traces themselves)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from sim.engine.traceio import read_trace
from tests.support import MACHINES
from thymio_fsm.cli import main

SQUARE = str(MACHINES / "square_track.yaml")


def first_difference(a, b):
    n = min(len(a.t), len(b.t))
    return next(k for k in range(n) if (a.state[k], a.fired[k], a.v[k], a.w[k]) != (b.state[k], b.fired[k], b.v[k], b.w[k]))


@pytest.fixture
def edit(tmp_path):
    path = tmp_path / "edit.yaml"
    path.write_text(f"extends: {SQUARE}\nname: my_edit\nparams:\n  exit_speed: 0.02 m/s\n")
    return path


def run_json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_machine_against_its_edit_parts_where_the_edit_first_acts(tmp_path, edit, capsys):
    trace = tmp_path / "base.csv"
    assert main(["run", SQUARE, "--laps", "2", "--trace", str(trace)]) == 0
    capsys.readouterr()
    got = run_json(capsys, ["compare", str(trace), str(edit)])
    base = read_trace(str(trace))
    first_exit = base.state.index("exit")  # the edit changes the exit speed: its first exit tick
    assert got["first_different_decision"] == first_exit
    assert got["a"]["laps"] == 2 and got["b"]["laps"] == 2
    # the same with both as machines, run here on the same seed and start
    both = run_json(capsys, ["compare", SQUARE, str(edit), "--laps", "2"])
    assert both["first_different_decision"] == first_exit


def test_two_traces_part_at_the_first_tick_their_decisions_differ(tmp_path, capsys):
    a, b = tmp_path / "s0.csv", tmp_path / "s1.csv"
    for seed, path in ((0, a), (1, b)):
        assert main(["run", SQUARE, "--laps", "1", "--seed", str(seed), "--trace", str(path)]) == 0
    capsys.readouterr()
    got = run_json(capsys, ["compare", str(a), str(b)])
    ta, tb = read_trace(str(a)), read_trace(str(b))
    assert got["first_different_decision"] == first_difference(ta, tb)
    n = min(len(ta.t), len(tb.t))
    apart = np.flatnonzero(np.hypot(ta.x[:n] - tb.x[:n], ta.y[:n] - tb.y[:n]) > 0.01)
    assert got["paths_part"] == (int(apart[0]) if len(apart) else None)


def test_a_trace_against_the_machine_that_made_it_never_parts(tmp_path, capsys):
    # the machine reruns under the trace's recorded seed, start, track and overrides (its sidecar)
    trace = tmp_path / "rect.csv"
    assert main(["run", SQUARE, "--track", "rectangle", "--laps", "1", "--seed", "4", "--set", "exit_speed=0.02",
                 "--trace", str(trace)]) == 0
    capsys.readouterr()
    got = run_json(capsys, ["compare", str(trace), SQUARE])
    assert got["first_different_decision"] is None and got["paths_part"] is None
    assert got["a"]["good_laps"] == got["b"]["good_laps"]


def test_the_table_plot_and_page(tmp_path, edit, capsys):
    out_png, out_html = tmp_path / "c.png", tmp_path / "c.html"
    assert main(["compare", SQUARE, str(edit), "--laps", "1", "--plot", str(out_png), "--html", str(out_html)]) == 0
    text = capsys.readouterr().out
    assert "A time s" in text and "B time s" in text and "first different decision at tick" in text
    assert out_png.stat().st_size > 10_000
    page = out_html.read_text()
    assert '"other":{"label":' in page and "my_edit" in page


@pytest.mark.parametrize("text, says", [
    ("t,odom_x\n1,2\n", "trace header lacks odom_y"),  # it was an internal error (KeyError)
    ("t,odom_x,odom_y,odom_yaw,ground_left,ground_right,state,fired,v,w\n0,0,0,0,900,900,forward,,0.1,0\n",
     "needs x, y and yaw columns"),  # a robot's log: no true path to draw or judge
])
def test_a_trace_compare_cannot_use_is_an_error_at_its_place(tmp_path, capsys, text, says):
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    assert main(["compare", str(bad), SQUARE]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:1:1:" in err and says in err and "internal error" not in err


def test_a_compared_run_too_big_for_memory_is_refused_before_it_starts(capsys):
    assert main(["compare", SQUARE, SQUARE, "--max-time", "1e7", "--control-rate", "1000"]) == 2
    assert "this run could hold 10,000,000,000 ticks" in capsys.readouterr().err
