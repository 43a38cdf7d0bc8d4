"""Issue 25, findings 2 and 6: a trace says what it was recorded with, and a printed replay command
replays the run it came from.

Before: ``replay my_edit.yaml rect.csv --html page.html`` drew the default square under a rectangle's
path without a word, a replay of a run made with ``--set`` diverged on the override rather than on the
edit, and the README's test template printed a command without its --laps and --max-time.
"""
from __future__ import annotations

from tests.support import ROOT as _ROOT

import json
import os

import pytest

from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.judge.strategies import describe_start
from sim.world.track import load_track
from thymio_fsm import load
from thymio_fsm.cli import main
from thymio_fsm.trace_meta import read_meta

ROOT = str(_ROOT)  # the repository
SQUARE = os.path.join(ROOT, "machines", "square_track.yaml")


def test_the_printed_replay_command_runs_the_same_run(capsys):
    start, seed = (-0.31, -0.52, 0.05), 3
    # cut at 100 s: the CLI's default limit for 4 laps is 900 s, so a command without --max-time ran 4 laps
    run = simulate(load(SQUARE), load_track("square"), load_robot("thymio2"), seed=seed, start=start, laps=4,
                   max_time=100)
    line = describe_start(SQUARE, start, seed, laps=4, max_time=100).splitlines()[-1]
    assert line.startswith("replay: thymio-fsm run ")
    argv = line[len("replay: thymio-fsm "):].split() + ["--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["laps"], summary["good_laps"], summary["sim_time_s"]) == \
        (run.summary["laps"], run.summary["good_laps"], run.summary["sim_time_s"])


@pytest.fixture
def rect_trace(tmp_path, capsys):
    trace = tmp_path / "rect.csv"
    assert main(["run", SQUARE, "--track", "rectangle", "--laps", "1", "--trace", str(trace),
                 "--set", "exit_speed=0.02"]) == 0
    capsys.readouterr()
    return trace


def test_a_trace_has_a_sidecar_that_names_its_track_machine_robot_and_overrides(rect_trace):
    meta = read_meta(str(rect_trace))
    assert meta["track"] == "rectangle" and meta["machine"] == SQUARE and meta["robot"] == "thymio2"
    assert meta["overrides"] == {"exit_speed": "0.02"} and meta["laps"] == 1 and meta["seed"] == 0


def test_replay_draws_the_track_the_trace_was_recorded_on(rect_trace, tmp_path, capsys):
    page = tmp_path / "page.html"
    assert main(["replay", SQUARE, str(rect_trace), "--html", str(page)]) == 0
    out = capsys.readouterr().out
    assert "on track rectangle" in out
    text = page.read_text()
    assert "on rectangle" in text and "on square" not in text


def test_replay_uses_the_recordings_overrides_so_only_an_edit_diverges(rect_trace, capsys):
    # before, the replay ran exit_speed 0.01 against a recording made at 0.02: exit 1 at the first exit
    assert main(["replay", SQUARE, str(rect_trace)]) == 0
    assert "recording's overrides exit_speed=0.02" in capsys.readouterr().out
    assert main(["replay", SQUARE, str(rect_trace), "--set", "exit_speed=0.01"]) == 1


def test_a_trace_without_a_sidecar_warns_that_the_page_guesses_its_track(rect_trace, tmp_path, capsys):
    os.remove(f"{rect_trace}.json")
    assert main(["replay", SQUARE, str(rect_trace), "--html", str(tmp_path / "p.html"),
                 "--set", "exit_speed=0.02"]) == 0
    assert "does not say its track" in capsys.readouterr().err


@pytest.mark.parametrize("text, says", [
    ("{", "not JSON"),
    ('{"format": "other"}', "not a trace's sidecar"),
    ('{"format": "thymio-fsm trace", "version": 9}', "version 9"),
    ('{"format": "thymio-fsm trace", "version": 1, "track": 3}', "field 'track' is a int"),
    ('{"format": "thymio-fsm trace", "version": 1, "overrides": {"a": [1]}}', "override 'a' is a list"),
])
def test_a_bad_sidecar_is_an_error_at_its_path(rect_trace, capsys, text, says):
    with open(f"{rect_trace}.json", "w") as fh:
        fh.write(text)
    assert main(["replay", SQUARE, str(rect_trace)]) == 2
    err = capsys.readouterr().err
    assert f"{rect_trace}.json:1:1:" in err and says in err and "Traceback" not in err


def test_a_huge_sidecar_or_stress_json_is_refused_before_it_is_read(rect_trace, tmp_path, capsys, monkeypatch):
    from sim.studies import stress_json
    from thymio_fsm import trace_meta
    monkeypatch.setattr(trace_meta, "MAX_BYTES", 100)
    with open(f"{rect_trace}.json", "a") as fh:
        fh.write(" " * 200)
    assert main(["replay", SQUARE, str(rect_trace)]) == 2
    assert "the trace's sidecar is over 0 KiB" in capsys.readouterr().err
    monkeypatch.setattr(stress_json, "MAX_BYTES", 1024)
    (tmp_path / "stress.json").write_text("{" + " " * 2000 + "}")
    assert main(["stress", "--replot", "--out", str(tmp_path)]) == 2
    assert "stress.json is over 1 KiB" in capsys.readouterr().err
