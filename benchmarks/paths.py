"""Where the time of a tick goes, part by part, and what bounds each part (benchmarks/bench.py).

Each part is timed alone, on the inputs it meets in a run, by the same calls the simulators make,
so the parts add up to a little less than a whole tick (the rest is the loop itself). The floors
are measured experiments: the cheapest form of a part's work on this machine, beside the part.
"""
from __future__ import annotations

import math
import os
import timeit

import numpy as np

import thymio_fsm
from sim._jit import accel
from sim.body.floor import GroundSensors
from sim.physics.kinematics import arc, drive_batch, physics_steps, wheel_speeds
from sim.judge.metrics import CHUNK, LapJudge
from sim.body.noise import BLOCK, BatchNoise, TickNoise
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import load_track
from thymio_fsm import Observation

MACHINE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "machines", "square_track.yaml")


def _per_call(fn, number: int) -> float:
    """Seconds per call, the best of three repetitions (the least disturbed by other work)."""
    return min(timeit.repeat(fn, number=number, repeat=3)) / number


def single_parts(machine: str) -> dict:
    """µs per tick of each part of sim/engine/run.py's loop for one Thymio (thymio2, 10 Hz, 10 physics steps)."""
    track, robot = load_track("square"), load_robot("thymio2")
    ctrl = thymio_fsm.load(machine, backend="compiled")
    run = simulate(ctrl, track, robot, seed=7, laps=10_000, max_time=600.0)
    tr = run.trace
    gs = GroundSensors(track, robot, 1.0)
    rng = np.random.default_rng(0)
    u = rng.uniform(-1, 1, 20)
    ul = u.tolist()
    pose, cmd = (float(tr.x[100]), float(tr.y[100]), float(tr.yaw[100])), (float(tr.v[100]), float(tr.w[100]))
    left, right = wheel_speeds(*cmd, robot.wheel_base, robot.max_wheel_speed)
    obs = [Observation(float(t), tuple(int(v) for v in r), tuple(map(float, o)))
           for t, r, o in zip(tr.t[:2000], tr.readings[:2000], tr.odom[:2000])]

    def controller():  # the run's own first 2,000 observations, in order
        ctrl.reset()
        for o in obs:
            ctrl.step(o)

    noise = TickNoise(np.random.default_rng(1), 2, 10, False)
    parts = {
        "random draws (one row of the block)": _per_call(noise.tick, 100_000),
        "ground sensors read, Python": _per_call(lambda: gs.read(*pose, (0.3, -0.2)), 100_000),
        "observation built": _per_call(lambda: Observation(1.0, (300, 300), pose), 100_000),
        "controller step (backend=compiled)": _per_call(controller, 10) / len(obs),
        "wheel speeds and odometry arc": _per_call(lambda: (wheel_speeds(*cmd, 0.095, 0.2),
                                                           arc(*pose, left, right, 0.095, 0.1)), 100_000),
        "physics, 10 steps, Python": _per_call(lambda: physics_steps(*pose, left, right, ul, 0.05, 0.095, 0.01),
                                               50_000),
    }
    if accel.available():
        parts["physics, 10 steps, numba kernel"] = _per_call(
            lambda: accel.physics_one(*pose, left, right, 0.0, 0.0, 0, u, 0.05, 0.095, 0.01), 100_000)
        g = np.array([0.3, -0.2])
        parts["ground sensors read, numba kernel"] = _per_call(lambda: gs.read_row(*pose, g), 100_000)
    judge = LapJudge(track, 1, 0.1)
    X, Y, YAW = tr.x[:CHUNK].tolist(), tr.y[:CHUNK].tolist(), tr.yaw[:CHUNK].tolist()
    parts["lap judge (a chunk of 100 ticks, per tick)"] = _per_call(lambda: judge.feed(X, Y, YAW), 300) / CHUNK
    if accel.available():
        with accel.pure():
            parts["lap judge, numpy (no kernels)"] = _per_call(lambda: judge.feed(X, Y, YAW), 300) / CHUNK
    return {"parts": parts, "kernels": accel.enabled()}


def batch_parts(machine: str, n: int = 10_000) -> dict:
    """ms per tick of each part of sim/engine/batch.py's loop for n robots, and floors beside them."""
    track, robot = load_track("square"), load_robot("thymio2")
    spec = thymio_fsm.load_spec(machine)
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-0.6, 0.6, n), rng.uniform(-0.6, 0.6, n)
    yaw = rng.uniform(-math.pi, math.pi, n)
    gs = GroundSensors(track, robot, 1.0)
    noise = BatchNoise(range(n), 2, 10)
    noise.refill(0)
    ctrl = thymio_fsm.load_batch(machine, n, kernel=False)
    fast = thymio_fsm.load_batch(machine, n, kernel=True)
    ground = np.stack(gs.read_batch(x, y, yaw, noise.g[:, 0, :].T), axis=1)
    u_row = noise.u[:, 0, :]  # a tick's wheel slips, as the batch passes them
    pose = np.stack([x, y, yaw], axis=1)
    clock = iter(range(10**9))
    rows = noise.rows
    k0 = iter(range(rows, 10**9, rows))
    v, w = rng.uniform(0.0, 0.15, n), rng.uniform(-0.5, 0.5, n)

    def refill():
        k = next(k0)
        noise.refill(k)

    def motion(fn):  # one tick of drive_batch on sim/engine/batch.py's arrays, the robots moving on each call
        queue, odo, true, acting = np.zeros((1, 2, n)), pose.copy(), np.stack([x, y, yaw]), np.zeros((2, n))
        stamps, stamp = np.zeros(n), np.zeros(n)
        return lambda: fn(v, w, 0.095, 0.2, queue, 0, odo, 0.0, stamps, stamp, 0.1, true, acting, 0,
                          u_row, 0.05, 0.01)
    parts = {
        # a block's refills (BLOCK // rows calls, one of which opens the block), per tick
        f"random draws (refills of {rows} tick{'s' if rows > 1 else ''}, per tick)": _per_call(refill, BLOCK // rows)
        / rows,
        "ground sensors read (one gather per sensor)": _per_call(lambda: gs.read_batch(x, y, yaw, noise.g[:, 0, :].T), 50),
        "controller step (numpy backend, array code)": _per_call(lambda: ctrl.step(next(clock) * 0.1, ground, pose), 50),
        "motion: wheel speeds, odometry arc, 10 physics steps, numpy": _per_call(motion(drive_batch), 20),
    }
    if fast.kernel:
        parts["controller step (numpy backend, numba loop)"] = _per_call(
            lambda: fast.step(next(clock) * 0.1, ground, pose), 50)
    if accel.available():
        parts["motion, numba kernel"] = _per_call(motion(accel.drive_many), 50)
        order, reading = np.arange(2), np.zeros((n, 2))
        parts["ground sensors read, numba kernel (into the reading)"] = _per_call(
            lambda: gs.read_into(x, y, yaw, noise.g[:, 0, :].T, order, reading), 50)
    judge = LapJudge(track, n, 0.1)
    feed = 25  # as sim/engine/batch.py feeds 10,000 robots
    xs, ys, yws = (np.broadcast_to(a, (feed, n)).copy() for a in (x, y, yaw))
    parts["lap judge (per tick)"] = _per_call(lambda: judge.feed(xs, ys, yws), 5) / feed
    if accel.available():
        with accel.pure():
            parts["lap judge, numpy (no kernels)"] = _per_call(lambda: judge.feed(xs, ys, yws), 5) / feed
    # floors: the cheapest form of each part's work
    a = rng.uniform(-math.pi, math.pi, 10 * n)  # headings, the angles the kernel takes sines of
    out = np.empty_like(a)
    sincos = _per_call(lambda: (np.sin(a, out=out), np.cos(a, out=out)), 20)
    floors = {"one sine and one cosine per physics step (numpy, in place)": sincos}
    if accel.available():
        floors["the same in the numba kernel's loop"] = _sincos_numba(a)
    one = np.random.default_rng(3)
    buf = np.empty((16, 20))
    floors[f"one robot's uniform draws for 16 ticks (one Generator call), x {n:,} robots, per tick"] = \
        _per_call(lambda: one.random(out=buf), 20_000) * n / 16
    if noise.compiled:  # the same count of draws, compiled (sim/_jit/streams.py), on one thread
        from sim._jit import streams
        st, ug = streams.states(range(n)), np.empty((n, 1, 20))
        floors[f"every robot's uniform draws for a tick, compiled, one thread, x {n:,} robots"] = \
            _per_call(lambda: streams.uniforms(st, ug, 2.0, -1.0), 50)
    b = rng.uniform(size=n)
    c = np.empty(n)
    floors["one numpy pass over 10,000 doubles (np.add, out=)"] = _per_call(lambda: np.add(b, b, out=c), 20_000)
    return {"parts": {k: v * 1e3 for k, v in parts.items()}, "floors": {k: v * 1e3 for k, v in floors.items()}}


def _sincos_numba(a) -> float:
    """Seconds for a sine and a cosine of every element in a compiled loop (libm, as the kernel calls it)."""
    import numba

    @numba.njit(error_model="numpy")
    def loop(a):
        acc = 0.0
        for i in range(a.shape[0]):
            acc += math.sin(a[i]) + math.cos(a[i])
        return acc
    loop(a[:10])
    return _per_call(lambda: loop(a), 20)


def profile_lines(machine: str, single_rate: float, batch_rate: float, threads: int = 1) -> list[str]:
    """The "Where the time goes" section of docs/benchmarks.md: the parts, the floors, the bounds.
    ``single_rate`` (simulated s per wall s) and ``batch_rate`` (robot-ticks per s, N = 10,000, on
    ``threads`` of numba's threads) are the whole-run figures of the same bench run, for the parts
    to be read against."""
    one, many = single_parts(machine), batch_parts(machine)
    kernels = "with" if one["kernels"] else "without"
    tick_us = 1e6 / (10.0 * single_rate)
    lines = [
        "## Where the time goes",
        "",
        f"Each part timed alone on the inputs it meets in a run, {kernels} the numba kernels installed",
        "(benchmarks/paths.py). The parts of one path add up to less than its whole tick; the rest is",
        "the loop itself (list appends, attribute look-ups, the sample and chunk checks).",
        "",
        f"One Thymio (thymio2, 10 Hz, 10 physics steps a tick): a whole tick is {tick_us:.1f} µs in the run above.",
        "",
        "| part | µs per tick |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v * 1e6:.2f} |" for k, v in one["parts"].items()]
    batch_ms = 10_000 / batch_rate * 1e3
    lines += [
        "",
        f"10,000 Thymios (sim/engine/batch.py): a whole tick is {batch_ms:.1f} ms in the run above"
        + (f", its kernels on {threads} threads (the parts here too; the floors on one)." if threads > 1 else "."),
        "",
        "| part | ms per tick |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.2f} |" for k, v in many["parts"].items()]
    lines += ["", "Floors, measured the same way:", "", "| the cheapest form of the work | ms |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in many["floors"].items()]
    p, f = many["parts"], many["floors"]
    kern = p.get("motion, numba kernel")
    trig = f.get("the same in the numba kernel's loop")
    lines += ["", "What bounds each target:", ""]
    if kern is not None and trig is not None:
        lines.append(f"- Batch motion: the kernel takes {kern:.2f} ms a tick for 10,000 odometry arcs and 100,000 "
                     f"physics arcs; the physics arcs' sines and cosines alone, in a compiled loop over headings on "
                     f"one thread, take {trig:.2f} ms, {trig / threads:.2f} ms shared over {threads} threads. That "
                     f"floor caps the batch at {10_000 / (trig / threads) / 1e3:.1f} M robot-ticks/s on "
                     f"{threads} thread{'s' if threads > 1 else ''} at 10 physics steps a tick; a faster sine "
                     "(a vectorised one) would change the numbers, which the same-results rule forbids.")
    draws = next(v for k, v in p.items() if k.startswith("random draws"))
    gen = next(v for k, v in f.items() if k.startswith("one robot's uniform"))
    comp = next((v for k, v in f.items() if k.startswith("every robot's uniform")), None)
    lines.append(f"- Batch noise: every robot has its own stream (a robot of a batch is the single run of its "
                 f"seed): {draws:.2f} ms a tick. Through numpy's Generators, a refill is a Python call per "
                 f"robot and part, and the uniform draws' calls alone cost {gen:.2f} ms a tick"
                 + (f"; drawn in compiled code from each robot's PCG64 state (sim/_jit/streams.py, the same numbers) "
                    f"they cost {comp:.2f} ms on one thread, and sim/body/noise.py holds one tick of them at 10,000 "
                    "robots, which stays in cache until the motion reads it." if comp is not None else "."))
    judge = p["lap judge (per tick)"]
    numpy_judge = p.get("lap judge, numpy (no kernels)")
    lines.append(f"- Lap judging: {judge:.2f} ms a tick"
                 + (f" ({numpy_judge:.2f} ms in numpy)" if numpy_judge is not None else "")
                 + ": projecting every pose on the centre-line (sim/world/centreline.py), then the progress sums and "
                 "per-stretch maxima (sim/judge/metrics.py), both compiled (sim/_jit/lap_kernels.py) with numpy's rules written "
                 "out, so laps stay identical.")
    used = "motion, numba kernel" if kern is not None else "motion: wheel speeds, odometry arc, 10 physics steps, numpy"
    skip = ("motion", "lap judge, numpy") + (("controller step (numpy backend, array code)",)
                                             if "controller step (numpy backend, numba loop)" in p else ()) \
        + (("ground sensors read (one gather",) if "ground sensors read, numba kernel (into the reading)" in p else ())
    total = sum(v for k, v in p.items() if not k.startswith(skip)) + p[used]
    big = {"motion": p[used], "noise": draws, "lap judging": judge}
    over = [k for k, v in big.items() if v > 3.33]
    rest = batch_ms - total
    lines.append(f"- Batch at 3 M robot-ticks/s needs 3.3 ms a tick; "
                 + (f"the whole tick took {batch_ms:.1f} ms. " if batch_ms <= 10_000 / 3e6 * 1e3 else
                    f"{' and '.join(over)} {'takes' if len(over) == 1 else 'each take'} more than that alone here. "
                    if over else "no part alone takes more than that here, but together they do. ")
                 + f"Timed alone, the parts add up to {total:.1f} ms of the whole tick's {batch_ms:.1f} ms"
                 + (f"; the other {rest:.1f} ms is the loop's own work (the corner statistics, the lap buffer) "
                    "and what timing each part alone on warm caches leaves out." if rest > 0 else " (alone, each starts with cold caches, so read "
                    "them as shares)."))
    single = {k: v for k, v in one["parts"].items()
              if not (one["kernels"] and ("Python" in k or "numpy (no kernels)" in k))}
    ones = sum(single.values()) * 1e6
    ctrl_us = one["parts"]["controller step (backend=compiled)"] * 1e6
    lines.append(f"- One robot at 10,000 simulated s per wall s needs 10 µs a tick at 10 Hz; the run above took "
                 f"{tick_us:.1f} µs, of which its parts account for {ones:.1f} µs (the compiled controller's step "
                 f"{ctrl_us:.1f} µs, observation checks included) and the loop itself for the rest.")
    lines += stress_bound()
    return lines


def stress_bound() -> list[str]:
    """The stress run's floor: its batch ticks and robot-ticks (docs/stress.json's simulated
    seconds, at each profile's control rate) at each profile's batch costs, measured here: a tick
    with one robot (the fixed cost) and each robot more (at 400)."""
    import json

    from sim.engine.batch import simulate_batch
    from sim.engine.run import SimConfig, for_robot
    from sim.studies.stress import ALL, CASES, PROFILES, _world, case_colours, case_track
    with open(os.path.join(os.path.dirname(MACHINE_FILE), "..", "docs", "stress.json"), encoding="utf-8") as fh:
        results = json.load(fh)["results"]
    base = CASES["baseline"]
    fixed_s = robots_s = batch_ticks = robot_ticks = 0.0
    costs = {}
    for p in results:
        track, robot = _world(p, case_track(base, "square", p))
        spec = thymio_fsm.load_spec(MACHINE_FILE, overrides=case_colours(base, "square", p))
        rate = for_robot(SimConfig(), robot).control_rate
        thymio_fsm.load_batch(MACHINE_FILE, 1, kernel=True)  # numba's compile, once per process: not timed here
        simulate_batch(spec, track, robot, seeds=range(2), laps=1, max_time=1.0)
        tick_us = {}
        for n in (1, 400):  # laps no robot finishes: every robot runs every tick
            run = simulate_batch(spec, track, robot, seeds=range(n), laps=10**6, max_time=6000.0 / rate)
            tick_us[n] = run.wall_time / (run.robot_ticks // n) * 1e6
        marginal = (tick_us[400] - tick_us[1]) / 399
        costs[p] = (tick_us[1], marginal, rate)
        # a batch runs as many ticks as its longest run (docs/stress.json keeps each case's longest)
        longest: dict = {}
        for c in ALL:
            m = results[p].get(c.key)
            if m is not None:
                key = (c.machine, case_track(c, "square", p))
                if "sim_time_max_s" not in m:
                    return ["- Stress: docs/stress.json has no longest runs (sim_time_max_s); run `thymio-fsm stress "
                            "--runs 20 --laps 20 --jobs 2 --out docs` for its bound."]
                longest[key] = max(longest.get(key, 0.0), m["sim_time_max_s"] * rate)
        ticks_p = sum(longest.values())
        robots_p = sum(m["sim_time_s"] for m in results[p].values()) * rate
        batch_ticks += ticks_p
        robot_ticks += robots_p
        fixed_s += ticks_p * tick_us[1] / 1e6
        robots_s += robots_p * marginal / 1e6
    groups = len({(p, c.machine, case_track(c, "square", p)) for p in PROFILES for c in ALL})
    each = "; ".join(f"{p} ({rate:g} Hz): {one:.0f} µs a tick and {more:.2f} µs a robot" for p, (one, more, rate)
                     in costs.items())
    return [f"- Stress, `--runs 20 --laps 20 --jobs 2`: {groups} batches (one per profile and machine file, 20 to 400 "
            f"robots, each robot leaving its batch when its run is over) run {batch_ticks / 1e6:.1f} M batch ticks "
            f"and {robot_ticks / 1e6:.0f} M robot-ticks (docs/stress.json's simulated seconds at each profile's "
            f"control rate). Measured here per profile, a batch tick costs ({each}): about {fixed_s:.0f} "
            f"core-seconds for the ticks' fixed cost (the loop's Python and its dozen calls a tick) and "
            f"{robots_s:.0f} for the robots, {fixed_s + robots_s:.0f} in all against 120 for the 60 s target on 2 "
            "cores (the rest of a run: loading, the floor checks, numba's loading in each worker, the report). "
            + ("The fixed cost is the larger share; only a tick loop compiled whole (the sensors, the controller, "
               "the motion and the judge's buffer in one call) would remove it." if fixed_s > robots_s else
               "The robots' share is the larger: per robot-tick, the motion's sines and cosines, the noise draws "
               "and the lap judge's projection (the 10,000-robot parts above).")]
