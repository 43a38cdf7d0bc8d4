"""``thymio-fsm run`` as a user meets it: JSON summary, files written, clear errors."""
from __future__ import annotations

import json

import pytest

from thymio_fsm.cli import main
from tests.support import MACHINES

SQUARE = str(MACHINES / "square_track.yaml")


def test_run_json_summary_plot_and_trace(tmp_path, capsys):
    png, csv = tmp_path / "run.png", tmp_path / "run.csv"
    assert main(["run", SQUARE, "--laps", "2", "--seed", "1", "--plot", str(png), "--trace", str(csv),
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["laps"] == 2 and 0.0 <= summary["good_fraction"] <= 1.0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header = csv.read_text().splitlines()[0]
    assert header.startswith("t,x,y,yaw,odom_x,odom_y,odom_yaw,ground_left,ground_right,state,fired,v,w")


def test_run_prints_a_lap_table(capsys):
    assert main(["run", SQUARE, "--laps", "1", "--set", "cruise_speed=0.12"]) == 0
    out = capsys.readouterr().out
    assert "good laps" in out and "lap" in out.splitlines()[1]


def test_trace_round_trips(tmp_path):
    from sim.engine.traceio import read_trace
    csv = tmp_path / "t.csv"
    assert main(["run", SQUARE, "--laps", "1", "--trace", str(csv), "--json"]) == 0
    trace = read_trace(str(csv))
    assert trace.sensors == ("left", "right") and len(trace) > 100
    assert trace.state[0] in ("seek", "forward")


@pytest.mark.parametrize("argv, fragment", [
    (["run", SQUARE, "--set", "exit_sped=1"], "did you mean 'exit_speed'"),
    (["run", SQUARE, "--robot", "thymoi2"], "did you mean 'thymio2'"),
    (["run", "nope.yaml"], "cannot read machine file"),
    (["run", SQUARE, "--start", "1,2"], "x,y,yaw"),
    (["run", SQUARE, "--laps", "0"], "positive"),
    (["run", SQUARE, "--bogus"], "unrecognized arguments"),
])
def test_run_errors_are_clear(argv, fragment, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code not in (0, None)
    assert fragment in capsys.readouterr().err
