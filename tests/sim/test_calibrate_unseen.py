"""Issue 25: calibrate --trace on a run that never met the floor left 'floor' out of the block
without a word. It now warns, naming the colour and how to measure it."""
from __future__ import annotations

from thymio_fsm.cli import main
from tests.support import MACHINES


def test_a_colour_the_trace_never_read_is_warned_about(tmp_path, capsys):
    trace = tmp_path / "lap.csv"
    # one lap of square_track on the square: lanes and corners, never the floor around them
    assert main(["run", str(MACHINES / "square_track.yaml"), "--laps", "1", "--trace", str(trace)]) == 0
    capsys.readouterr()
    assert main(["calibrate", "--trace", str(trace), "--track", "square"]) == 0
    out, err = capsys.readouterr()
    assert "no reading well inside floor of track 'square'" in err
    assert "blue:" in out and "floor:" not in out
