"""The behaviour table of docs/aseba.md: machines compiled to Aseba, run on the Aseba VM in Aseba
Playground with nothing of them in Python, judged from the true pose (D-Bus) by the project's
lap metric; and each run's trace, replayed through the reference backend, decides as the VM did.
Some minutes (``-m fidelity``, which CI runs); skipped with the reason without Playground.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import thymio_fsm
from thymio_fsm.aseba.robot import compile_for_robot

from tests.backends.test_aseba_robot import ENKI_COLOURS, decisions_and_commands, needs_playground

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [needs_playground]


def run_in_playground(tmp_path, machine, *args, name="run"):
    trace = tmp_path / f"{name}.csv"
    r = subprocess.run([sys.executable, "-m", "thymio_fsm.cli", "run", f"machines/{machine}.yaml", *args,
                        "--sim", "playground", "--json", "--trace", str(trace)], capture_output=True, text=True,
                       cwd=ROOT, timeout=900)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), str(trace)


def replayed(machine, trace, sets):
    spec = thymio_fsm.load_spec(ROOT / "machines" / f"{machine}.yaml", sets)
    return decisions_and_commands(str(ROOT / "machines" / f"{machine}.yaml"), trace, sets, compile_for_robot(spec))


@pytest.mark.fidelity
def test_in_playground_square_track_completes_5_laps_deciding_as_the_reference_on_every_tick(tmp_path):
    """What the compiler guarantees, on a whole run: every tick's state and transition are the
    reference's, and every command is within the reported bound; and the robot gets round."""
    summary, trace = run_in_playground(tmp_path, "square_track", "--track", "enki_square", "--robot",
                                       "thymio2_enki", *ENKI_COLOURS, "--laps", "5")
    assert summary["laps"] == 5, summary
    n, d, beyond = replayed("square_track", trace, {"blue": 800, "red": 650, "floor": 938})
    assert n > 5000 and d == 0 and not beyond, (n, d, beyond[:3])  # d: differences not explained


@pytest.mark.soak  # not in CI: Playground does not meet it yet (docs/aseba.md)
def test_square_track_on_enki_square_is_at_least_90_percent_good_over_5_laps_and_3_seeds(tmp_path):
    """The issue's criterion, kept as it is. Measured: 81 of 91 laps good over all the runs (89 %);
    runs of 15 laps gave 15, 13, 12 and 12. So it passes about half the time, and CI leaves it out."""
    good = laps = ticks = decided = 0
    for seed in range(3):
        summary, trace = run_in_playground(tmp_path, "square_track", "--track", "enki_square", "--robot",
                                           "thymio2_enki", *ENKI_COLOURS, "--laps", "5", "--seed", str(seed),
                                           name=f"square_{seed}")
        good, laps = good + summary["good_laps"], laps + summary["laps_requested"]
        n, d, beyond = replayed("square_track", trace, {"blue": 800, "red": 650, "floor": 938})
        ticks, decided = ticks + n, decided + d
        assert not beyond, f"seed {seed}: commands beyond the compiler's bound: {beyond[:3]}"
    assert good / laps >= 0.9, f"{good}/{laps} good laps on the VM"
    assert decided <= 0.01 * ticks, f"{decided} of {ticks} ticks decided otherwise by the reference"


@pytest.mark.fidelity
def test_lost_robot_finds_the_track_from_outside_the_square(tmp_path):
    summary, trace = run_in_playground(tmp_path, "lost_robot", "--track", "enki_square", "--robot", "thymio2_enki",
                                       *ENKI_COLOURS, "--laps", "1", "--start", "0.85,0.0,1.2", "--max-time", "400")
    assert summary["laps"] >= 1, summary  # a lap is counted along the centre-line: the track was found
    n, d, beyond = replayed("lost_robot", trace, {"blue": 800, "red": 650, "floor": 938})
    assert d <= 0.01 * n and not beyond


@pytest.mark.soak  # not in CI: Playground does not meet it every time yet (docs/aseba.md)
def test_line_follower_on_the_oval_is_100_percent_good_over_3_laps(tmp_path):
    """The issue's criterion, kept as it is. Measured: 3/3 and 1/1 several times, but a lap of 3.6 cm
    (limit 3.0) too; the kinematic simulator's worst is 0.95 cm, even with 30 ms steps."""
    summary, trace = run_in_playground(tmp_path, "line_follower", "--track", "oval", "--robot", "thymio2_enki",
                                       "--laps", "3")
    assert summary["good_laps"] == 3, summary
    n, d, beyond = replayed("line_follower", trace, {})
    assert d == 0 and not beyond
