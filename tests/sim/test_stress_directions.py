"""A reduced stress run (3 runs x 5 laps): each of the report's claims points the right way.

The full table, with 20 runs x 20 laps and intervals, is `thymio-fsm stress` (docs/stress.md).
"""
from __future__ import annotations

import pytest

from sim.studies import stress
from sim.studies.stress_cases import ALL

pytestmark = pytest.mark.stress  # a minute of stress runs: -m stress, which CI runs
RUNS, LAPS = 3, 5
# the fast exit's runs vary from run to run (the full table: 55 % [50, 60] under the Enki-like profile),
# so 15 laps cannot tell 55 % from 70 %: seeds 1-3 alone gave 11/15 after issue 30's footprint read.
# 12 runs (60 laps) put the 0.3 margin about three standard errors from the full table's fraction
EXIT_RUNS = 12
CASES = {c.key: c for c in ALL}


LANE = ["baseline", "no_adjust", "exit_0.1", "turn_100", "strange_start", "fast_exit"]
OUTSIDE = ["outside_square", "lost_robot"]  # starts off the track: where the robot starts, not how it turns


@pytest.fixture(scope="module")
def measured():
    # the outside starts run until the give-up time, and the report profile ticks at 100 Hz: they are
    # checked here under the Enki-like profile only (the full table runs them under every profile)
    out = stress.run_all(RUNS, LAPS, jobs=2, cases=[CASES[k] for k in LANE], profiles=("report",), progress=False)
    out.update(stress.run_all(RUNS, LAPS, jobs=2, cases=[CASES[k] for k in LANE + OUTSIDE], profiles=("enki",),
                              progress=False))
    out["enki"].update(stress.run_all(EXIT_RUNS, LAPS, jobs=2, cases=[CASES["exit_0.1"]], profiles=("enki",),
                                      progress=False)["enki"])
    return out


def frac(m):
    return m["good_laps"] / m["laps"] if m["laps"] else 0.0


@pytest.mark.parametrize("profile", ["report", "enki"])
def test_baseline_is_good(measured, profile):
    assert frac(measured[profile]["baseline"]) >= 0.8


@pytest.mark.parametrize("profile", ["report", "enki"])
def test_no_adjustment_degrades(measured, profile):
    m = measured[profile]
    assert frac(m["no_adjust"]) < frac(m["baseline"]) - 0.3
    assert m["no_adjust"]["estimate"] <= 7, "no more than 6-7 good laps before the path is lost"


def test_fast_exit_is_worse_than_slow_exit_for_square_track(measured):
    # report §VI test 1. Only the direction, and under the Enki-like footprint: under the report
    # profile (point sensors, turn errors of a few tenths of a degree either way since issue 14)
    # the fast exit keeps most of its laps, a prediction that fails (docs/stress.md says why)
    m = measured["enki"]
    assert frac(m["exit_0.1"]) < frac(m["baseline"]) - 0.3


@pytest.mark.parametrize("profile", ["report", "enki"])
def test_a_100_degree_turn_is_still_mostly_good(measured, profile):
    assert frac(measured[profile]["turn_100"]) >= 0.7


@pytest.mark.parametrize("profile", ["report", "enki"])
def test_strange_starts_recover(measured, profile):
    m = measured[profile]["strange_start"]
    assert m["laps"] >= RUNS * (LAPS - 1), "every strange start finds the path"
    assert m["estimate"] >= 2 / 3, "and most do good laps within two laps"


def test_outside_the_square_square_track_is_lost_and_lost_robot_is_not(measured):
    m = measured["enki"]
    assert m["outside_square"]["laps"] == 0
    assert m["lost_robot"]["estimate"] > 0.7 and m["lost_robot"]["laps"] == RUNS * LAPS


@pytest.mark.parametrize("profile", ["report", "enki"])
def test_fast_exit_machine_beats_the_report_at_0_1_m_s(measured, profile):
    m = measured[profile]
    assert frac(m["fast_exit"]) >= 0.8
    assert frac(m["fast_exit"]) > frac(m["exit_0.1"])


def test_wilson_interval_is_sane():
    assert stress.wilson(0, 10)[0] == 0.0 and stress.wilson(10, 10)[1] == 1.0
    lo, hi = stress.wilson(5, 10)
    assert lo < 0.5 < hi and hi - lo < 0.7
