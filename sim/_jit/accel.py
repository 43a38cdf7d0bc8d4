"""Compiled kernels for the simulator's hottest loops, when numba is installed.

numba is optional (the ``fast`` extra, which ``dev`` includes). Without it, or with the
environment variable ``THYMIO_FSM_NUMBA=0``, the Python and numpy code runs instead. The kernels:

- the physics steps: sim.physics.kinematics.arcs_from, compiled, for one robot and for each robot of a batch;
- the ground sensors' read for raster footprints (sim.body.floor.GroundSensors.read);
- the projection of poses on a centre-line (sim.world.centreline.Centreline.project), for the lap judge,
  through a grid of the stretches near each cell on sampled paths (sim.world.centreline.SearchGrid);
- the lap judge's progress and per-stretch maxima (sim.judge.metrics.LapJudge.feed);
- a batch tick's motion after the command (sim.physics.kinematics.drive_batch);
- a batch's noise (sim/_jit/streams.py's PCG64 streams).

The lap judge's kernels are in sim/_jit/lap_kernels.py. Each batch kernel, whose robots' (or points')
work is each their own, has a serial and a threaded form (``kernel(name, n)`` picks, by
thymio_fsm/backends/jit.py's rule), which give the same numbers.

numba caches a kernel by its own file only, so a kernel here that calls sim.physics.kinematics' rules is
not recompiled when kinematics.py alone changes (an installed version changes every file at once);
in a working copy, delete sim/_jit/__pycache__/accel.*.nb? after such a change.

Each repeats its fallback's operations in the same order, with no fast-math, so both give the
same numbers to the last bit: tests/sim/test_accel.py runs every kernel against its fallback, and
the single and batch simulators stay bitwise identical whichever is in use. Where the time went
before them: docs/benchmarks.md, "Where the time goes". The switch (numba's import,
THYMIO_FSM_NUMBA, ``pure()``) is thymio_fsm/backends/jit.py's, shared with the numpy backend's
batch loop (thymio_fsm/backends/kernel.py).
"""
from __future__ import annotations

import contextlib
import math

import numpy as np

from thymio_fsm.errors import UsageError
from thymio_fsm.toolkit import READING_HIGH, READING_LOW, jit, numba

from sim._jit import streams
from sim.physics.kinematics import arc_from, arcs_from, wheel_speeds
from sim._jit.lap_kernels import _judge, _project, _project_grid

_enabled = numba is not None
prange = jit.prange


def available() -> bool:
    """True when numba imported (and was not turned off by THYMIO_FSM_NUMBA=0)."""
    return numba is not None


def enabled() -> bool:
    """True when the simulators made from now on use the compiled kernels. The first time, every
    kernel is compiled (or loaded from numba's cache) on a tiny input: a numba that imports but
    cannot compile them turns the kernels off with a warning, never a traceback mid-run, and
    worker processes forked after this inherit the compiled code."""
    if _enabled and not _checked:
        _check()
    return _enabled


_checked = False


def _check() -> None:
    global _enabled, _checked
    _checked = True
    try:
        with jit.announce("the simulator's kernels"):
            _exercise(_SERIAL)
    except Exception as exc:  # noqa: BLE001 - any failure of numba's means: run the fallback
        _enabled = False
        jit.failed("the simulator's kernels", exc)


_threads_checked = False


def threads_for(n: int) -> bool:
    """True when a batch kernel over ``n`` robots or points runs its threaded form
    (thymio_fsm/backends/jit.py's rule). The first time, every threaded form is compiled (or loaded)
    on a tiny input; one that cannot be turns threads off with a warning."""
    global _threads_checked
    if not jit.threads_for(n):
        return False
    if not _threads_checked:
        _threads_checked = True
        try:
            with jit.announce("the simulator's threaded kernels"):
                _exercise(_THREADED)
        except Exception as exc:  # noqa: BLE001 - numba's parallel compiler failing: the serial forms remain
            jit.threads_off()
            jit.failed("the simulator's threaded kernels", exc)
            return False
    return True


def _exercise(k) -> None:
    """Run every batch kernel of ``k`` (names to compiled functions) once on a tiny input."""
    one = np.zeros(2)
    if k is _SERIAL:  # the single robot's kernels have no threaded form
        physics_one(0.0, 0.0, 0.0, 0.1, 0.1, 0.0, 0.0, 0, one, 0.0, 0.1, 0.01)
        read_one(0.0, 0.0, 0.0, one, np.zeros((1, 2)), np.zeros(4, dtype=np.float32), np.ones(7), np.zeros(1, np.int64))
    for held in (2, 1):  # the batch's layouts: a tick's column of robot-major buffers of 2 or more rows, or of 1
        rows = np.zeros((2, held, 2))[:, 0, :].T  # a tick's draws: (sensors, robots), a view of the noise buffer
        k["read_many"](one, one, one, rows, np.zeros(1, np.int64), np.zeros((2, 2)), np.zeros(4, dtype=np.float32),
                       np.ones(7), np.zeros((2, 1)))
        k["read_enki_many"](one, one, one, rows, np.zeros(1, np.int64), np.zeros((2, 2)), np.zeros((4, 4)),
                            np.array([0.0, 0.5]), np.ones(12), np.zeros((2, 1)))
        block = np.zeros((2, held, 2))
        for stamps in (block[:, 0, 0], one.copy()):
            k["drive"](one, one, 0.1, 0.2, np.zeros((1, 2, 2)), 0, np.zeros((2, 3)), 0.0, stamps, one.copy(),
                       0.1, np.zeros((3, 2)), np.zeros((2, 2)), 0, block[:, 0, :], 0.0, 0.01, np.zeros((4, 2)),
                       np.zeros((2, 2), dtype=bool))
    pts = np.zeros((2, 2))  # a centre-line's points and directions: columns of (segments, 2) arrays
    line = (pts[:, 0], pts[:, 1], pts[:, 0], pts[:, 1], one, np.zeros(3), 0.0)
    k["project"](one, one, one, True, *line, np.empty(2), np.empty(2), np.empty(2))
    f2, b2 = np.zeros((1, 2)), np.zeros((1, 2), dtype=bool)
    k["judge"](f2, f2, f2, 0.1, one, one, 4.0, 0.1, one.copy(), np.zeros(2, dtype=bool), one.copy(), one.copy(),
               np.zeros((2, 2)), np.zeros((2, 2), dtype=bool), np.zeros(2, dtype=bool), f2.copy(),
               np.zeros((1, 2), dtype=np.int64), f2.copy(), b2, np.zeros(2, dtype=bool))
    k["project_grid"](one, one, one, True, *line, np.empty(2), np.empty(2), np.empty(2), 0.0, 0.0, 1.0, 1, 1,
                      np.zeros(2, np.int64), np.zeros(0, np.int64), 0.1)
    if k["normals"] is not None:  # the noise streams, where sim/_jit/streams.py has them
        st = streams.states([0, 1])
        k["normals"](st, np.empty((2, 2, 2)))
        k["uniforms"](st, np.empty((2, 2, 2)), 2.0, -1.0)
        k["skip"](st, 2, 3)


@contextlib.contextmanager
def pure():
    """Within the block, simulators and batch controllers are made with the Python and numpy code
    (tests compare)."""
    global _enabled
    before, _enabled = _enabled, False
    try:
        with jit.pure():
            yield
    finally:
        _enabled = before


def _arcs(x, y, yaw, left, right, before_left, before_right, delay, u, wheel_noise, wheel_base, sub_dt):
    """sim.physics.kinematics.arcs, whose loop is arcs_from: compiled, it calls arcs_from's compiled form."""
    return _arcs_from_jit(x, y, yaw, math.sin(yaw), math.cos(yaw), left, right, before_left, before_right, delay, u,
                          wheel_noise, wheel_base, sub_dt)[:3]


def _drive_many(v, w, wheel_base, limit, queue, slot, odo, jitter, stamps, stamp, period, pose, acting, delay, draws,
                wheel_noise, sub_dt, trig, known):
    """sim.physics.kinematics.drive_batch, robot by robot, with the single run's scalar rules (wheel_speeds,
    arc_from, arcs_from), which add up the same numbers as the array forms. Each robot's sine and cosine of
    its odometry heading (trig[0:2]) and true heading (trig[2:4]) carry over to its next tick,
    where that heading starts: the same values, computed once instead of twice. It returns False,
    touching nothing, unless every array has a row or column per robot (its indices go unchecked)."""
    n = pose.shape[1]
    if not (v.shape[0] == n and w.shape[0] == n and stamps.shape[0] == n and stamp.shape[0] == n
            and odo.shape[0] == n and odo.shape[1] == 3 and queue.shape[1] == 2 and queue.shape[2] == n
            and acting.shape[0] == 2 and acting.shape[1] == n and draws.shape[0] == n and trig.shape[0] == 4
            and trig.shape[1] == n and known.shape[0] == 2 and known.shape[1] == n and pose.shape[0] == 3):
        return False
    read = (slot + 1) % queue.shape[0]
    for j in prange(v.shape[0]):
        queue[slot, 0, j], queue[slot, 1, j] = _wheel_speeds_jit(v[j], w[j], wheel_base, limit)
        left, right = queue[read, 0, j], queue[read, 1, j]
        dt = period
        if jitter > 0:
            new = jitter * stamps[j]
            dt = period + new - stamp[j]
            stamp[j] = new
        odo[j, 0], odo[j, 1], odo[j, 2], trig[0, j], trig[1, j], known[0, j] = _arc_from_jit(
            odo[j, 0], odo[j, 1], odo[j, 2], trig[0, j], trig[1, j], known[0, j], left, right, wheel_base, dt)
        yaw = pose[2, j]
        if known[1, j]:
            s0, c0 = trig[2, j], trig[3, j]
        else:
            s0, c0 = math.sin(yaw), math.cos(yaw)
        pose[0, j], pose[1, j], pose[2, j], trig[2, j], trig[3, j] = _arcs_from_jit(
            pose[0, j], pose[1, j], yaw, s0, c0, left, right, acting[0, j], acting[1, j], delay, draws[j],
            wheel_noise, wheel_base, sub_dt)
        known[1, j] = True
        acting[0, j], acting[1, j] = left, right
    return True


def _reading(x, y, c, s, bx, by, g, image, consts):
    """sim.body.floor.GroundSensors.read of one sensor at (bx, by) on a robot at (x, y) heading (c, s) =
    (cos, sin) yaw, for the raster footprints (not Enki's grid): ``consts`` is (x0, y0, 1 /
    resolution, floor value, noise, rows, cols, interpolated); ``g`` the sensor's N(0, 1) draw."""
    x0, y0, inv_res, floor, noise, rows, cols = consts[0], consts[1], consts[2], consts[3], consts[4], \
        consts[5], consts[6]
    wx = x + c * bx - s * by
    wy = y + s * bx + c * by
    fj = (wx - x0) * inv_res
    fi = (wy - y0) * inv_res
    if consts[7] != 0.0:  # a smooth footprint, between pixel centres: sim.body.floor.bilinear, in its order
        u, w = fi - 0.5, fj - 0.5
        i0, j0 = math.floor(u), math.floor(w)
        a, b = u - i0, w - j0
        i0, j0, nr, nc = int(i0), int(j0), int(rows), int(cols)
        p00 = float(image[i0 * nc + j0]) if 0 <= i0 < nr and 0 <= j0 < nc else floor
        p01 = float(image[i0 * nc + j0 + 1]) if 0 <= i0 < nr and 0 <= j0 + 1 < nc else floor
        p10 = float(image[(i0 + 1) * nc + j0]) if 0 <= i0 + 1 < nr and 0 <= j0 < nc else floor
        p11 = float(image[(i0 + 1) * nc + j0 + 1]) if 0 <= i0 + 1 < nr and 0 <= j0 + 1 < nc else floor
        v = (1.0 - a) * ((1.0 - b) * p00 + b * p01) + a * ((1.0 - b) * p10 + b * p11)
    elif 0.0 <= fi < rows and 0.0 <= fj < cols:
        v = float(image[int(fi) * int(cols) + int(fj)])
    else:
        v = floor
    return _reported_jit(v, noise, g)


_TOP = float(READING_HIGH)  # the clip's float, as the kernels return it


def _reported(v, noise, g):
    """A footprint's value as the robot reports it: plus its noise (``noise`` times the N(0, 1)
    draw ``g``), rounded half up, clipped to 0..1023."""
    if noise:
        v += noise * g
    r = math.floor(v + 0.5)
    return 0.0 if r < READING_LOW else _TOP if r > READING_HIGH else r


def _read(x, y, yaw, gauss, offsets, image, consts, out):
    """One robot's readings (GroundSensors.read_row): sensor i's into ``out[i]``."""
    c, s = math.cos(yaw), math.sin(yaw)
    for i in range(offsets.shape[0]):
        out[i] = int(_reading_jit(x, y, c, s, offsets[i, 0], offsets[i, 1], gauss[i], image, consts))


def _read_many(x, y, yaw, gauss, order, offsets, image, consts, out):
    """GroundSensors.read_batch, robot by robot: ``out[j, k]`` gets robot j's reading of the robot's
    sensor ``order[k]`` (the machine's order), whose draw is ``gauss[order[k], j]``."""
    for j in prange(x.shape[0]):
        c, s = math.cos(yaw[j]), math.sin(yaw[j])
        for k in range(order.shape[0]):
            i = order[k]
            out[j, k] = _reading_jit(x[j], y[j], c, s, offsets[i, 0], offsets[i, 1], gauss[i, j], image, consts)


def _read_enki_many(x, y, yaw, gauss, order, offsets, stack, bounds, consts, out):
    """GroundSensors.read_batch for Enki's grid footprint (sim/physics/enki_sensor.py), robot by robot with
    numpy's rules written out: the grid phase by searchsorted, the grey level through the sensor's
    response, then the noise, the rounding and the clipping. ``consts`` is (x0, y0, 1 / resolution,
    the floor's grey, noise, rows, cols, phases, gain, offset, slope, middle)."""
    x0, y0, inv_res, floor_grey, noise, rows, cols = consts[0], consts[1], consts[2], consts[3], consts[4], \
        consts[5], consts[6]
    phases, gain, offset, slope, middle = int(consts[7]), consts[8], consts[9], consts[10], consts[11]
    for j in prange(x.shape[0]):
        c, s = math.cos(yaw[j]), math.sin(yaw[j])
        for k in range(order.shape[0]):
            i = order[k]
            bx, by = offsets[i, 0], offsets[i, 1]
            fj = (x[j] + c * bx - s * by - x0) * inv_res
            fi = (y[j] + s * bx + c * by - y0) * inv_res
            if 0.0 <= fi < rows and 0.0 <= fj < cols:
                ii, jj = int(fi), int(fj)
                py, px = -1, -1
                for q in range(bounds.shape[0]):  # np.searchsorted(bounds, ..., side="right") - 1
                    if bounds[q] <= fi - ii:
                        py = q
                    if bounds[q] <= fj - jj:
                        px = q
                g = stack[py * phases + px, ii * int(cols) + jj]
            else:
                g = floor_grey
            out[j, k] = _reported_jit(gain / (1.0 + math.exp(-slope * (g - middle))) + offset, noise, gauss[i, j])


_compiled = jit.compiled
_arcs_from_jit = _compiled(arcs_from)
_physics_one_jit = physics_one = _compiled(_arcs)
_wheel_speeds_jit = _compiled(wheel_speeds)
_arc_from_jit = _compiled(arc_from)
_reported_jit = _compiled(_reported)
_reading_jit = _compiled(_reading)
read_one = _compiled(_read)
# the batch kernels: each robot's (or point's) work is its own, so the threaded form gives the same numbers
_BATCH = {"drive": _drive_many, "read_many": _read_many, "read_enki_many": _read_enki_many, "project": _project,
          "judge": _judge, "project_grid": _project_grid}
_SERIAL = {name: _compiled(fn) for name, fn in _BATCH.items()}
_THREADED = {name: jit.threaded(fn) for name, fn in _BATCH.items()}
for _name in ("normals", "uniforms", "skip"):
    _SERIAL[_name], _THREADED[_name] = getattr(streams, _name), getattr(streams, "threaded_" + _name)


def kernel(name: str, n: int):
    """The compiled batch kernel ``name`` for ``n`` robots or points: threaded when threads_for(n)."""
    if n < jit.THREADS_MIN:  # most calls (every small batch's, every tick): no more to ask
        return _SERIAL[name]
    return _THREADED[name] if threads_for(n) else _SERIAL[name]


def read_many(x, y, yaw, gauss, order, offsets, image, consts, out):
    """GroundSensors.read_into's compiled read, for raster footprints (_read_many)."""
    kernel("read_many", x.shape[0])(x, y, yaw, gauss, order, offsets, image, consts, out)


def read_enki_many(x, y, yaw, gauss, order, offsets, stack, bounds, consts, out):
    """GroundSensors.read_into's compiled read, for Enki's grid footprint (_read_enki_many)."""
    kernel("read_enki_many", x.shape[0])(x, y, yaw, gauss, order, offsets, stack, bounds, consts, out)


def judge(s, *args):
    """LapJudge.feed's compiled arithmetic (_judge), for (ticks, robots) projections."""
    kernel("judge", s.shape[1])(s, *args)


def drive_many(v, w, wheel_base, limit, queue, slot, odo, jitter, stamps, stamp, period, pose, acting, delay, draws,
               wheel_noise, sub_dt, trig=None, known=None) -> None:
    """The compiled sim.physics.kinematics.drive_batch, with its signature; arrays of another robot count
    than the poses' are refused (ValueError) before anything moves."""
    if trig is None:  # nothing carried over: every heading's sine and cosine computed this tick
        n = pose.shape[1]
        trig, known = np.zeros((4, n)), np.zeros((2, n), dtype=bool)
    fn = kernel("drive", pose.shape[1])
    if not fn(v, w, float(wheel_base), float(limit), queue, int(slot), odo, float(jitter), stamps, stamp, float(period),
              pose, acting, int(delay), draws, float(wheel_noise), float(sub_dt), trig, known):
        raise UsageError("drive_many: every array needs one entry per robot")


def project(line, x, y, yaw, weight: float):
    """The compiled Centreline.project on flat float arrays: (s, lateral, distance). The heading
    is None where the caller gives none."""
    n = x.shape[0]
    s_out, lat_out, d_out = np.empty(n), np.empty(n), np.empty(n)
    heading = yaw is not None
    args = (x, y, yaw if heading else x, heading,  # x: unread there
            line.points[:, 0], line.points[:, 1], line.dirs[:, 0], line.dirs[:, 1],
            line.seg_len, line.s, float(weight), s_out, lat_out, d_out)
    grid = line.search_grid()
    if grid is None:
        kernel("project", n)(*args)
    else:
        kernel("project_grid", n)(*args, *grid)
    return s_out, lat_out, d_out


__all__ = ["available", "enabled", "threads_for", "pure", "kernel", "read_many", "read_enki_many", "judge",
           "drive_many", "project"]
