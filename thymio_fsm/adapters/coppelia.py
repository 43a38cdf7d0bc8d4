"""Drive a Thymio in CoppeliaSim, the report's own set-up, through its ZeroMQ remote API
(``coppeliasim-zmqremoteapi-client``, extra ``[coppelia]``).

    from coppeliasim_zmqremoteapi_client import RemoteAPIClient
    client = RemoteAPIClient(); sim = client.require("sim")
    link = CoppeliaLink(ctrl, sim, left_motor=sim.getObject("/Thymio/leftMotor"), ...)
    link.run(client, seconds=600)

Ground sensors are read as vision sensors (average intensity x 1023, CoppeliaSim's floor reading
1023 as in the report) unless ``read_ground`` is given; odometry integrates the wheel joints'
velocities. The simulation is stepped in lock-step with the controller; both wheels are set to
0 on every way out. Tested against a fake ``sim`` (tests/backends/test_adapters.py).
"""
from __future__ import annotations

import math
import time

from ..runtime import Observation
from .odometry import Odometry
from .safety import STALE_PERIODS, Watchdog, saturate
from ..errors import UsageError
from ..runtime import READING_HIGH

WHEEL_RADIUS = 0.022  # m (ros-aseba URDF)
WHEEL_BASE = 0.094  # m
MAX_WHEEL_SPEED = 0.166  # m/s, the Thymio's: a faster command slows both wheels by one factor


def vision_intensity(sim, handle) -> float:
    """A vision sensor's average intensity (auxiliary packet 1, entry 10) as a reading 0..1023."""
    result = sim.readVisionSensor(handle)
    packet = result[1] if isinstance(result, (list, tuple)) and len(result) > 1 else None
    if not packet or len(packet) < 11:
        raise RuntimeError(f"vision sensor {handle} returned no image data: {result!r}")
    return max(0.0, min(float(READING_HIGH), READING_HIGH * float(packet[10])))


def joint_speed_to_mps(omega: float, wheel_radius: float = WHEEL_RADIUS) -> float:
    return float(omega) * wheel_radius


def mps_to_joint_speed(v: float, wheel_radius: float = WHEEL_RADIUS) -> float:
    if not math.isfinite(v):
        raise UsageError(f"wheel speed must be finite, got {v}")
    return v / wheel_radius


class CoppeliaLink:
    def __init__(self, ctrl, sim, *, left_motor, right_motor, ground_sensors, wheel_radius: float = WHEEL_RADIUS,
                 wheel_base: float = WHEEL_BASE, read_ground=None, steps_per_tick: int = 1,
                 max_wheel_speed: float = MAX_WHEEL_SPEED, period: float | None = None, stale_periods: int = STALE_PERIODS,
                 say=None):
        if len(ground_sensors) != len(ctrl.spec.sensors):
            raise UsageError(f"machine reads {len(ctrl.spec.sensors)} ground sensors, {len(ground_sensors)} given")
        self.ctrl, self.sim = ctrl, sim
        self.left_motor, self.right_motor, self.ground_sensors = left_motor, right_motor, list(ground_sensors)
        self.wheel_radius, self.wheel_base = wheel_radius, wheel_base
        self.read_ground = read_ground or (lambda h: vision_intensity(sim, h))
        self.steps_per_tick = steps_per_tick
        self.odometry = Odometry(wheel_base)
        self.ticks = 0
        self.max_wheel_speed = max_wheel_speed
        # simulation time that does not move on means nothing fresh is coming (a paused or lost simulator)
        self.watchdog = Watchdog(period or ctrl.spec.tick_period(), ("simulation",), stale_periods, on_stale=say, on_fresh=say)
        self._wall = time.monotonic

    def _set(self, left: float, right: float) -> None:
        self.sim.setJointTargetVelocity(self.left_motor, mps_to_joint_speed(left, self.wheel_radius))
        self.sim.setJointTargetVelocity(self.right_motor, mps_to_joint_speed(right, self.wheel_radius))

    def stop(self) -> bool:
        try:
            self._set(0.0, 0.0)
            return True
        except Exception:  # the remote API is gone; nothing more can be done from here
            return False

    def run(self, client, seconds: float | None = None, max_ticks: int | None = None) -> None:
        sim = self.sim
        try:
            last = sim.getSimulationTime()
            seen = None
            while True:
                now = sim.getSimulationTime()
                if (seconds is not None and now >= seconds) or (max_ticks is not None and self.ticks >= max_ticks):
                    break
                wall = self._wall()
                if seen is None or now > seen:
                    self.watchdog.fresh("simulation", wall)
                    seen = now
                if self.watchdog.stale(wall) is not None:
                    self._set(0.0, 0.0)
                    self.ticks += 1
                    for _ in range(self.steps_per_tick):
                        client.step()
                    continue
                left = joint_speed_to_mps(sim.getJointVelocity(self.left_motor), self.wheel_radius)
                right = joint_speed_to_mps(sim.getJointVelocity(self.right_motor), self.wheel_radius)
                pose = self.odometry.update(left, right, now - last)
                last = now
                ground = [self.read_ground(h) for h in self.ground_sensors]
                cmd = self.ctrl.step(Observation(now, ground, pose))
                self._set(*saturate(*cmd.wheel_speeds(self.wheel_base), self.max_wheel_speed))
                self.ticks += 1
                for _ in range(self.steps_per_tick):
                    client.step()
        finally:
            self.stop()


__all__ = ["WHEEL_RADIUS", "WHEEL_BASE", "MAX_WHEEL_SPEED", "vision_intensity", "joint_speed_to_mps",
           "mps_to_joint_speed", "CoppeliaLink"]
