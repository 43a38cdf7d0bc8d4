"""The report's turn error (§IV: "a little less or a little more than the desired angle").

The turn stops at the first tick where the odometry has turned past the angle (§III). So with
odometry that tracks the true rotation a turn can only end late; an early stop needs odometry that
runs ahead of the truth. The report profile's odometry is timed by its messages' stamps, as the ROS
Thymio driver times it, and their jitter does that, either way (sim/robots/thymio2_point.yaml).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import thymio_fsm
from sim.studies import stress
from sim.engine.batch import simulate_batch
from sim.world.robot import load_robot
from sim.engine.run import SimConfig, for_robot, simulate
from sim.world.track import load_track
from thymio_fsm.errors import DefinitionError
from tests.support import MACHINES

SQUARE = load_track("square")


def true_turn_errors(robot, seed=0, laps=3, config=SimConfig()):
    ctrl = thymio_fsm.load(MACHINES / "no_adjust.yaml")
    run = simulate(ctrl, SQUARE, robot, seed=seed, laps=laps, max_time=400, config=config)
    stats = stress.corner_stats(run.trace, math.pi / 2, ctrl.spec)
    return np.array(stats["overshoot_true"]), np.array(stats["overshoot"])


def test_with_exact_odometry_a_turn_can_only_end_late():
    # no noise and no stamp jitter: the odometry is the truth, so the stop rule fires past the angle
    robot = load_robot("thymio2_point", odometry_jitter=0.0)
    true, odo = true_turn_errors(robot, config=SimConfig(noise=0.0))
    assert len(true) >= 8
    assert (true >= 0).all() and np.allclose(true, odo)


def test_stamp_jitter_makes_the_report_profiles_turns_err_both_ways():
    true, odo = true_turn_errors(load_robot("thymio2_point"), laps=4)
    assert len(true) >= 12
    assert (true < 0).any() and (true > 0).any(), "a little less or a little more (report §IV)"
    assert (odo >= 0).all(), "the odometry still always reads past the angle: the rule stops late by it"
    assert abs(true.mean()) < 1.0 and true.std() < 1.0, "small errors, as the report describes"


def test_the_report_profile_ticks_at_its_odometry_rate():
    robot = load_robot("thymio2_point")
    assert robot.control_rate == 100 and robot.sensor_rate == 10
    assert for_robot(SimConfig(), robot).control_rate == 100
    assert for_robot(SimConfig(control_rate=20), robot).control_rate == 20, "the option wins"
    assert for_robot(SimConfig(), load_robot("thymio2")).control_rate == 10


def test_batch_follows_the_single_sim_with_stamp_jitter_across_noise_blocks():
    # 3 laps at 100 Hz cross many 256-tick noise blocks; the jitter's last stamp must survive a refill
    spec = thymio_fsm.load_spec(MACHINES / "no_adjust.yaml")
    robot = load_robot("thymio2_point")
    batch = simulate_batch(spec, SQUARE, robot, seeds=[7, 8], laps=2, max_time=300)
    for i, seed in enumerate((7, 8)):
        one = simulate(thymio_fsm.Controller(spec), SQUARE, robot, seed=seed, laps=2, max_time=300)
        assert batch.good[i] == [lap.good for lap in one.laps]
        assert batch.sim_time[i] == pytest.approx(one.summary["sim_time_s"])
        true, odo = stress.corner_stats(one.trace, math.pi / 2, spec)["overshoot_true"], \
            stress.corner_stats(one.trace, math.pi / 2, spec)["overshoot"]
        assert batch.overshoot_true[i] == true and batch.overshoot[i] == odo


@pytest.mark.parametrize("text, message", [
    ("odometry_jitter: -1 ms", "odometry_jitter must be at least 0 and at most 1 s"),
    ("odometry_jitter: 5 cm", "odometry_jitter must be a positive time"),
    ("control_rate: 0", "control_rate must be at least 0.5 and at most 1000 Hz"),
    ("odometry: measured\nodometry_jitter: 5 ms", "with 'odometry: measured' use odometry_noise instead"),
])
def test_bad_timing_fields_are_clear_errors(tmp_path, text, message):
    base = (load_robot("thymio2_point").path)
    with open(base) as f:
        lines = [ln for ln in f if not ln.startswith(("odometry_jitter", "control_rate", "odometry:"))]
    path = tmp_path / "robot.yaml"
    path.write_text("".join(lines) + text + "\n")
    with pytest.raises(DefinitionError) as info:
        load_robot(str(path))
    assert message in str(info.value)
    assert f"robot.yaml:{len(lines) + text.count(chr(10)) + 1}:" in str(info.value), "it says where"


@pytest.mark.fidelity
def test_no_adjustment_row_as_the_report_describes_it():
    # report §IV: "no more than 6/7 good quality laps can be made without adjusting"; the one
    # calibrated number (odometry_jitter) was chosen on this row: max 5-8, mean 2-7 over 20 runs
    out = stress.run_all(20, 20, jobs=2, cases=[stress.CASES["no_adjust"], stress.CASES["baseline"]],
                         profiles=("report",), progress=False)["report"]
    runs = out["no_adjust"]["before_first_bad"]
    assert 5 <= max(runs) <= 8 and 2 <= float(np.mean(runs)) <= 7, runs
    assert out["baseline"]["good_laps"] / out["baseline"]["laps"] > 0.9
