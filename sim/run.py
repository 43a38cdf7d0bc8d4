"""The control loop: a controller and a simulated Thymio, ticked at the control rate.

Every random draw comes from the one numpy Generator made from the run's seed, so a seed
gives the identical trace. The controller sees only odometry and sensor readings; the
metrics see only the true pose.
"""
from __future__ import annotations

import math
import time
from math import cos, sin
from dataclasses import dataclass, field

import numpy as np

from .floor import GroundSensors
from .kinematics import arc, wheel_speeds
from .metrics import LapCounter, score_laps, summarize
from .robot import RobotProfile
from .track import Track

from thymio_fsm import Observation


@dataclass(frozen=True)
class SimConfig:
    control_rate: float = 10.0  # Hz
    physics_dt: float = 0.01  # s; wheel noise is drawn once per physics step, as in Enki
    motor_lag: int = 0  # control ticks between a command and its effect
    noise: float = 1.0  # multiplies the profile's sensor and wheel noise (0: a noiseless world)


class _Noise:
    """Blocks of draws from one Generator, in a fixed order: fast, and the same for the same seed."""

    def __init__(self, rng: np.random.Generator, block: int = 8192):
        self.rng, self.block = rng, block
        self._g, self._gi = [], 0
        self._u, self._ui = [], 0

    def gauss(self) -> float:
        if self._gi >= len(self._g):
            self._g, self._gi = self.rng.standard_normal(self.block).tolist(), 0
        self._gi += 1
        return self._g[self._gi - 1]

    def uniform(self) -> float:  # in [-1, 1)
        if self._ui >= len(self._u):
            self._u, self._ui = self.rng.uniform(-1.0, 1.0, self.block).tolist(), 0
        self._ui += 1
        return self._u[self._ui - 1]

    def uniforms(self, n: int) -> list:
        """The next n uniform draws in [-1, 1), in the same order as n calls of uniform()."""
        i = self._ui
        if i + n <= len(self._u):
            self._ui = i + n
            return self._u[i:i + n]
        return [self.uniform() for _ in range(n)]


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


def simulate(ctrl, track: Track, robot: RobotProfile, *, seed: int = 0, start=None, laps: int = 10,
             max_time: float = 600.0, config: SimConfig = SimConfig(), progress=None,
             give_up_after: float | None = None) -> Run:
    """Run one robot until ``laps`` laps are done or ``max_time`` simulated seconds have passed.

    ``give_up_after``: also stop once this many simulated seconds pass without a lap being
    completed (since the start or the last lap): a lost robot's run ends early.
    """
    rng = np.random.default_rng(seed)
    noise = _Noise(rng)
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
    base, limit = robot.wheel_base, robot.max_wheel_speed
    sample_every = max(1, int(round(config.control_rate / robot.sensor_rate))) if robot.sensor_rate < config.control_rate else 1
    pending = [(0.0, 0.0)] * config.motor_lag
    counter = LapCounter(track) if track.lanes else None
    T, X, Y, YAW, OD, RD, ST, FI, V, W = [], [], [], [], [], [], [], [], [], []
    reading = None
    wall0 = time.perf_counter()
    max_ticks = int(math.ceil(max_time * config.control_rate))
    step = ctrl.step
    for k in range(max_ticks + 1):
        t = k * period
        if k % sample_every == 0 or reading is None:
            raw = sensors.read(x, y, yaw, noise.gauss)
            reading = tuple(raw[i] for i in order)
        cmd = step(Observation(t, reading, (ox, oy, oyaw)))
        T.append(t), X.append(x), Y.append(y), YAW.append(yaw), OD.append((ox, oy, oyaw))
        RD.append(reading), ST.append(cmd.state), FI.append(cmd.fired), V.append(cmd.v), W.append(cmd.w)
        if counter is not None:
            n_laps = counter.update(x, y, k)
            if n_laps >= laps:
                break
            if give_up_after is not None and k % 50 == 0:
                last = counter.laps[-1][2] * period if counter.laps else 0.0
                if t - last > give_up_after:
                    break
        if progress is not None and k % 200 == 0:
            progress(t)
        left, right = wheel_speeds(cmd.v, cmd.w, base, limit)
        if config.motor_lag:
            pending.append((left, right))
            left, right = pending.pop(0)
        if not measured:  # what the robot believes: its commands, one exact arc
            ox, oy, oyaw = arc(ox, oy, oyaw, left, right, base, period)
        if measured or not wheel_noise:
            for _ in range(n_sub):
                tl = left * (1.0 + wheel_noise * noise.uniform()) if wheel_noise else left
                tr = right * (1.0 + wheel_noise * noise.uniform()) if wheel_noise else right
                x, y, yaw = arc(x, y, yaw, tl, tr, base, sub_dt)
                if measured:
                    ml = tl * (1.0 + odo_noise * noise.gauss()) if odo_noise else tl
                    mr = tr * (1.0 + odo_noise * noise.gauss()) if odo_noise else tr
                    ox, oy, oyaw = arc(ox, oy, oyaw, ml, mr, base, sub_dt)
        else:  # the hot path: the same arithmetic as arc(), inlined over the physics steps
            u = noise.uniforms(2 * n_sub)
            s0, c0 = sin(yaw), cos(yaw)
            for i in range(0, 2 * n_sub, 2):
                tl = left * (1.0 + wheel_noise * u[i])
                tr = right * (1.0 + wheel_noise * u[i + 1])
                v = 0.5 * (tl + tr)
                dth = (tr - tl) / base * sub_dt
                if -1e-9 < dth < 1e-9:
                    mid = yaw + 0.5 * dth
                    x += v * sub_dt * cos(mid)
                    y += v * sub_dt * sin(mid)
                    yaw += dth
                    s0, c0 = sin(yaw), cos(yaw)
                else:
                    r = v * sub_dt / dth
                    yaw += dth
                    s1, c1 = sin(yaw), cos(yaw)
                    x += r * (s1 - s0)
                    y -= r * (c1 - c0)
                    s0, c0 = s1, c1
    wall = time.perf_counter() - wall0
    trace = Trace(np.array(T), np.array(X), np.array(Y), np.array(YAW), np.array(OD), np.array(RD, dtype=np.int16),
                  ST, FI, np.array(V), np.array(W), tuple(ctrl.spec.sensors))
    lap_list = score_laps(track, trace.t, trace.x, trace.y, counter.laps) if counter else []
    return Run(trace, lap_list, summarize(track, trace, lap_list, wall), seed,
               tuple(start if start is not None else track.start), config, track, robot)
