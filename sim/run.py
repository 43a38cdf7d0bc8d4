"""The control loop: a controller and a simulated Thymio, ticked at the control rate.

Every random draw comes from the one numpy Generator made from the run's seed, so a seed
gives the identical trace. The controller sees only odometry and sensor readings; the
metrics see only the true pose.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .floor import GroundSensors
from .kinematics import arc, physics_steps, wheel_speeds
from .metrics import CHUNK, LapJudge, summarize
from .robot import RobotProfile
from .track import Track

from thymio_fsm import Observation


@dataclass(frozen=True)
class SimConfig:
    control_rate: float = 10.0  # Hz
    physics_dt: float = 0.01  # s; wheel noise is drawn once per physics step, as in Enki
    motor_lag: int = 0  # control ticks between a command and its effect
    noise: float = 1.0  # multiplies the profile's sensor and wheel noise (0: a noiseless world)


class TickNoise:
    """A robot's random draws, in blocks of whole ticks from its own Generator.

    Every tick takes one row of each block: a Gaussian per ground sensor, two uniforms (one per
    wheel) per physics step, and, for measured odometry, two Gaussians per physics step. The
    blocks are drawn in a fixed order, so the batch simulator, refilling every robot's blocks at
    the same ticks, gets exactly the numbers this one does for the same seed.
    """

    BLOCK = 256

    def __init__(self, rng: np.random.Generator, sensors: int, steps: int, measured: bool):
        self.rng, self.sensors, self.steps, self.measured = rng, sensors, steps, measured
        self.k = self.BLOCK

    def draw_block(self):
        rng, B = self.rng, self.BLOCK
        g = rng.standard_normal((B, self.sensors))
        u = rng.uniform(-1.0, 1.0, (B, 2 * self.steps))
        o = rng.standard_normal((B, 2 * self.steps)) if self.measured else None
        return g, u, o

    def tick(self):
        if self.k >= self.BLOCK:
            g, u, o = self.draw_block()
            self._g, self._u = g.tolist(), u.tolist()
            self._o = o.tolist() if o is not None else None
            self.k = 0
        k = self.k
        self.k += 1
        return self._g[k], self._u[k], (self._o[k] if self._o is not None else None)


@dataclass
class Trace:
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    odom: np.ndarray  # (n, 3)
    readings: np.ndarray  # (n, sensors)
    state: list
    fired: list
    v: np.ndarray
    w: np.ndarray
    sensors: tuple = ()

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class Run:
    trace: Trace
    laps: list
    summary: dict
    seed: int
    start: tuple
    config: SimConfig
    track: Track = field(repr=False, default=None)
    robot: RobotProfile = field(repr=False, default=None)


def sensor_order(ctrl, robot: RobotProfile) -> list[int]:
    """Index in the robot's sensor list of each sensor the machine reads."""
    names = [s.name for s in robot.sensors]
    missing = [s for s in ctrl.spec.sensors if s not in names]
    if missing:
        raise ValueError(f"machine {ctrl.spec.name!r} reads sensors {', '.join(missing)} that robot "
                         f"{robot.name!r} does not have (it has {', '.join(names)})")
    return [names.index(s) for s in ctrl.spec.sensors]


def simulate(ctrl, track: Track, robot: RobotProfile, *, seed: int = 0, start=None, laps: int | None = 10,
             max_time: float = 600.0, config: SimConfig = SimConfig(), progress=None,
             give_up_after: float | None = None) -> Run:
    """Run one robot until ``laps`` laps are done or ``max_time`` simulated seconds have passed.

    Laps are judged online (sim/metrics.py) and checked every ``CHUNK`` ticks, so a run ends
    within CHUNK ticks after its last lap. ``laps=None`` runs for ``max_time``. On a track that
    cannot count laps, asking for laps is an error.
    ``give_up_after``: also stop once this many simulated seconds pass without a lap being
    completed (since the start or the last lap): a lost robot's run ends early.
    """
    if laps is not None and not track.can_count_laps:
        raise ValueError(f"track {track.name!r} has no centre-line, so it cannot count laps; give it "
                         "'corners:' or 'segments:' (docs/tracks.md), or run for a time instead of laps")
    rng = np.random.default_rng(seed)
    sensors = GroundSensors(track, robot, config.noise)
    order = sensor_order(ctrl, robot)
    ctrl.reset()
    x, y, yaw = start if start is not None else track.start
    ox, oy, oyaw = x, y, yaw  # odometry starts calibrated in the track frame, as the report's did
    period = 1.0 / config.control_rate
    n_sub = max(1, int(round(period / config.physics_dt)))
    sub_dt = period / n_sub
    wheel_noise = robot.wheel_noise * config.noise
    odo_noise = robot.odometry_noise * config.noise
    measured = robot.odometry == "measured"
    noise = TickNoise(rng, len(robot.sensors), n_sub, measured)
    base, limit = robot.wheel_base, robot.max_wheel_speed
    sample_every = max(1, int(round(config.control_rate / robot.sensor_rate))) if robot.sensor_rate < config.control_rate else 1
    pending = [(0.0, 0.0)] * config.motor_lag
    judge = LapJudge(track, 1, period) if track.can_count_laps else None
    fed = 0
    T, X, Y, YAW, OD, RD, ST, FI, V, W = [], [], [], [], [], [], [], [], [], []
    reading = None
    wall0 = time.perf_counter()
    max_ticks = int(math.ceil(max_time * config.control_rate))
    step = ctrl.step
    for k in range(max_ticks + 1):
        t = k * period
        g_row, u, o_row = noise.tick()
        if k % sample_every == 0 or reading is None:
            raw = sensors.read(x, y, yaw, g_row)
            reading = tuple(raw[i] for i in order)
        cmd = step(Observation(t, reading, (ox, oy, oyaw)))
        T.append(t), X.append(x), Y.append(y), YAW.append(yaw), OD.append((ox, oy, oyaw))
        RD.append(reading), ST.append(cmd.state), FI.append(cmd.fired), V.append(cmd.v), W.append(cmd.w)
        if judge is not None and k - fed == CHUNK - 1:
            judge.feed(X[fed:], Y[fed:], YAW[fed:])
            fed = k + 1
            done = judge.laps[0]
            if laps is not None and len(done) >= laps:
                break
            if give_up_after is not None and t - (done[-1].t_end if done else 0.0) > give_up_after:
                break
        if progress is not None and k % 200 == 0:
            progress(t)
        left, right = wheel_speeds(cmd.v, cmd.w, base, limit)
        if config.motor_lag:
            pending.append((left, right))
            left, right = pending.pop(0)
        if not measured:  # what the robot believes: its commands, one exact arc
            ox, oy, oyaw = arc(ox, oy, oyaw, left, right, base, period)
        if measured:
            for i in range(n_sub):
                tl = left * (1.0 + wheel_noise * u[2 * i])
                tr = right * (1.0 + wheel_noise * u[2 * i + 1])
                x, y, yaw = arc(x, y, yaw, tl, tr, base, sub_dt)
                ml = tl * (1.0 + odo_noise * o_row[2 * i])
                mr = tr * (1.0 + odo_noise * o_row[2 * i + 1])
                ox, oy, oyaw = arc(ox, oy, oyaw, ml, mr, base, sub_dt)
        else:
            x, y, yaw = physics_steps(x, y, yaw, left, right, u, wheel_noise, base, sub_dt)
    wall = time.perf_counter() - wall0
    trace = Trace(np.array(T), np.array(X), np.array(Y), np.array(YAW), np.array(OD), np.array(RD, dtype=np.int16),
                  ST, FI, np.array(V), np.array(W), tuple(ctrl.spec.sensors))
    lap_list = []
    if judge is not None:
        judge.feed(X[fed:], Y[fed:], YAW[fed:])
        lap_list = judge.laps[0][:laps] if laps is not None else judge.laps[0]
    return Run(trace, lap_list, summarize(track, trace, lap_list, wall, laps), seed,
               tuple(start if start is not None else track.start), config, track, robot)
