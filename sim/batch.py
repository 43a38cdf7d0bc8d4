"""N simulated robots in one vectorised loop, each with its own seed, start pose and params.

The same world as sim/run.py, step for step and draw for draw: a robot of a batch, given the
seed and start of a single run, follows the same trajectory (tests/test_batch.py checks it).
The controller is the numpy backend; laps are counted and judged on the fly (the definitions of
sim/metrics.py), so memory does not grow with the length of the runs.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from thymio_fsm.toolkit import BatchController

from . import accel
from .floor import GroundSensors
from .kinematics import drive_batch
from .metrics import CHUNK, LapJudge, corner_events
from .robot import RobotProfile
from .noise import BatchNoise
from .run import SimConfig, for_robot, sensor_order
from .track import NoCentreline, Track


FEED_POINTS = 2**18  # poses the lap judge takes at a time: a bound on its temporary arrays


@dataclass
class BatchRun:
    good: list  # per robot: good flag of each lap, in order
    sim_time: np.ndarray  # per robot: simulated seconds until it stopped
    overshoot: list  # per robot: turn overshoots (odometry), degrees
    overshoot_true: list
    exit_error: list  # per robot: true heading error on leaving a corner for a lane, degrees
    wall_time: float
    robot_ticks: int


class _Fleet:
    """The robots still running: their per-robot arrays, row for row with the controller's, the
    noise's and the judge's. ``keep`` drops the finished ones from all of them at once."""

    def __init__(self, starts, lag: int, turn_angle, sensors: int):
        n = len(starts)
        self.ids = np.arange(n)  # each row's robot: the index into the batch's results
        self.pose = np.ascontiguousarray(starts.T)  # (3, robots): the true poses, moved in place
        self.odo = starts.copy()  # (robots, 3): the odometry, what the controller is given
        self.queue = np.zeros((lag + 1, 2, n))  # the last commands' wheel speeds, for the motor lag
        self.acting = np.zeros((2, n))  # the wheel speeds the motors apply until a new command acts
        self.stamp = np.zeros(n)  # the odometry's last stamp error
        # the compiled motion's sines and cosines of each heading, carried to the next tick
        self.trig, self.known = np.zeros((4, n)), np.zeros((2, n), dtype=bool)
        self.reading = np.zeros((n, sensors))  # in the machine's sensor order, held between the samples
        self.t0_odo, self.t0_true = np.zeros(n), np.zeros(n)  # headings where each robot's turn began
        self.turn_angle = np.broadcast_to(np.asarray(turn_angle, dtype=float), (n,)).copy()

    def keep(self, alive) -> None:
        self.ids, self.odo, self.stamp = self.ids[alive], self.odo[alive], self.stamp[alive]
        self.pose, self.acting, self.queue = self.pose[:, alive], self.acting[:, alive], self.queue[:, :, alive]
        self.trig, self.known = self.trig[:, alive], self.known[:, alive]
        self.t0_odo, self.t0_true, self.turn_angle = self.t0_odo[alive], self.t0_true[alive], self.turn_angle[alive]
        self.reading = self.reading[alive]


def simulate_batch(spec, track: Track, robot: RobotProfile, *, seeds, starts=None, overrides=None, laps: int | None = 10,
                   max_time: float = 600.0, config: SimConfig = SimConfig(),
                   give_up_after: float | None = None, noise_budget: int = 32 * 2**20,
                   kernel: bool | None = None) -> BatchRun:
    """Run every robot until it has done ``laps`` laps (or ``max_time``). ``noise_budget``: bytes
    of random draws held at once (sim/noise.py's BatchNoise), and ``kernel``: the controller's
    compiled loop (thymio_fsm/backends/numpy.py's BatchController); both change the speed, never
    a number. A robot that has finished leaves the batch (its results are final), so the others
    no longer carry it; ``robot_ticks`` counts the ticks of robots still running."""
    seeds = [int(s) for s in seeds]
    config = for_robot(config, robot)
    n = len(seeds)
    ctrl = BatchController(spec, n, overrides, kernel=kernel)
    order = np.array(sensor_order(ctrl, robot), dtype=np.int64)
    gs = GroundSensors(track, robot, config.noise)
    st = np.asarray(starts if starts is not None else [track.start] * n, dtype=float).reshape(n, 3)
    period = 1.0 / config.control_rate
    n_sub = max(1, int(round(period / config.physics_dt)))
    sub_dt = period / n_sub
    wn = robot.wheel_noise * config.noise
    base, limit = robot.wheel_base, robot.max_wheel_speed
    if config.walls:
        raise NotImplementedError("the batch simulator has no walls; use sim.run.simulate for --walls")
    if robot.odometry != "commanded":
        raise NotImplementedError("the batch simulator integrates commanded odometry only; use sim.run.simulate")
    sample_every = max(1, int(round(config.control_rate / robot.sensor_rate))) if robot.sensor_rate < config.control_rate else 1
    jitter = robot.odometry_jitter * config.noise  # the odometry's stamps (sim/run.py, thymio2_point.yaml)
    noise = BatchNoise(seeds, len(robot.sensors), n_sub, jitter > 0, noise_budget)
    R = noise.rows
    delay = config.actuation_delay
    fleet = _Fleet(st, config.motor_lag, ctrl.params.get("turn_angle", math.pi / 2), len(order))
    # laps: the judge of sim/metrics.py, fed the same chunks of ticks as sim/run.py feeds it
    judge = LapJudge(track, n, period) if track.can_count_laps else None
    if laps is not None and judge is None:
        raise NoCentreline(track.name)
    # the judge is fed every `feed` ticks (fewer than CHUNK for many robots, to bound its arrays; a
    # feed's size changes no number) and asked whether runs are over every CHUNK ticks, as sim/run.py does
    feed = max(f for f in range(1, CHUNK + 1) if CHUNK % f == 0 and (f * n <= FEED_POINTS or f == 1))
    buf = np.empty((3, feed, n))
    filled = 0  # rows of buf not yet fed to the judge
    sim_time = np.zeros(n)
    # a run ends on the tick its machine enters a terminal state, as in sim/run.py
    terminal = np.array([spec.states[name].terminal for name in ctrl.names] + [False])
    any_terminal = bool(terminal.any())
    good = [[] for _ in range(n)]
    # corner statistics, from the transitions each robot takes
    lab = ctrl.labels
    # lookup tables over label index; index -1 (no transition) lands on the last, False, entry
    events = corner_events(spec)
    to_turn = np.array([events[label][0] for label in lab] + [False])
    turn_exit = np.array([events[label][1] for label in lab] + [False])
    to_lane = np.array([events[label][2] for label in lab] + [False])
    over, over_true, err = [[] for _ in range(n)], [[] for _ in range(n)], [[] for _ in range(n)]
    max_ticks = int(math.ceil(max_time * config.control_rate))
    drive = accel.drive_many if accel.enabled() else drive_batch  # the same numbers (sim/accel.py)
    if drive is accel.drive_many:
        accel.threads_for(n)  # the threaded kernels compiled or loaded now, not on the clock
    wall0 = time.perf_counter()
    k, robot_ticks, finished_all = 0, 0, False
    for k in range(max_ticks + 1):
        t = k * period
        r = k % R
        if r == 0:
            noise.refill(k)
        x, y, yaw = fleet.pose
        oyaw = fleet.odo[:, 2]
        if k % sample_every == 0:  # the draws: (sensors, robots), a view
            gs.read_into(x, y, yaw, noise.g[:, r, :].T, order, fleet.reading)
        v, w = ctrl.step(t, fleet.reading, fleet.odo)
        robot_ticks += len(fleet.ids)
        if ctrl.fires:  # some robot took a transition this tick
            f = ctrl.fired
            m = to_turn[f]
            fleet.t0_odo[m], fleet.t0_true[m] = oyaw[m], yaw[m]
            for i in np.flatnonzero(turn_exit[f]):
                j = fleet.ids[i]
                over[j].append(math.degrees(oyaw[i] - fleet.t0_odo[i] - fleet.turn_angle[i]))
                over_true[j].append(math.degrees(yaw[i] - fleet.t0_true[i] - fleet.turn_angle[i]))
            for i in np.flatnonzero(to_lane[f]):
                err[fleet.ids[i]].append(abs(math.degrees((yaw[i] + math.pi / 4) % (math.pi / 2) - math.pi / 4)))
        stopped = terminal[ctrl.si] if any_terminal else None
        if stopped is not None and not stopped.any():
            stopped = None
        at_chunk = k % CHUNK == CHUNK - 1
        if judge is not None:
            buf[:, filled] = fleet.pose
            filled += 1
            if filled == feed or at_chunk or stopped is not None:  # where it is split changes no number
                judge.feed(buf[0, :filled], buf[1, :filled], buf[2, :filled])
                filled = 0
        if (at_chunk and judge is not None) or stopped is not None:
            finished = np.zeros(len(fleet.ids), dtype=bool) if stopped is None else stopped.copy()
            if at_chunk and judge is not None:
                if laps is not None:
                    finished |= judge.lap_counts() >= laps
                if give_up_after is not None:
                    finished |= t - judge.last_lap_end() > give_up_after
            if judge is not None:
                for i in np.flatnonzero(finished):
                    good[fleet.ids[i]] = [lap.good for lap in judge.laps[i][:laps]]
            sim_time[fleet.ids[finished]] = t
            if finished.all():
                finished_all = True
                break
            if finished.any():  # each robot's numbers are its own: the others run on unchanged
                alive = ~finished
                for part in (fleet, ctrl, noise) + ((judge,) if judge is not None else ()):
                    part.keep(alive)
                v, w = v[alive], w[alive]  # this tick's commands, still to drive
                buf = np.empty((3, feed, len(fleet.ids)))
        stamps = noise.j[:, r] if jitter > 0 else fleet.stamp  # without jitter the stamps are not read
        drive(v, w, base, limit, fleet.queue, k % len(fleet.queue), fleet.odo, jitter, stamps, fleet.stamp, period,
              fleet.pose, fleet.acting, delay, noise.u[:, r, :], wn, sub_dt, fleet.trig, fleet.known)
    if not finished_all:
        if judge is not None:
            if filled:
                judge.feed(buf[0, :filled], buf[1, :filled], buf[2, :filled])
            for i, j in enumerate(fleet.ids):
                good[j] = [lap.good for lap in judge.laps[i][:laps]] if laps is not None else \
                    [lap.good for lap in judge.laps[i]]
        sim_time[fleet.ids] = k * period
    return BatchRun(good, sim_time, over, over_true, err, time.perf_counter() - wall0, robot_ticks)


__all__ = ["FEED_POINTS", "BatchRun", "simulate_batch"]
