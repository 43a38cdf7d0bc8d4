"""Differential-drive kinematics as small pure functions: pose, wheel speeds, dt -> pose."""
from __future__ import annotations

import math

import numpy as np


def wheel_speeds(v: float, w: float, wheel_base: float, limit: float) -> tuple[float, float]:
    """(left, right) wheel speeds for a command, each clipped to +-limit as the Thymio firmware does."""
    half = 0.5 * wheel_base * w
    left, right = v - half, v + half
    if left > limit:
        left = limit
    elif left < -limit:
        left = -limit
    if right > limit:
        right = limit
    elif right < -limit:
        right = -limit
    return left, right


def arc(x: float, y: float, yaw: float, left: float, right: float, wheel_base: float, dt: float):
    """Exact pose after driving wheel speeds (left, right) for dt: a straight line or a circular arc."""
    v = 0.5 * (left + right)
    w = (right - left) / wheel_base
    dth = w * dt
    if abs(dth) < 1e-9:  # straight (the series below is exact to ~1e-18 here)
        c, s = math.cos(yaw + 0.5 * dth), math.sin(yaw + 0.5 * dth)
        return x + v * dt * c, y + v * dt * s, yaw + dth
    r = v / w
    yaw2 = yaw + dth
    return x + r * (math.sin(yaw2) - math.sin(yaw)), y - r * (math.cos(yaw2) - math.cos(yaw)), yaw2


def arc_batch(x, y, yaw, left, right, wheel_base, dt):
    """``arc`` over numpy arrays of robots (the batch simulator's step)."""
    v = 0.5 * (left + right)
    w = (right - left) / wheel_base
    dth = w * dt
    yaw2 = yaw + dth
    straight = np.abs(dth) < 1e-9
    safe_w = np.where(straight, 1.0, w)
    r = v / safe_w
    mid = yaw + 0.5 * dth
    nx = np.where(straight, x + v * dt * np.cos(mid), x + r * (np.sin(yaw2) - np.sin(yaw)))
    ny = np.where(straight, y + v * dt * np.sin(mid), y - r * (np.cos(yaw2) - np.cos(yaw)))
    return nx, ny, yaw2


def body_to_world(x: float, y: float, yaw: float, bx: float, by: float) -> tuple[float, float]:
    """World position of a point fixed on the robot at (bx, by) in the body frame (x forward, y left)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return x + c * bx - s * by, y + s * bx + c * by
