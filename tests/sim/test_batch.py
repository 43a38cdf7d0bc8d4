"""The batch simulator is the single-robot simulator, N times at once."""
from __future__ import annotations

import math

import numpy as np
import pytest

import thymio_fsm
from sim.engine.batch import simulate_batch
from sim.world.robot import load_robot
from sim.engine.run import SimConfig, simulate
from sim.world.track import load_track
from tests.support import MACHINES

TRACK = load_track("square")


@pytest.mark.parametrize("robot,budget", [("thymio2", 32 * 2**20), ("thymio2_point", 32 * 2**20),
                                          ("thymio2", 4096)])  # 4 KiB: the draws held a tick at a time
def test_each_robot_of_a_batch_follows_its_single_run(robot, budget, monkeypatch):
    if budget < 2**20:  # and the lap judge fed ten ticks at a time, as for a batch of 25,000
        monkeypatch.setattr("sim.engine.batch.FEED_POINTS", 30)
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    starts = [TRACK.start, (0.0, 0.0, 1.0), (0.5, -0.5, math.radians(200))]
    seeds = [3, 4, 5]
    rb = load_robot(robot)
    batch = simulate_batch(spec, TRACK, rb, seeds=seeds, starts=starts, laps=3, max_time=400, noise_budget=budget)
    for i, (seed, start) in enumerate(zip(seeds, starts)):
        one = simulate(thymio_fsm.Controller(spec), TRACK, rb, seed=seed, start=start, laps=3, max_time=400)
        assert batch.good[i] == [lap.good for lap in one.laps], i
        assert batch.sim_time[i] == pytest.approx(one.summary["sim_time_s"]), i


def test_per_robot_params_in_one_batch():
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    speeds = np.array([0.01, 0.1])
    # at 10 Hz, with exact odometry (the report profile as round 1 ran it), where a fast exit loses laps
    batch = simulate_batch(spec, TRACK, load_robot("thymio2_point", odometry_jitter=0.0), seeds=[0, 0],
                           overrides={"exit_speed": speeds}, laps=6, max_time=900, config=SimConfig(control_rate=10))
    assert sum(batch.good[0]) > sum(batch.good[1]), "the fast exit does worse, in the same batch"
    with pytest.raises(ValueError, match="documented range"):
        simulate_batch(spec, TRACK, load_robot("thymio2"), seeds=[0], overrides={"exit_speed": [5.0]}, laps=1)


@pytest.mark.parametrize("robot,config", [
    ("thymio2", SimConfig()),                 # 10 physics steps a tick, reading noise
    ("thymio2_point", SimConfig()),           # 100 Hz control, odometry stamps' jitter
    ("thymio2_enki", SimConfig()),            # Enki's grid sensor, one physics step's actuation delay
    ("thymio2", SimConfig(motor_lag=2)),      # a command acting two ticks late
])
def test_a_batch_robot_turns_its_corners_exactly_as_its_single_run(robot, config):
    """Bit for bit: each turn's overshoot (odometry and true heading) and each exit's heading error,
    measured from the poses at the ticks the machine fired, are the single run's, with the compiled
    kernels and without them."""
    from sim._jit import accel
    from sim.studies.stress import corner_stats
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    track = load_track("enki_square") if robot == "thymio2_enki" else TRACK
    if robot == "thymio2_enki":
        spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml", overrides={"blue": 800, "red": 650, "floor": 938})
    starts = [track.start, (0.5, -0.5, math.radians(200))]
    seeds = [11, 12]
    rb = load_robot(robot)
    kw = dict(seeds=seeds, starts=starts, laps=2, max_time=250, config=config)
    batch = simulate_batch(spec, track, rb, kernel=True, **kw)
    with accel.pure():
        slow = simulate_batch(spec, track, rb, **kw)
    assert (batch.overshoot, batch.overshoot_true, batch.exit_error) == \
        (slow.overshoot, slow.overshoot_true, slow.exit_error)
    for i, (seed, start) in enumerate(zip(seeds, starts)):
        one = simulate(thymio_fsm.Controller(spec), track, rb, seed=seed, start=start, laps=2, max_time=250,
                       config=config)
        stats = corner_stats(one.trace, math.pi / 2, spec)
        assert len(stats["overshoot_true"]) >= 3, "the robot turned corners"
        assert batch.overshoot[i] == stats["overshoot"], i
        assert batch.overshoot_true[i] == stats["overshoot_true"], i
        assert batch.exit_error[i] == stats["exit_error"], i
        assert batch.good[i] == [lap.good for lap in one.laps], i
