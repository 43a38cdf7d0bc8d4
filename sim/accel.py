"""Compiled kernels for the simulator's hottest loop, the physics steps, when numba is installed.

numba is optional (the ``fast`` extra, which ``dev`` includes). Without it, or with the
environment variable ``THYMIO_FSM_NUMBA=0``, sim/kinematics.py's Python and numpy code runs
instead. The one-robot kernel is sim.kinematics.arcs itself, compiled; the batch kernel
loops it over robots. With no fast-math, both give the fallback's numbers to the last bit: tests/test_accel.py runs every path against the
others, and the single and batch simulators stay bitwise identical whichever is in use.

The physics steps are where the time goes (docs/benchmarks.md, "Where the time goes"): at
10 Hz control, ten arcs a tick, each with a sine and a cosine, in a Python loop for one robot or
as a dozen passes over (steps, robots) arrays for many.
"""
from __future__ import annotations

import contextlib
import os

from .kinematics import arcs

ENV = "THYMIO_FSM_NUMBA"

try:  # a missing or broken numba is the same as none: the fallback is always complete
    if os.environ.get(ENV, "1") == "0":
        raise ImportError(f"{ENV}=0")
    import numba
except Exception:  # noqa: BLE001 - numba's import can fail in more ways than ImportError (llvmlite)
    numba = None

_enabled = numba is not None


def available() -> bool:
    """True when numba imported (and was not turned off by THYMIO_FSM_NUMBA=0)."""
    return numba is not None


def enabled() -> bool:
    """True when the simulators made from now on use the compiled kernels."""
    return _enabled


@contextlib.contextmanager
def pure():
    """Within the block, simulators are made with the Python and numpy code (tests compare)."""
    global _enabled
    before, _enabled = _enabled, False
    try:
        yield
    finally:
        _enabled = before


def _physics_many(x, y, yaw, left, right, before_left, before_right, delay, draws, wheel_noise, wheel_base, sub_dt,
                  out_x, out_y, out_yaw):
    """sim.kinematics.physics_steps_batch: robot j's draws are the row ``draws[j]``."""
    for j in range(x.shape[0]):
        out_x[j], out_y[j], out_yaw[j] = _physics_one_jit(
            x[j], y[j], yaw[j], left[j], right[j], before_left[j], before_right[j], delay, draws[j],
            wheel_noise, wheel_base, sub_dt)


if numba is not None:
    # error_model="numpy": no zero-division check (a straight step never divides), as in Python's
    # branch; fastmath stays off so every sum rounds as the fallback's does
    _physics_one_jit = numba.njit(cache=True, error_model="numpy")(arcs)
    _physics_many_jit = numba.njit(cache=True, error_model="numpy")(_physics_many)
    physics_one = _physics_one_jit
else:
    _physics_one_jit = _physics_many_jit = physics_one = None


def physics_many(x, y, yaw, left, right, u, wheel_noise, wheel_base, sub_dt, before=None, delay: int = 0):
    """The compiled physics_steps_batch, with its signature: new (x, y, yaw) arrays. ``u`` is
    (2 * steps, robots) as there; the kernel reads it robot by robot, so it is fastest when each
    robot's draws are contiguous (sim/noise.py's robot-major buffers, transposed)."""
    import numpy as np
    n = x.shape[0]
    out_x, out_y, out_yaw = np.empty(n), np.empty(n), np.empty(n)
    if before is None:
        before = (left, right)
    bl = np.broadcast_to(np.asarray(before[0], dtype=float), (n,))
    br = np.broadcast_to(np.asarray(before[1], dtype=float), (n,))
    _physics_many_jit(x, y, yaw, np.asarray(left, dtype=float), np.asarray(right, dtype=float), bl, br,
                      int(delay), u.T, float(wheel_noise), float(wheel_base), float(sub_dt), out_x, out_y, out_yaw)
    return out_x, out_y, out_yaw
