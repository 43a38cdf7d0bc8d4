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
def test_square_track_on_enki_square_is_at_least_90_percent_good_over_5_laps_and_3_seeds(tmp_path):
    """The issue's criterion, and what the compiler guarantees on whole runs: every tick's state and
    transition are the reference's (but for a clock threshold's float rounding, explained in
    docs/aseba.md) and every command is within the reported bound. Measured with the align's creep
    kept (0.1 mm/s units): 50 of 50 laps over seeds 0-9; with it rounded to 0, as the 1 mm/s units
    did, 81 of 91, and the Enki-exact kinematic profile with align_creep=0 gives 26 of 30."""
    good = laps = ticks = decided = 0
    for seed in range(3):
        summary, trace = run_in_playground(tmp_path, "square_track", "--track", "enki_square", "--robot",
                                           "thymio2_enki", *ENKI_COLOURS, "--laps", "5", "--seed", str(seed),
                                           name=f"square_{seed}")
        assert summary["laps"] == 5, summary
        good, laps = good + summary["good_laps"], laps + summary["laps_requested"]
        n, d, beyond = replayed("square_track", trace, {"blue": 800, "red": 650, "floor": 938})
        assert n > 5000, n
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


@pytest.mark.fidelity
def test_line_follower_on_the_oval_is_100_percent_good_over_3_laps_with_every_pose_read_not_interpolated(tmp_path):
    """The issue's criterion. The recorder must keep up: it once fell ~25 ticks behind at the lap
    judge's first feed (0.25 s of compiling, 2.5 s simulated at x10), and the poses it interpolated
    along a chord put the robot 2.2 to 3.6 cm inside the first arc, where it never was. Measured
    since: 0.70 to 0.79 cm worst over 3 seeds, as Enki's 0.80 and the exact profile's 0.83."""
    summary, trace = run_in_playground(tmp_path, "line_follower", "--track", "oval", "--robot", "thymio2_enki",
                                       "--laps", "3")
    assert summary["good_laps"] == 3, summary
    assert summary["poses_interpolated"] <= 3, summary  # a tick or two on a loaded machine, never a chunk's worth
    n, d, beyond = replayed("line_follower", trace, {})
    assert d == 0 and not beyond


@pytest.mark.fidelity
def test_the_firmwares_line_follower_laps_the_oval_on_the_vm_and_its_trace_replays_tick_for_tick(tmp_path):
    """machines/firmware_line.yaml on the VM: variables in exact units, four buttons, nested if(),
    LEDs of run-time values, at 50 Hz on timer 0. Its trace carries the buttons as the VM read them,
    so the reference replays it. Measured: 3/3 good laps, worst offset 0.66 cm, 6,300 ticks replayed
    with no difference."""
    summary, trace = run_in_playground(tmp_path, "firmware_line", "--track", "oval", "--laps", "3")
    assert summary["good_laps"] == 3, summary
    n, d, beyond = replayed("firmware_line", trace, {})
    assert n > 6000 and d == 0 and not beyond, (n, d, beyond[:3])
