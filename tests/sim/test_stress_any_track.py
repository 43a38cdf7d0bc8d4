"""Issue 25, finding 1: ``stress`` runs on any lane track, takes --set, and stresses a user's machine.

Before, ``stress --track rectangle`` exited 2 before any run: the Enki-exact profile reads a floor
painted 1023 as ~938 and square_track classed it as nothing; the error suggested a --set that
stress did not have, and there was no way to name the machine to stress.
"""
from __future__ import annotations

from tests.support import ROOT as _ROOT

import json
import math
import os
import shutil

import pytest

from sim.studies import stress
from sim.studies.stress_cases import ALL, for_machine
from thymio_fsm.cli import main

ROOT = str(_ROOT)  # the repository
MY_TRACK = os.path.join(ROOT, "examples", "my_track.yaml")
MY_COLOURS = {"blue": "800", "red": "650", "floor": "938"}


@pytest.mark.parametrize("track, sets", [("rectangle", {}), ("square_1_5m", {}), (MY_TRACK, MY_COLOURS)])
def test_every_case_reads_the_floor_of_any_lane_track_under_every_profile(track, sets):
    # check_worlds raises FloorMismatch (exit 2) where a machine would misread the floor
    warnings = stress.check_worlds(ALL, track, sets=sets)
    assert all(isinstance(w, str) for w in warnings)


def test_the_exact_profile_is_given_the_floor_it_reads_on_a_track_painted_1023():
    base = stress.CASES["baseline"]
    colours = stress.case_colours(base, "rectangle", "exact")
    assert set(colours) == {"floor"} and 900 < colours["floor"] < 945  # Enki reads 60..944
    # the linear profiles read what is painted: nothing to give them
    assert stress.case_colours(base, "rectangle", "report") == {}
    # --set is for the lane cases; the line cases keep their own track and machine
    assert stress.case_colours(stress.CASES["line_oval"], MY_TRACK, "report", MY_COLOURS) == {}
    assert stress.case_colours(base, MY_TRACK, "report", MY_COLOURS) == MY_COLOURS


def test_the_exact_profile_laps_the_rectangle():
    out = stress.run_all(1, 1, cases=[stress.CASES["baseline"]], profiles=("exact",), progress=False,
                         track="rectangle")
    assert out["exact"]["baseline"]["laps"] == 1


def test_a_users_machine_gets_the_cases_that_apply_to_it(tmp_path):
    mine = tmp_path / "mine.yaml"
    mine.write_text("extends: " + os.path.join(ROOT, "machines", "square_track.yaml") + "\nname: mine\n")
    cases, left_out = for_machine(ALL, str(mine), stress.MACHINES_DIR)
    keys = {c.key for c in cases}
    assert {"baseline", "exit_0.01", "exit_0.1", "turn_100", "strange_start", "outside_square"} <= keys
    assert not keys & {"no_adjust", "fast_exit", "lost_robot", "line_oval", "line_figure8"}
    by_key = {c.key: c for c in cases}
    # Test 1 and Test 2 are their files' params, applied to the user's machine
    assert by_key["exit_0.1"].overrides == {"exit_speed": pytest.approx(0.1)}
    assert by_key["turn_100"].overrides == {"turn_angle": pytest.approx(math.radians(100))}
    assert all(c.machine == str(mine) for c in cases) and by_key["baseline"].title.startswith("baseline: mine")
    assert any(w.startswith("no_adjust: it runs no_adjust.yaml") for w in left_out)


def test_a_machine_without_the_params_loses_those_cases_with_a_reason(tmp_path):
    line = os.path.join(ROOT, "machines", "line_follower.yaml")
    cases, left_out = for_machine(ALL, line, stress.MACHINES_DIR)
    keys = {c.key for c in cases}
    assert "exit_0.1" not in keys and any("has no param exit_speed" in w for w in left_out)


def test_stress_a_users_machine_on_a_users_track_end_to_end(tmp_path, capsys):
    mine = tmp_path / "mine.yaml"
    shutil.copy(os.path.join(ROOT, "machines", "square_track.yaml"), mine)
    mine.write_text(mine.read_text().replace("name: square_track", "name: mine"))
    out = tmp_path / "out"
    args = ["stress", str(mine), "--runs", "1", "--laps", "1", "--jobs", "1", "--track", MY_TRACK,
            "--out", str(out)] + [a for k, v in MY_COLOURS.items() for a in ("--set", f"{k}={v}")]
    code = main(args)
    captured = capsys.readouterr()
    assert code in (0, 1), captured.err  # 1: a claim failed, which one lap may well do
    assert "left out no_adjust" in captured.err
    saved = json.loads((out / "stress.json").read_text())
    assert saved["machine"] == str(mine) and saved["sets"] == MY_COLOURS and "no_adjust" not in saved["cases"]
    md = (out / "stress.md").read_text()
    assert "baseline: mine" in md and "--set blue=800" in md
    # the terminal table's headers are whole (they were cut to 'point sensors, no no Enki-like')
    assert "report (point sensors)" in captured.out and "Enki-exact" in captured.out
    assert main(["stress", "--replot", "--out", str(out)]) in (0, 1)
    assert "baseline: mine" in (out / "stress.md").read_text()


def test_a_mean_over_runs_that_all_agree_says_so_not_a_zero_width_interval():
    from sim.studies.stress_report import fmt
    case = stress.CASES["no_adjust"]
    assert fmt(case, {"estimate": 2.0, "low": 2.0, "high": 2.0, "runs": 3}) == "2.0 (all 3 runs alike)"
    assert fmt(case, {"estimate": 2.0, "low": 1.0, "high": 3.0, "runs": 3}) == "2.0 [1.0, 3.0]"
