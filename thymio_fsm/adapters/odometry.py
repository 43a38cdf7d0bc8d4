"""Dead reckoning from measured wheel speeds: exact arcs between two samples."""
from __future__ import annotations

import math
from ..errors import UsageError


class Odometry:
    """Integrates (left, right) wheel speeds in m/s into a pose (x, y, yaw)."""

    def __init__(self, wheel_base: float, pose=(0.0, 0.0, 0.0)):
        if not wheel_base > 0:
            raise UsageError(f"wheel_base must be positive, got {wheel_base}")
        self.wheel_base = wheel_base
        self.x, self.y, self.yaw = (float(v) for v in pose)

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.yaw

    def update(self, left: float, right: float, dt: float) -> tuple[float, float, float]:
        """Advance by dt seconds at constant wheel speeds; returns the new pose."""
        if dt < 0:
            raise UsageError(f"dt must not be negative, got {dt}")
        v = 0.5 * (left + right)
        dth = (right - left) / self.wheel_base * dt
        if abs(dth) < 1e-12:
            self.x += v * dt * math.cos(self.yaw + 0.5 * dth)
            self.y += v * dt * math.sin(self.yaw + 0.5 * dth)
        else:
            r = v * dt / dth
            self.x += r * (math.sin(self.yaw + dth) - math.sin(self.yaw))
            self.y -= r * (math.cos(self.yaw + dth) - math.cos(self.yaw))
        self.yaw += dth
        return self.pose


__all__ = ["Odometry"]
