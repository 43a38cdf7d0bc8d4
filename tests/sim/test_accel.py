"""The compiled physics kernels (sim/_jit/accel.py, numba) give the fallback's numbers to the last bit.

Without numba these tests skip; the rest of the suite then runs the fallback alone, which is
what a user without the ``fast`` extra gets.
"""
from __future__ import annotations

import contextlib
import math

import numpy as np
import pytest

import thymio_fsm
from sim._jit import accel
from sim.engine.batch import simulate_batch
from sim.physics.kinematics import physics_steps
from sim.world.robot import load_robot
from sim.engine.run import SimConfig, simulate
from sim.world.track import load_track
from tests.support import MACHINES

pytestmark = pytest.mark.skipif(not accel.available(), reason="numba is not installed (the 'fast' extra)")

TRACK = load_track("square")


def cases(rng, n):
    """Random ticks of physics, with the straight steps (equal wheels, no noise) that take the
    other branch, one and ten steps a tick, and a one-step actuation delay."""
    for k in range(n):
        steps = (1, 10)[k % 2]
        delay = (k // 2) % 2
        left = rng.uniform(-0.2, 0.2)
        right = left if k % 5 == 0 else rng.uniform(-0.2, 0.2)
        noise = 0.0 if k % 5 == 0 else 0.05
        u = rng.uniform(-1.0, 1.0, 2 * steps)
        yield (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-10, 10), left, right, u, noise,
               (rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)), delay, steps)


def test_one_robot_kernel_is_the_python_loop_bit_for_bit():
    rng = np.random.default_rng(0)
    n = 0
    for x, y, yaw, left, right, u, noise, before, delay, steps in cases(rng, 2000):
        want = physics_steps(x, y, yaw, left, right, u.tolist(), noise, 0.095, 0.1 / steps, before, delay)
        got = accel.physics_one(x, y, yaw, left, right, before[0], before[1], delay, u, noise, 0.095, 0.1 / steps)
        assert got == want, (x, y, yaw, left, right, delay, steps)
        n += 1
    assert n == 2000


@pytest.mark.parametrize("steps,delay,lag,jitter", [(1, 0, 0, 0.011), (10, 0, 0, 0.0), (10, 1, 2, 0.0)])
def test_the_compiled_motion_is_the_numpy_one_bit_for_bit(steps, delay, lag, jitter):
    """Many ticks of sim.physics.kinematics.drive_batch against its compiled form, which carries each
    heading's sine and cosine over to the next tick: commands that turn, drive straight (with and
    without wheel slip) and stop, a motor lag, an actuation delay and odometry stamps."""
    from sim.physics.kinematics import drive_batch
    rng = np.random.default_rng(steps + delay + lag)
    n = 3000
    start = np.stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-10, 10, n)])
    start[2, ::11] = 0.0  # headings of exactly zero, whose sign a straight step must not flip
    forms = []
    for fn in (drive_batch, accel.drive_many):
        odo, pose = start.T.copy(), start.copy()
        queue, acting, stamp = np.zeros((lag + 1, 2, n)), np.zeros((2, n)), np.zeros(n)
        trig, known = np.zeros((4, n)), np.zeros((2, n), dtype=bool)
        out = []
        cmd = np.random.default_rng(5)
        for k in range(40):
            v, w = cmd.uniform(-0.1, 0.15, n), cmd.uniform(-2, 2, n)
            w[::3] = 0.0  # straight commands
            if k % 2 == 0:  # turns too slight for an arc, between real ones: straight steps that move the heading
                w[1::17] = 1e-10
            v[::13] = w[::13] = 0.0  # standing still
            u = cmd.uniform(-1, 1, (n, 2 * steps))
            u[::7] = 0.0  # no slip either: exactly straight
            stamps = cmd.standard_normal(n)
            fn(v, w, 0.095, 0.2, queue, k % (lag + 1), odo, jitter, stamps, stamp, 0.1, pose, acting, delay, u, 0.05,
               0.1 / steps, trig, known)
            out.append((odo.copy(), pose.copy()))
        forms.append(out)
    for (o1, p1), (o2, p2) in zip(*forms):
        assert np.array_equal(o1, o2) and np.array_equal(p1, p2)
        assert np.array_equal(np.signbit(o1), np.signbit(o2)) and np.array_equal(np.signbit(p1), np.signbit(p2))


@pytest.mark.parametrize("robot", ["thymio2", "thymio2_point", "thymio2_enki"])
def test_a_run_is_the_same_with_and_without_the_kernels(robot):
    rb = load_robot(robot)
    ctrl = thymio_fsm.load(MACHINES / "square_track.yaml", backend="compiled")
    start = (0.5, -0.5, math.radians(200))
    with accel.pure():
        slow = simulate(ctrl, TRACK, rb, seed=11, start=start, laps=2, max_time=120)
    assert accel.enabled()
    fast = simulate(ctrl, TRACK, rb, seed=11, start=start, laps=2, max_time=120)
    for name in ("x", "y", "yaw", "odom", "readings", "v", "w"):
        assert np.array_equal(getattr(slow.trace, name), getattr(fast.trace, name)), name
    assert slow.trace.state == fast.trace.state
    assert len(slow.trace) > 500


def test_a_batch_is_the_same_with_and_without_the_kernels():
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    rb = load_robot("thymio2")
    starts = [TRACK.start, (0.0, 0.0, 1.0), (0.5, -0.5, math.radians(200)), (0.0, -0.5, -math.pi / 2)]
    kw = dict(seeds=[1, 2, 3, 4], starts=starts, laps=2, max_time=200, config=SimConfig(noise=2.0))
    with accel.pure():
        slow = simulate_batch(spec, TRACK, rb, **kw)
    fast = simulate_batch(spec, TRACK, rb, kernel=True, **kw)  # the controller's kernel too
    assert slow.good == fast.good and np.array_equal(slow.sim_time, fast.sim_time)
    assert slow.overshoot_true == fast.overshoot_true and slow.exit_error == fast.exit_error
    assert sum(len(o) for o in fast.overshoot_true) >= 4, "the robots turned at corners"


def _same_projection(line, x, y, yaw):
    """The compiled projection gives numpy's (s, lateral, distance) bit for bit, with and without headings."""
    for heading in (yaw, None):
        with accel.pure():
            want = line.project(x, y, heading)
        got = line.project(x, y, heading)
        for w, g in zip(want, got):
            assert np.array_equal(w, g)


@pytest.mark.parametrize("track", ["square", "oval", "figure8"])
def test_the_compiled_projection_is_the_numpy_one_bit_for_bit(track):
    """Every track kind's centre-line, points on and far off it, with and without headings; and
    the projection's vertices, where two stretches score the same and the first must win."""
    from sim.judge.metrics import LapJudge
    line = LapJudge(load_track(track), 1, 0.1).line
    rng = np.random.default_rng(len(track))
    x, y = rng.uniform(-1.5, 1.5, 20_000), rng.uniform(-1.5, 1.5, 20_000)
    x[:len(line.points)], y[:len(line.points)] = line.points[:, 0], line.points[:, 1]
    yaw = rng.uniform(-10, 10, 20_000)
    _same_projection(line, x, y, yaw)


@pytest.mark.parametrize("track", ["oval", "figure8"])
def test_the_grid_projection_is_the_full_scan_bit_for_bit_near_the_line(track):
    """Where robots are (within a few cm of a sampled path, headings along it or against it, and
    the figure-8's crossing), on the grid's cell edges, and just inside and outside its reach: the
    look-up gives the numbers of scoring every stretch."""
    from sim.judge.metrics import LapJudge
    line = LapJudge(load_track(track), 1, 0.1).line
    grid = line.search_grid()
    assert grid is not None
    rng = np.random.default_rng(7)
    s = rng.uniform(0, line.length, 30_000)
    cx, cy, heading = line.at(s)
    off = np.concatenate([rng.normal(0, 0.03, 20_000), rng.choice([-1, 1], 10_000) * (grid.reach + rng.normal(0, 1e-6, 10_000))])
    x, y = cx - np.sin(heading) * off, cy + np.cos(heading) * off
    h = 1 / grid.inv_h  # points on cell edges
    x[:3000] = grid.x0 + np.round((x[:3000] - grid.x0) / h) * h
    y[3000:6000] = grid.y0 + np.round((y[3000:6000] - grid.y0) / h) * h
    x[6000:7000], y[6000:7000] = rng.normal(0, 0.01, 1000), rng.normal(0, 0.01, 1000)  # the figure-8 crosses at 0
    yaw = heading + rng.choice([0.0, math.pi], 30_000) + rng.normal(0, 0.3, 30_000)
    _same_projection(line, x, y, yaw)


@pytest.mark.parametrize("track", ["oval", "figure8"])
def test_every_stretch_within_reach_of_a_point_is_in_its_cell(track):
    """The grid's promise, which makes its look-up exact, checked point by point by brute force."""
    line = load_track(track).centreline
    grid = line.search_grid()
    rng = np.random.default_rng(3)
    span_x = grid.nx / grid.inv_h
    span_y = grid.ny / grid.inv_h
    x = grid.x0 + rng.uniform(0, span_x, 3000)
    y = grid.y0 + rng.uniform(0, span_y, 3000)
    p, d, L = line.points, line.dirs, line.seg_len
    listed = 0
    for xi, yi in zip(x, y):
        rx, ry = xi - p[:, 0], yi - p[:, 1]
        along = np.clip(rx * d[:, 0] + ry * d[:, 1], 0.0, L)
        dist = np.hypot(rx - along * d[:, 0], ry - along * d[:, 1])
        cell = int((yi - grid.y0) * grid.inv_h) * grid.nx + int((xi - grid.x0) * grid.inv_h)
        members = set(grid.members[grid.start[cell]:grid.start[cell + 1]].tolist())
        near = set(np.flatnonzero(dist <= grid.reach).tolist())
        assert near <= members, (xi, yi, sorted(near - members)[:5])
        listed += len(near)
    assert listed > 10_000, "many points had stretches within reach"


@pytest.mark.parametrize("robot", ["thymio2", "thymio2_point"])
@pytest.mark.parametrize("track", ["square", "mat"])
def test_the_compiled_sensor_read_is_the_python_one(robot, track):
    """Poses on the floor, on its edges and off it, with noise that pushes readings past 0 and 1023."""
    from sim.body.floor import GroundSensors
    gs = GroundSensors(load_track(track), load_robot(robot), 40.0)
    assert gs.compiled
    rng = np.random.default_rng(5)
    x0, y0 = gs._x0, gs._y0
    w, h = gs._cols / gs._inv_res, gs._rows / gs._inv_res
    for k in range(20_000):
        x, y = rng.uniform(x0 - 0.1, x0 + w + 0.1), rng.uniform(y0 - 0.1, y0 + h + 0.1)
        yaw = rng.uniform(-10, 10)
        g = rng.standard_normal(len(gs.offsets)) * (3.0 if k % 3 == 0 else 1.0)
        assert gs.read_row(x, y, yaw, g) == gs.read(x, y, yaw, g.tolist()), (x, y, yaw)


def test_a_numba_that_cannot_compile_falls_back_with_a_warning(monkeypatch):
    """numba imports but its compiler fails (a numba or llvmlite that does not match this numpy):
    the kernels are off, a warning says why and what runs instead, and nothing raises."""
    def broken(*args):
        raise RuntimeError("LLVM ERROR: no target")
    monkeypatch.setattr(accel, "physics_one", broken)
    monkeypatch.setattr(accel, "_checked", False)
    monkeypatch.setattr(accel, "_enabled", True)
    with pytest.warns(RuntimeWarning, match="could not compile.*RuntimeError: LLVM ERROR.*same numbers"):
        assert accel.enabled() is False
    run = simulate(thymio_fsm.load(MACHINES / "square_track.yaml"), TRACK, load_robot("thymio2"), seed=1, laps=1,
                   max_time=30)
    assert len(run.trace) == 301


@pytest.mark.skipif(not accel.available(), reason="numba is not installed (the fast extra)")
def test_the_compiled_drive_refuses_arrays_of_other_robot_counts():
    """The kernel does not check its indices: a command array of another batch size (a robot
    dropped from the poses but not from the commands) is refused before it runs, not written past."""
    n = 3
    args = dict(queue=np.zeros((1, 2, n)), slot=0, odo=np.zeros((n, 3)), jitter=0.0, stamps=np.zeros(n),
                stamp=np.zeros(n), period=0.1, pose=np.zeros((3, n)), acting=np.zeros((2, n)), delay=0,
                draws=np.zeros((n, 20)), wheel_noise=0.0, sub_dt=0.01)
    accel.drive_many(np.full(n, 0.1), np.zeros(n), 0.095, 0.2, **args)
    assert np.allclose(args["odo"][:, 0], 0.01) and np.allclose(args["pose"][0], 0.01)
    with pytest.raises(ValueError, match="one entry per robot"):
        accel.drive_many(np.full(n + 1, 0.1), np.zeros(n + 1), 0.095, 0.2, **args)


@pytest.mark.skipif(not accel.available(), reason="numba is not installed (the fast extra)")
@pytest.mark.parametrize("track", ["square", "oval", "figure8"])
def test_the_compiled_lap_judge_is_the_numpy_one_bit_for_bit(track):
    """Robots driving laps along the centre-line (each at its own speed and lateral wander), with
    jumps, stretches off the track and a robot driving backwards, fed in chunks of the batch's
    sizes: the same laps, lap times, worst offsets per stretch and the judge's state."""
    from sim.judge.metrics import LapJudge
    assert accel.enabled(), "the compiled kernels are on"
    tr = load_track(track)
    line = tr.centreline
    rng = np.random.default_rng(len(track) + 40)
    n, ticks = 12, 3000
    speed = rng.uniform(0.02, 0.12, n) * np.where(np.arange(n) == 5, -1, 1) * 0.1  # m a tick; robot 5 backwards
    s = np.cumsum(np.broadcast_to(speed, (ticks, n)), axis=0) + rng.uniform(0, line.length, n)
    cx, cy, heading = line.at(s)
    off = 0.02 * np.sin(np.arange(ticks)[:, None] / rng.uniform(20, 90, n)) + rng.normal(0, 0.004, (ticks, n))
    off[700:760, 3] = 0.5  # robot 3 leaves the track for 6 s
    x, y = cx - np.sin(heading) * off, cy + np.cos(heading) * off
    x[1500:, 7] += 0.3  # robot 7 jumps
    yaw = heading + np.where(speed < 0, math.pi, 0.0)
    judges = []
    chunk = 25 if track == "oval" else 100  # as the batch feeds many robots, and as the single run does
    for pure in (True, False):
        j = LapJudge(tr, n, 0.1)
        with (accel.pure() if pure else contextlib.nullcontext()):
            for a in range(0, ticks, chunk):
                j.feed(x[a:a + chunk], y[a:a + chunk], yaw[a:a + chunk])
        judges.append(j)
    want, got = judges
    assert sum(len(laps) for laps in got.laps) >= 2 * n, "every robot drove laps"
    assert got.laps == want.laps
    for name in ("s_prev", "on_prev", "P", "R", "start", "worst", "seen", "off"):
        assert np.array_equal(getattr(got, name), getattr(want, name)), name


@pytest.mark.skipif(not accel.available(), reason="numba is not installed (the fast extra)")
@pytest.mark.parametrize("robot", ["thymio2", "thymio2_point", "thymio2_enki"])
@pytest.mark.parametrize("track", ["square", "mat"])
def test_the_compiled_batch_read_is_the_numpy_one(robot, track):
    """Robots on the floor, on its edges and off it, noise past 0 and 1023, the sensors in the
    machine's order (here the robot's reversed), the draws a strided view as the batch passes them."""
    from sim.body.floor import GroundSensors
    tr, rb = load_track(track), load_robot(robot)
    fast = GroundSensors(tr, rb, 40.0)
    with accel.pure():
        slow = GroundSensors(tr, rb, 40.0)
    assert (fast._enki_compiled if rb.footprint == "enki" else fast.compiled) and not slow.compiled
    assert not slow._enki_compiled
    rng = np.random.default_rng(9)
    n = 5000
    w, h = fast._cols / fast._inv_res, fast._rows / fast._inv_res
    x = rng.uniform(fast._x0 - 0.1, fast._x0 + w + 0.1, n)
    y = rng.uniform(fast._y0 - 0.1, fast._y0 + h + 0.1, n)
    yaw = rng.uniform(-4, 4, n)
    block = rng.standard_normal((n, 3, len(rb.sensors)))
    gauss = block[:, 1, :].T
    order = np.arange(len(rb.sensors))[::-1].copy()
    got, want = np.zeros((n, len(order))), np.zeros((n, len(order)))
    fast.read_into(x, y, yaw, gauss, order, got)
    slow.read_into(x, y, yaw, gauss, order, want)
    assert np.array_equal(got, want)
    if rb.sensor_noise:  # the noise pushed readings past both ends, where they are clipped
        assert (got == 0).any() and (got == 1023).any() and len(np.unique(got)) > 50
    else:  # no reading noise (CoppeliaSim's point sensors): the floor's own colours, and off it
        assert len(np.unique(got)) >= 3
