"""N simulated robots in one vectorised loop, each with its own seed, start pose and params.

The same world as sim/engine/run.py, step for step and draw for draw: a robot of a batch, given the
seed and start of a single run, follows the same trajectory (tests/sim/test_batch.py checks it).
The controller is the numpy backend; laps are counted and judged on the fly (the definitions of
sim/judge/metrics.py), so memory does not grow with the length of the runs.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from thymio_fsm.errors import UsageError
from thymio_fsm.toolkit import BatchController

from sim.engine.clock import Ticks
from sim._jit import accel
from sim.body.floor import GroundSensors
from sim.physics.kinematics import drive_batch
from sim.judge.metrics import CHUNK, LapJudge, corner_events, exit_error_deg, overshoot_deg
from sim.world.robot import RobotProfile
from sim.body.noise import BatchNoise
from sim.engine.obstacle_field import ObstacleFleet
from sim.engine.run import PROX_PERIOD, SimConfig, for_robot, idle_inputs, sensor_order, stop_at_walls, walls_problem
from sim.world.track import NoCentreline, Track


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
    collisions: np.ndarray | None = None  # per robot, on a track with obstacles: how often one stopped it
    pose: np.ndarray | None = None  # (robots, 3): each one's true pose when its run ended


class _Fleet:
    """The robots still running: their per-robot arrays, row for row with the controller's, the
    noise's and the judge's. ``keep`` drops the finished ones from all of them at once."""

    def __init__(self, starts, lag: int, turn_angle, sensors: int, inputs):
        n = len(starts)
        self.inputs = inputs  # (robots, inputs): the machine's other inputs (buttons released, proximity)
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
        self.reading, self.inputs = self.reading[alive], self.inputs[alive]


class _Corners:
    """The corner statistics, from the transitions each robot takes (the state tags'
    corner_events): turn overshoots and exit errors, the single run's formulas (judge.metrics)."""

    def __init__(self, spec, labels, n: int):
        events = corner_events(spec)
        # lookup tables over label index; index -1 (no transition) lands on the last, False, entry
        self.to_turn, self.turn_exit, self.to_lane = (np.array([events[label][k] for label in labels] + [False])
                                                      for k in range(3))
        self.over, self.over_true, self.err = [[] for _ in range(n)], [[] for _ in range(n)], [[] for _ in range(n)]

    def record(self, fired, fleet, oyaw, yaw) -> None:
        m = self.to_turn[fired]
        fleet.t0_odo[m], fleet.t0_true[m] = oyaw[m], yaw[m]
        for i in np.flatnonzero(self.turn_exit[fired]):
            j = fleet.ids[i]
            self.over[j].append(overshoot_deg(oyaw[i] - fleet.t0_odo[i], fleet.turn_angle[i]))
            self.over_true[j].append(overshoot_deg(yaw[i] - fleet.t0_true[i], fleet.turn_angle[i]))
        for i in np.flatnonzero(self.to_lane[fired]):
            self.err[fleet.ids[i]].append(exit_error_deg(yaw[i]))


class _Laps:
    """The lap judge of sim/judge/metrics.py, fed the same chunks of ticks as sim/engine/run.py
    feeds it: every ``feed`` ticks (fewer than CHUNK for many robots, to bound its arrays; a feed's
    size changes no number), and asked whether runs are over every CHUNK ticks."""

    def __init__(self, track, n: int, period: float, laps):
        self.judge = LapJudge(track, n, period) if track.can_count_laps else None
        if laps is not None and self.judge is None:
            raise NoCentreline(track.name)
        self.laps = laps
        self.feed = max(f for f in range(1, CHUNK + 1) if CHUNK % f == 0 and (f * n <= FEED_POINTS or f == 1))
        self.buf = np.empty((3, self.feed, n))
        self.filled = 0  # rows of buf not yet fed to the judge
        self.good = [[] for _ in range(n)]

    def add(self, pose, flush: bool) -> None:
        self.buf[:, self.filled] = pose
        self.filled += 1
        if self.filled == self.feed or flush:  # where it is split changes no number
            self.flush()

    def flush(self) -> None:
        if self.filled:
            b = self.buf
            self.judge.feed(b[0, :self.filled], b[1, :self.filled], b[2, :self.filled])
            self.filled = 0

    def finished(self, stopped, at_chunk: bool, t: float, give_up_after, ids) -> np.ndarray:
        """Which running robots are done: ``stopped`` (in a terminal state), or, at a chunk's end,
        done with their laps or ``give_up_after`` s without one; their good flags are then final."""
        finished = np.zeros(len(ids), dtype=bool) if stopped is None else stopped.copy()
        if at_chunk:
            finished |= self.done(t, give_up_after)
        self.settle(np.flatnonzero(finished), ids)
        return finished

    def done(self, t: float, give_up_after) -> np.ndarray:
        """Which running robots have done their laps, or have gone ``give_up_after`` s without one."""
        finished = np.zeros(self.judge.lap_counts().shape, dtype=bool)
        if self.laps is not None:
            finished |= self.judge.lap_counts() >= self.laps
        if give_up_after is not None:
            finished |= t - self.judge.last_lap_end() > give_up_after
        return finished

    def settle(self, rows, ids) -> None:
        """The good flags of the robots in ``rows`` (indices of the running ones) are final."""
        for i in rows:
            self.good[ids[i]] = [lap.good for lap in self.judge.laps[i][:self.laps]]

    def keep(self, alive) -> None:
        self.judge.keep(alive)
        self.buf = np.empty((3, self.feed, int(np.count_nonzero(alive))))


def simulate_batch(spec, track: Track, robot: RobotProfile, *, seeds, starts=None, overrides=None, laps: int | None = 10,
                   max_time: float = 600.0, config: SimConfig = SimConfig(),
                   give_up_after: float | None = None, noise_budget: int = 32 * 2**20,
                   kernel: bool | None = None) -> BatchRun:
    """Run every robot until it has done ``laps`` laps (or ``max_time``). ``noise_budget``: bytes
    of random draws held at once (sim/body/noise.py's BatchNoise), and ``kernel``: the controller's
    compiled loop (thymio_fsm/backends/numpy.py's BatchController); both change the speed, never
    a number. A robot that has finished leaves the batch (its results are final), so the others
    no longer carry it; ``robot_ticks`` counts the ticks of robots still running."""
    seeds = [int(s) for s in seeds]
    config = for_robot(config, robot, spec.rate)
    if robot.odometry != "commanded":
        raise UsageError(f"the batch simulator integrates commanded odometry only, and robot {robot.name!r} has "
                         "'odometry: measured'; use sim.engine.run.simulate")
    n = len(seeds)
    ctrl = BatchController(spec, n, overrides, kernel=kernel)
    order = np.array(sensor_order(ctrl, robot), dtype=np.int64)
    # its buttons released, and its proximity sensors, each robot's seen through its own ObstacleField
    # as a single run's (sim/engine/obstacle_field.py): the same readings, draw for draw
    inputs = np.array([idle_inputs(spec, proximity=True)] * n, dtype=float).reshape(n, len(spec.inputs))
    st = np.asarray(starts if starts is not None else [track.start] * n, dtype=float).reshape(n, 3)
    walls = track.extent if config.walls else None  # the raster's border, as a single run's --walls
    for k in range(n if walls is not None else 0):
        body = walls_problem(*st[k], robot.outline, walls)
        if body:
            raise UsageError(f"with --walls, robot {k}'s start ({st[k][0]:.3g}, {st[k][1]:.3g}) m puts its body {body}; "
                             "start it inside the walls")
    obstacles = ObstacleFleet(spec, track, seeds, starts if starts is not None else [track.start] * n, walls)
    gs = GroundSensors(track, robot, config.noise)
    clock = Ticks.of(config, robot, max_time)
    period, wn = clock.period, robot.wheel_noise * config.noise
    base, limit = robot.wheel_base, robot.max_wheel_speed
    jitter = robot.odometry_jitter * config.noise  # the odometry's stamps (sim/engine/run.py, thymio2_point.yaml)
    noise = BatchNoise(seeds, len(robot.sensors), clock.n_sub, jitter > 0, noise_budget)
    R = noise.rows
    fleet = _Fleet(st, config.motor_lag, ctrl.params.get("turn_angle", math.pi / 2), len(order), inputs)
    prox_every = max(1, round(PROX_PERIOD / period))  # the prox event's 10 Hz, as in sim/engine/run.py
    judging = _Laps(track, n, period, laps)
    judged = judging.judge is not None
    corners = _Corners(spec, ctrl.labels, n)
    sim_time = np.zeros(n)
    last_pose = np.zeros((n, 3))  # each robot's true pose when its run ended
    # a run ends on the tick its machine enters a terminal state, as in sim/engine/run.py
    terminal = np.array([spec.states[name].terminal for name in ctrl.names] + [False])
    any_terminal = bool(terminal.any())
    drive = accel.drive_many if accel.enabled() else drive_batch  # the same numbers (sim/_jit/accel.py)
    if drive is accel.drive_many:
        accel.threads_for(n)  # the threaded kernels compiled or loaded now, not on the clock
    wall0 = time.perf_counter()
    k, robot_ticks, finished_all = 0, 0, False
    for k in range(clock.last + 1):
        t = k * period
        r = k % R
        if r == 0:
            noise.refill(k)
        x, y, yaw = fleet.pose
        if k % clock.sample_every == 0:  # the draws: (sensors, robots), a view
            gs.read_into(x, y, yaw, noise.g[:, r, :].T, order, fleet.reading)
        if obstacles.reads and k % prox_every == 0:
            obstacles.read_into(fleet.ids, x, y, yaw, fleet.inputs)
        v, w = ctrl.step(t, fleet.reading, fleet.odo, fleet.inputs if spec.inputs else None)
        robot_ticks += len(fleet.ids)
        if ctrl.fires:  # some robot took a transition this tick
            corners.record(ctrl.fired, fleet, fleet.odo[:, 2], yaw)
        stopped = terminal[ctrl.si] if any_terminal else None
        stopped = stopped if stopped is not None and stopped.any() else None  # None: no robot stops now
        at_chunk = k % CHUNK == CHUNK - 1
        if judged:
            judging.add(fleet.pose, at_chunk or stopped is not None)
        if (at_chunk and judged) or stopped is not None:
            finished = judging.finished(stopped, at_chunk, t, give_up_after, fleet.ids) if judged else stopped.copy()
            sim_time[fleet.ids[finished]] = t
            last_pose[fleet.ids[finished]] = fleet.pose[:, finished].T
            if finished.all():
                finished_all = True
                break
            if finished.any():  # each robot's numbers are its own: the others run on unchanged
                alive = ~finished
                for part in (fleet, ctrl, noise) + ((judging,) if judged else ()):
                    part.keep(alive)
                v, w = v[alive], w[alive]  # this tick's commands, still to drive
        if k == clock.last:  # the pose of the run's last tick, as the last row of a single run's trace
            last_pose[fleet.ids] = fleet.pose.T
        stamps = noise.j[:, r] if jitter > 0 else fleet.stamp  # without jitter the stamps are not read
        before = fleet.pose.copy() if obstacles.stop else None
        drive(v, w, base, limit, fleet.queue, k % len(fleet.queue), fleet.odo, jitter, stamps, fleet.stamp, period,
              fleet.pose, fleet.acting, config.actuation_delay, noise.u[:, r, :], wn, clock.sub_dt, fleet.trig,
              fleet.known)
        if walls is not None:  # the body stops at a wall, as in a single run
            _stop_at_walls(fleet.pose, robot.outline, walls, fleet.known)
        if before is not None:  # an obstacle stops a robot where it was, as in a single run
            stopped_at = obstacles.stop_all(fleet.ids, before, fleet.pose)
            fleet.known[1, stopped_at] = False  # its carried sine and cosine are of the pose it did not reach
    if not finished_all:
        if judged:
            judging.flush()
            judging.settle(range(len(fleet.ids)), fleet.ids)
        sim_time[fleet.ids] = k * period
    return BatchRun(judging.good, sim_time, corners.over, corners.over_true, corners.err, time.perf_counter() - wall0,
                    robot_ticks, obstacles.collisions() if obstacles.stop else None, last_pose)


def _stop_at_walls(pose, outline, walls, known) -> None:
    """Every robot moved back inside the walls, in ``pose`` (3, robots), as sim/engine/run.py's
    stop_at_walls moves a single run's; a moved robot's carried sine and cosine are dropped."""
    for i in range(pose.shape[1]):
        x, y = stop_at_walls(float(pose[0, i]), float(pose[1, i]), float(pose[2, i]), outline, walls)
        if x != pose[0, i] or y != pose[1, i]:
            pose[0, i], pose[1, i] = x, y
            known[1, i] = False


__all__ = ["FEED_POINTS", "BatchRun", "simulate_batch"]
