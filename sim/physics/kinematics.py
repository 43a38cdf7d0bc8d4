"""Differential-drive kinematics as small pure functions: pose, wheel speeds, dt -> pose.

Each rule is here once, in a scalar form (one robot, sim/engine/run.py) and an array form (N robots,
sim/engine/batch.py) that add up the same numbers in the same order, so a robot of a batch follows the
single simulator's trajectory bit for bit (tests/sim/test_batch.py).
"""
from __future__ import annotations

import math
from math import cos, sin

import numpy as np

# a turn this small (rad over one step) is a straight line: below it the arc's formula divides by ~0
# and the series of the straight line is exact to ~1e-18 (numba reads it as a constant)
STRAIGHT = 1e-9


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


def wheel_speeds_batch(v, w, wheel_base: float, limit: float):
    """``wheel_speeds`` over arrays of robots."""
    half = 0.5 * wheel_base * w
    return np.clip(v - half, -limit, limit), np.clip(v + half, -limit, limit)


def arc(x: float, y: float, yaw: float, left: float, right: float, wheel_base: float, dt: float):
    """Exact pose after driving wheel speeds (left, right) for dt: a straight line or a circular arc."""
    return arc_from(x, y, yaw, 0.0, 0.0, False, left, right, wheel_base, dt)[:3]


def arc_from(x, y, yaw, s0, c0, known, left, right, wheel_base, dt):
    """``arc``, given sin and cos of ``yaw`` when ``known`` (the last call's): (x, y, yaw, sin yaw,
    cos yaw, known) after it. A straight step leaves them known only if the heading did not move
    (and is not zero, whose sign a step could flip)."""
    v = 0.5 * (left + right)
    w = (right - left) / wheel_base
    dth = w * dt
    if abs(dth) < STRAIGHT:  # straight (the series below is exact to ~1e-18 here)
        c, s = math.cos(yaw + 0.5 * dth), math.sin(yaw + 0.5 * dth)
        return x + v * dt * c, y + v * dt * s, yaw + dth, s0, c0, known and dth == 0.0 and yaw != 0.0
    if not known:
        s0, c0 = math.sin(yaw), math.cos(yaw)
    r = v / w
    yaw2 = yaw + dth
    s2, c2 = math.sin(yaw2), math.cos(yaw2)
    return x + r * (s2 - s0), y - r * (c2 - c0), yaw2, s2, c2, True


def arc_batch(x, y, yaw, left, right, wheel_base, dt):
    """``arc`` over numpy arrays of robots (the batch simulator's step)."""
    v = 0.5 * (left + right)
    w = (right - left) / wheel_base
    dth = w * dt
    yaw2 = yaw + dth
    straight = np.abs(dth) < STRAIGHT
    safe_w = np.where(straight, 1.0, w)
    r = v / safe_w
    mid = yaw + 0.5 * dth
    nx = np.where(straight, x + v * dt * np.cos(mid), x + r * (np.sin(yaw2) - np.sin(yaw)))
    ny = np.where(straight, y + v * dt * np.sin(mid), y - r * (np.cos(yaw2) - np.cos(yaw)))
    return nx, ny, yaw2


def physics_steps(x: float, y: float, yaw: float, left: float, right: float, u, wheel_noise: float,
                  wheel_base: float, sub_dt: float, before=(0.0, 0.0), delay: int = 0):
    """The true pose after one control tick of physics steps: each step's wheel speeds get their
    own uniform slip (``u``: two draws per step, left then right) and drive one exact arc.
    The first ``delay`` steps still drive the previous command, ``before`` (Enki: one step)."""
    return arcs(x, y, yaw, left, right, before[0], before[1], delay, u, wheel_noise, wheel_base, sub_dt)


def arcs(x, y, yaw, left, right, before_left, before_right, delay, u, wheel_noise, wheel_base, sub_dt):
    """``physics_steps`` with plain arguments: the one loop that both runs in Python and is
    compiled by numba (sim/_jit/accel.py), so the two cannot drift apart."""
    return arcs_from(x, y, yaw, sin(yaw), cos(yaw), left, right, before_left, before_right, delay, u, wheel_noise,
                     wheel_base, sub_dt)[:3]


def arcs_from(x, y, yaw, s0, c0, left, right, before_left, before_right, delay, u, wheel_noise, wheel_base, sub_dt):
    """``arcs`` given the sine and cosine of ``yaw`` (the last call's, when the heading has not
    changed since): (x, y, yaw, sin yaw, cos yaw) after the steps, the last two for the next call."""
    for i in range(len(u) // 2):
        if i < delay:
            lw, rw = before_left, before_right
        else:
            lw, rw = left, right
        tl = lw * (1.0 + wheel_noise * u[2 * i])
        tr = rw * (1.0 + wheel_noise * u[2 * i + 1])
        v = 0.5 * (tl + tr)
        dth = (tr - tl) / wheel_base * sub_dt
        if -STRAIGHT < dth < STRAIGHT:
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
    return x, y, yaw, s0, c0


def physics_steps_batch(x, y, yaw, left, right, u, wheel_noise: float, wheel_base: float, sub_dt: float,
                        before=None, delay: int = 0):
    """``physics_steps`` over arrays of robots: ``u`` is (2 * steps, robots). All steps at once, on
    (steps, robots) arrays; cumulative sums over rows that start with the current pose add up in
    the same order as the scalar loop does."""
    steps = u.shape[0] // 2
    if steps == 1 and not delay:  # one step a tick (100 Hz control): the same sums, without the stacking
        return _one_step_batch(x, y, yaw, left, right, u, wheel_noise, wheel_base, sub_dt)
    if delay:
        left = np.vstack([np.broadcast_to(before[0], (min(delay, steps), left.size)),
                          np.broadcast_to(left, (max(0, steps - delay), left.size))])
        right = np.vstack([np.broadcast_to(before[1], (min(delay, steps), right.size)),
                           np.broadcast_to(right, (max(0, steps - delay), right.size))])
    tl = left * (1.0 + wheel_noise * u[0::2])
    tr = right * (1.0 + wheel_noise * u[1::2])
    vv = 0.5 * (tl + tr)
    dth = (tr - tl) / wheel_base * sub_dt
    yaws = np.cumsum(np.vstack([yaw[None, :], dth]), axis=0)
    sy, cy = np.sin(yaws), np.cos(yaws)
    straight = (dth > -STRAIGHT) & (dth < STRAIGHT)
    mid = yaws[:-1] + 0.5 * dth
    with np.errstate(divide="ignore", invalid="ignore"):  # r is not used where the step is straight
        r = vv * sub_dt / dth
        dx = np.where(straight, vv * sub_dt * np.cos(mid), r * (sy[1:] - sy[:-1]))
        dy = np.where(straight, vv * sub_dt * np.sin(mid), -(r * (cy[1:] - cy[:-1])))
    x = np.cumsum(np.vstack([x[None, :], dx]), axis=0)[-1]
    y = np.cumsum(np.vstack([y[None, :], dy]), axis=0)[-1]
    return x, y, yaws[-1]


def _one_step_batch(x, y, yaw, left, right, u, wheel_noise, wheel_base, sub_dt):
    """``physics_steps_batch`` for one physics step, in the scalar loop's order of operations."""
    tl = left * (1.0 + wheel_noise * u[0])
    tr = right * (1.0 + wheel_noise * u[1])
    vv = 0.5 * (tl + tr)
    dth = (tr - tl) / wheel_base * sub_dt
    yaw2 = yaw + dth
    straight = (dth > -STRAIGHT) & (dth < STRAIGHT)
    mid = yaw + 0.5 * dth
    with np.errstate(divide="ignore", invalid="ignore"):  # r is not used where the step is straight
        r = vv * sub_dt / dth
        dx = np.where(straight, vv * sub_dt * np.cos(mid), r * (np.sin(yaw2) - np.sin(yaw)))
        dy = np.where(straight, vv * sub_dt * np.sin(mid), -(r * (np.cos(yaw2) - np.cos(yaw))))
    return x + dx, y + dy, yaw2


def drive_batch(v, w, wheel_base: float, limit: float, queue, slot: int, odo, jitter: float, stamps, stamp,
                period: float, pose, acting, delay: int, draws, wheel_noise: float, sub_dt: float,
                trig=None, known=None) -> None:
    """One control tick of every robot's motion after its command, in place (sim/engine/batch.py's step;
    compiled in sim/_jit/accel.py): wheel speeds, the motor lag, the odometry arc, the physics steps.

    ``queue`` (lag + 1, 2, robots) holds the last wheel speeds, written at ``slot`` (the tick
    modulo lag + 1): a command acts ``lag`` ticks later, zero before. ``odo`` (robots, 3) is the
    odometry, integrated over the period, or, with odometry ``jitter``, over the period plus this
    tick's stamp error (``jitter * stamps``) less the last one's (``stamp``, updated). ``pose``
    (3, robots) is the true pose; ``acting`` (2, robots) the wheel speeds of the last tick, which
    the first ``delay`` physics steps still drive; ``draws`` (robots, 2 * steps) the wheel slips.
    ``trig`` (4, robots) and ``known`` (2, robots) carry the compiled form's sines and cosines of
    the odometry's and the true heading from tick to tick; this form computes them afresh, which
    gives the same numbers."""
    queue[slot, 0], queue[slot, 1] = wheel_speeds_batch(v, w, wheel_base, limit)
    acts = queue[(slot + 1) % len(queue)]
    left, right = acts[0].copy(), acts[1].copy()
    if jitter > 0:
        new = jitter * stamps
        dt = period + new - stamp
        stamp[:] = new
    else:
        dt = period
    odo[:, 0], odo[:, 1], odo[:, 2] = arc_batch(odo[:, 0], odo[:, 1], odo[:, 2], left, right, wheel_base, dt)
    pose[0], pose[1], pose[2] = physics_steps_batch(pose[0], pose[1], pose[2], left, right, draws.T, wheel_noise,
                                                    wheel_base, sub_dt, (acting[0], acting[1]), delay)
    acting[0], acting[1] = left, right


def body_to_world(x: float, y: float, yaw: float, bx: float, by: float) -> tuple[float, float]:
    """World position of a point fixed on the robot at (bx, by) in the body frame (x forward, y left)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return x + c * bx - s * by, y + s * bx + c * by


__all__ = ["STRAIGHT", "wheel_speeds", "wheel_speeds_batch", "arc", "arc_from", "arc_batch", "physics_steps", "arcs",
           "arcs_from", "physics_steps_batch", "drive_batch", "body_to_world"]
