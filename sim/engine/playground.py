"""``--sim playground``: the machine compiled to Aseba, run on the real Aseba VM in Aseba Playground.

Nothing of the machine runs in Python here. The program (thymio_fsm/aseba/robot.py) ticks on the
VM's prox event, keeps its own odometry from the motor event and drives the motors; Python only
builds the world, says ``go``, and records. Each tick's ``trace`` event gives the state, the fired
row, the readings, the odometry and the command; the true pose, to judge laps by, is read over
D-Bus when the event arrives (within one Playground step, 30 ms of simulated time, of the tick).

The world is the track's texture, as ``--sim enki`` builds it (sim/engine/enki.py): Playground's
sensor has Enki's response to the grey level, so the same colour table reads the same floor.
Playground draws its noise from its own generator, which nothing outside can seed: a seed names a
run here, it does not make it repeatable (the summary says so).
"""
from __future__ import annotations

import contextlib
import math
import os
import struct
import tempfile
import time
from types import SimpleNamespace

import numpy as np

from thymio_fsm.aseba import fixed as X
from thymio_fsm.aseba.robot import RobotTarget, compile_for_robot
from thymio_fsm.errors import UsageError

from sim.engine.enki import texture, write_ppm
from sim.engine.run import SimConfig, finish_run, judge_chunk, sensor_order
from sim.judge.metrics import CHUNK, LapJudge
from sim.world.robot import RobotProfile
from sim.world.track import NoCentreline, Track

NAME = "Aseba Playground"
TARGET_LIMIT = 500  # Playground's Thymio: 500 motor units are the profile's max wheel speed


def missing() -> str | None:
    from thymio_fsm.aseba import bus, vm
    return vm.missing() or bus.missing()


def target_for(ctrl, robot: RobotProfile, rate: float | None = None) -> RobotTarget:
    """The robot side of the program from a robot profile: its speed scale, wheel base, limit, and
    the index of each sensor the machine reads."""
    return RobotTarget(speed_per_unit=robot.max_wheel_speed / TARGET_LIMIT, wheel_base=robot.wheel_base,
                       max_wheel_speed=robot.max_wheel_speed, sensor_index=tuple(sensor_order(ctrl, robot)),
                       rate=rate, start="go")


def world_of(track: Track, start) -> object:
    """Playground's world of a track: its texture (PPM, which Qt reads), its size and the start, in cm."""
    from thymio_fsm.aseba.vm import World
    rows, cols = track.raster.shape
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "floor.ppm")
        write_ppm(path, texture(track))
        with open(path, "rb") as fh:
            floor = fh.read()
    x0, y0 = track.origin
    x, y, yaw = start
    return World(cols * track.resolution * 100.0, rows * track.resolution * 100.0, floor, "floor.ppm",
                 (x - x0) * 100.0, (y - y0) * 100.0, yaw)


def simulate_playground(ctrl, track: Track, robot: RobotProfile, *, seed: int = 0, start=None, laps: int | None = 10,
                        max_time: float = 600.0, config: SimConfig = SimConfig(), progress=None,
                        give_up_after: float | None = None, speed_up: float = 10.0):
    """sim.engine.run.simulate's contract, on the Aseba VM in Playground. The machine's params are
    its own (``ctrl.spec``); ``ctrl`` itself is not stepped."""
    from thymio_fsm.aseba.vm import Playground, VMError
    if laps is not None and not track.can_count_laps:
        raise NoCentreline(track.name)
    if config.noise != 1.0 or config.actuation_delay not in (None, 0) or config.motor_lag or config.walls:
        raise UsageError("--sim playground runs Playground's own noise, actuation and walls: --noise, "
                         "--actuation-delay, --motor-lag and --walls are for the kinematic simulator")
    why = missing()
    if why:
        raise UsageError(f"--sim playground needs Aseba Playground: {why}")
    spec = ctrl.spec
    wanted = config.control_rate or spec.rate  # the option, else the machine's own rate
    rate = wanted if wanted not in (None, 10.0) else None
    program = compile_for_robot(spec, target_for(ctrl, robot, rate))
    start = tuple(start if start is not None else track.start)
    x0, y0 = track.origin
    n = len(spec.sensors)
    names, labels = program.states, program.labels
    terminal = frozenset(name for name, st in spec.states.items() if st.terminal)
    period = 1.0 / (rate or 10.0)
    judge = LapJudge(track, 1, period) if track.can_count_laps else None
    columns = T, Xs, Ys, YAW, OD, RD, ST, FI, V, W = [], [], [], [], [], [], [], [], [], []
    IN, m = [], len(spec.inputs)  # the machine's other inputs as the VM read them (Playground's own)
    if judge is not None:
        _warm_up(track, period)
    fed, wall0 = 0, time.perf_counter()
    try:
        with _terminated_as_interrupt(), Playground(speed_up=speed_up, world=world_of(track, start), bus=True) as pg:
            pg.load(program.source)
            with pg.link(timeout=10.0) as link:
                pg.place((start[0] - x0) * 100.0, (start[1] - y0) * 100.0, start[2])
                x, y, yaw = start
                link.send_event(1, [round(x / X.MM), round(y / X.MM), binary_angle(yaw)])  # go
                first, t, done, late = None, 0.0, False, 0
                last_pose = last_clock = None
                while not done:
                    batch = link.events(0)  # this tick, and any that came while the last was recorded
                    pose = pg.pose()
                    end = batch[-1][0] & 0xFFFF
                    for i, args in enumerate(batch):
                        now = args[0] & 0xFFFF
                        # the pose is read once the batch is in: the last tick's, and that of every tick of the
                        # same physics step (the VM's clock has not moved: at 50 Hz two ticks share a 30 ms
                        # step); an earlier one (only when this loop fell behind) is put between it and the
                        # pose before, by its clock
                        span = (end - last_clock) & 0xFFFF if last_pose is not None else 0
                        if now == end or span == 0:
                            px, py, pa = pose
                        else:
                            f = ((now - last_clock) & 0xFFFF) / span
                            px, py = last_pose[0] + f * (pose[0] - last_pose[0]), last_pose[1] + f * (pose[1] - last_pose[1])
                            pa = last_pose[2] + f * math.remainder(pose[2] - last_pose[2], 2 * math.pi)
                            late += 1
                        if first is None:
                            first, last_now, ticks = now, now, 0
                        ticks += (now - last_now) & 0xFFFF  # the VM's 10 ms clock, unwrapped
                        last_now = now
                        t = ticks * X.CENTISECOND
                        state, row = names[args[1]], args[2]
                        T.append(t)
                        Xs.append(px / 100.0 + x0)
                        Ys.append(py / 100.0 + y0)
                        YAW.append(pa)
                        ox, oy, oa = args[3 + n], args[4 + n], args[5 + n]
                        OD.append((ox * X.MM, oy * X.MM, oa * X.BINARY_ANGLE))
                        RD.append(tuple(args[3:3 + n]))
                        ST.append(state)
                        FI.append(labels[row] if row >= 0 else None)
                        V.append(args[6 + n] * X.UNIT_SPEED)
                        W.append(args[7 + n] * X.UNIT_ANGULAR)
                        IN.append(tuple(args[8 + n:8 + n + m]))
                        k = len(T) - 1
                        if state in terminal or t >= max_time:
                            done = True
                            break
                        if judge is not None and k - fed == CHUNK - 1:
                            fed = k + 1
                            if judge_chunk(judge, Xs, Ys, YAW, fed - CHUNK, t, laps, give_up_after):
                                done = True
                                break
                        if progress is not None and k % 50 == 0:
                            progress(t)
                    last_pose, last_clock = pose, end
                link.send_event(2, [])  # stop: the motors off before Playground ends
    except VMError as exc:
        raise UsageError(f"--sim playground: {exc}") from None
    run = finish_run(SimpleNamespace(spec=spec), track, robot, columns, judge, fed, laps,
                     time.perf_counter() - wall0, seed, start, config, inputs=IN if m else None)
    run.summary["simulator"] = NAME
    run.summary["repeatable"] = False  # Playground's noise is its own (module docstring)
    run.summary["program_words"] = program.words
    run.summary["poses_interpolated"] = late  # ticks whose true pose was interpolated (the recorder fell behind)
    return run


def _warm_up(track: Track, period: float) -> None:
    """Judge a throwaway stretch of the centre-line before Playground starts. The judge's first feed
    compiles and imports for about 0.25 s, which is 2.5 s of simulated time at x10: the loop fell
    behind by some 25 ticks at the first chunk of every run, and their poses, interpolated along a
    chord, put line_follower 2.2 to 2.6 cm inside the oval's first arc, where it never was."""
    c = track.centreline
    k = np.linspace(0, len(c.points) - 1, 8).astype(int)
    LapJudge(track, 1, period).feed(c.points[k, 0], c.points[k, 1], np.zeros(len(k)))


@contextlib.contextmanager
def _terminated_as_interrupt():
    """SIGTERM raises KeyboardInterrupt while Playground runs, so that its context ends every process it
    started and removes its folder, as Ctrl-C does (the default SIGTERM ends Python without unwinding)."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt
    before = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


def binary_angle(yaw: float) -> int:
    """An angle in the VM's binary angle units, wrapped to 16 bits."""
    k = round(math.remainder(yaw, 2 * math.pi) / X.BINARY_ANGLE)
    return struct.unpack("<h", struct.pack("<H", k & 0xFFFF))[0]


__all__ = ["simulate_playground", "target_for", "world_of", "missing", "binary_angle", "NAME"]
