"""The control loop: a controller and a simulated Thymio, ticked at the control rate.

Every random draw comes from the one numpy Generator made from the run's seed, so a seed
gives the identical trace. The controller sees only odometry and sensor readings; the
metrics see only the true pose.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from sim.engine.clock import Ticks, physics_steps
from sim.engine.obstacle_field import ObstacleField
from sim._jit import accel
from sim.body.floor import GroundSensors
from sim.physics.kinematics import arc, arcs, wheel_speeds
from sim.judge.metrics import CHUNK, LapJudge, summarize
from sim.body.noise import TickNoise
from sim.world.robot import RobotProfile
from sim.world.track import NoCentreline, Track

from thymio_fsm import Observation
from thymio_fsm.toolkit import PROXIMITY
from thymio_fsm.errors import UsageError

PROX_PERIOD = 0.1  # s: the prox event, which refreshes the proximity readings (10 Hz)


@dataclass(frozen=True)
class SimConfig:
    control_rate: float | None = None  # Hz; None: the robot profile's, else DEFAULT_RATE
    physics_dt: float = 0.01  # s; wheel noise is drawn once per physics step, as in Enki
    motor_lag: int = 0  # control ticks between a command and its effect
    actuation_delay: int | None = None  # physics steps a command waits before it acts (None: the robot profile's)
    walls: bool = False  # walls at the border of the track's raster, as Enki's world has: the body stops there
    noise: float = 1.0  # multiplies the profile's sensor and wheel noise (0: a noiseless world)


DEFAULT_RATE = 10.0  # Hz: the report's prox event rate, at which a ground-sensor machine is ticked


def for_robot(config: SimConfig, robot: RobotProfile, machine_rate: float | None = None) -> SimConfig:
    """``config`` with what it leaves to the machine and the robot profile filled in: the control
    rate (the option, else the machine's ``rate:``, else the profile's, else 10 Hz) and the
    actuation delay."""
    rate = config.control_rate or machine_rate or robot.control_rate or DEFAULT_RATE
    delay = robot.actuation_delay if config.actuation_delay is None else config.actuation_delay
    steps = physics_steps(rate, config.physics_dt)
    whose = f"robot {robot.name!r}'s actuation_delay" if config.actuation_delay is None else "--actuation-delay"
    if delay > steps:
        # a command waits within its own control tick (sim/physics/kinematics.py); a longer wait would be capped
        # there, silently: a lag of whole ticks is --motor-lag
        raise UsageError(f"{whose} of {delay} physics steps ({delay * config.physics_dt * 1000:g} ms) is longer "
                         f"than a control tick at {rate:g} Hz ({steps} steps); a command waits within its tick, "
                         f"so give at most {steps}, and --motor-lag N for a lag of N whole ticks")
    if delay and robot.odometry == "measured":
        raise UsageError(f"{whose}: an actuation delay is modelled with commanded odometry only, and robot "
                         f"{robot.name!r} has 'odometry: measured'")
    if rate == config.control_rate and delay == config.actuation_delay:
        return config
    from dataclasses import replace
    return replace(config, control_rate=rate, actuation_delay=delay)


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
    # a machine that lights LEDs or plays sounds (spec.has_outputs): every tick's LEDs (ticks, 17), as
    # thymio_fsm.Lights.row, and the sound it started (a thymio_fsm.Sound or None); else None
    leds: np.ndarray | None = None
    sounds: list | None = None
    # a machine with other inputs (spec.inputs): their names, and every tick's values (ticks, inputs)
    inputs: tuple = ()
    input_values: np.ndarray | None = None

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
    contacts: tuple = ()  # the ticks at which each collision began (summary["collisions"] of them)


def idle_inputs(spec, proximity: bool = False) -> tuple:
    """The inputs a simulated Thymio gives a machine besides its ground sensors before any are read:
    its buttons, all released (nobody presses them during a run), and its proximity sensors where
    the world has them (``proximity``: the kinematic world's, sim/physics/proximity.py). The tap is
    not simulated: a machine that reads it, or proximity sensors a world lacks, is a UsageError."""
    missing = [n for n, kind in spec.inputs if kind == "tap" or (kind == "proximity" and not proximity)]
    if missing:
        raise UsageError(f"machine {spec.name!r} reads {', '.join(missing)}, which this simulator does not simulate; "
                         "run it on a Thymio (thymio-fsm thymio), or drop them from its sensors")
    return (0.0,) * len(spec.inputs)


def sensor_order(ctrl, robot: RobotProfile) -> list[int]:
    """Index in the robot's sensor list of each sensor the machine reads (a UsageError for what the
    robot cannot give)."""
    idle_inputs(ctrl.spec, proximity=True)
    names = [s.name for s in robot.sensors]
    missing = [s for s in ctrl.spec.sensors if s not in names]
    if missing:
        raise UsageError(f"machine {ctrl.spec.name!r} reads sensors {', '.join(missing)} that robot "
                         f"{robot.name!r} does not have (it has {', '.join(names)}); give a robot profile with "
                         "them (--robot), or name the machine's sensors as the robot does")
    return [names.index(s) for s in ctrl.spec.sensors]


def stop_at_walls(x: float, y: float, yaw: float, outline, extent) -> tuple[float, float]:
    """The robot moved back inside the walls along each axis by as much as its body is past them
    (once per control tick: Enki resolves the collision within its step, so a body at speed can
    overlap a wall here by up to one tick's travel before it is stopped)."""
    c, s = math.cos(yaw), math.sin(yaw)
    xs = [x + c * bx - s * by for bx, by in outline]
    ys = [y + s * bx + c * by for bx, by in outline]
    x0, x1, y0, y1 = extent
    x += max(0.0, x0 - min(xs)) - max(0.0, max(xs) - x1)
    y += max(0.0, y0 - min(ys)) - max(0.0, max(ys) - y1)
    return x, y


def walls_problem(x: float, y: float, yaw: float, outline, extent) -> str | None:
    """Where a body at (x, y, yaw) is outside the walls, or None when it is inside them."""
    x0, x1, y0, y1 = extent
    moved = stop_at_walls(x, y, yaw, outline, extent)
    if moved == (x, y):
        return None
    return (f"{math.hypot(moved[0] - x, moved[1] - y) * 100:.3g} cm past the walls (they enclose x {x0:.3g}..{x1:.3g} "
            f"m, y {y0:.3g}..{y1:.3g} m)")


class KinematicWorld:
    """This package's world: a Thymio on the track's floor, its sensors (sim/body/floor.py) and its
    differential drive (sim/physics/kinematics.py), with every draw from the run's one Generator.

    The control loop (``control_loop``) asks a world four things, in this order each tick:
    ``tick()`` (this tick's random draws), ``readings()`` (when the sensors sample), ``drive(left,
    right)`` (one control period of physics) and ``pose()`` (the true pose, for the metrics).
    sim/engine/enki.py's EnkiWorld answers the same four.
    """

    name = "kinematic"  # the simulator, named on every output (its summary's "simulator")

    def __init__(self, track: Track, robot: RobotProfile, config: SimConfig, seed: int, start):
        config = for_robot(config, robot)
        self.sensors = GroundSensors(track, robot, config.noise)
        self.x, self.y, self.yaw = start
        clock = Ticks.of(config, robot)
        self.n_sub, self.sub_dt = clock.n_sub, clock.sub_dt
        self.wheel_noise = robot.wheel_noise * config.noise
        self.odo_noise = robot.odometry_noise * config.noise
        self.measured = robot.odometry == "measured"  # then the world gives the odometry, too
        self.odometry = tuple(start) if self.measured else None
        # the odometry's interval stamps jitter (thymio2_point.yaml); the profile allows it with commanded odometry only
        self.jitter = robot.odometry_jitter * config.noise
        # the physics steps' one loop, compiled where numba is installed (same numbers, sim/_jit/accel.py)
        compiled = accel.enabled() and not self.measured
        self._arcs = accel.physics_one if compiled else arcs
        self._read = self.sensors.read_row if self.sensors.compiled else self.sensors.read
        self.noise = TickNoise(np.random.default_rng(seed), len(robot.sensors), self.n_sub, self.measured,
                               self.jitter > 0, array_u=compiled, array_g=self.sensors.compiled)
        self.base = robot.wheel_base
        self.delay = config.actuation_delay
        if self.measured and self.delay:
            raise UsageError("an actuation delay is modelled with commanded odometry only; with 'odometry: measured' "
                             "leave actuation_delay out")
        self.acting = (0.0, 0.0)  # the wheel speeds the motors apply until a new command acts
        self.walls = track.extent if config.walls else None
        # the body meets walls: the profile's outline (the Thymio II's hull, sim/world/robot.py, where it gives none)
        self.outline = robot.outline
        if self.walls is not None:
            body = walls_problem(self.x, self.y, self.yaw, self.outline, self.walls)
            if body:  # stop_at_walls would move it in by a jump on the first tick: a run of another start
                raise UsageError(f"with --walls, the start ({self.x:.3g}, {self.y:.3g}) m puts the robot's body "
                                 f"{body}; start it inside the walls")
        self.field = ObstacleField(track, self.walls, seed, (self.x, self.y, self.yaw))

    def tick(self) -> None:
        self._g, self._u, self._o, j = self.noise.tick()
        self.stamp = self.jitter * j

    stamp = 0.0  # s: this tick's odometry stamp error (the control loop times the odometry by it)

    def readings(self):
        return self._read(self.x, self.y, self.yaw, self._g)

    def pose(self):
        return self.x, self.y, self.yaw

    def drive(self, left: float, right: float) -> None:
        u, base, sub_dt = self._u, self.base, self.sub_dt
        before = (self.x, self.y, self.yaw) if self.field.stops else None  # only to stop at an obstacle
        if self.measured:  # the odometry integrates the true wheel speeds, with its own noise
            x, y, yaw = self.x, self.y, self.yaw
            ox, oy, oyaw = self.odometry
            o_row, wn, on = self._o, self.wheel_noise, self.odo_noise
            for i in range(self.n_sub):
                tl = left * (1.0 + wn * u[2 * i])
                tr = right * (1.0 + wn * u[2 * i + 1])
                x, y, yaw = arc(x, y, yaw, tl, tr, base, sub_dt)
                ox, oy, oyaw = arc(ox, oy, oyaw, tl * (1.0 + on * o_row[2 * i]), tr * (1.0 + on * o_row[2 * i + 1]),
                                   base, sub_dt)
            self.x, self.y, self.yaw, self.odometry = x, y, yaw, (ox, oy, oyaw)
        else:
            self.x, self.y, self.yaw = self._arcs(self.x, self.y, self.yaw, left, right, self.acting[0],
                                                  self.acting[1], self.delay, u, self.wheel_noise, base, sub_dt)
            self.acting = (left, right)
        if self.walls is not None:
            self.x, self.y = stop_at_walls(self.x, self.y, self.yaw, self.outline, self.walls)
        if before is not None:  # an obstacle stops the robot where it was (sim/engine/obstacle_field.py)
            self.x, self.y, self.yaw = self.field.stop(before, (self.x, self.y, self.yaw))

    def proximity(self):
        """The seven proximity readings at the current pose (sim/physics/proximity.py)."""
        return self.field.proximity(self.x, self.y, self.yaw)

    @property
    def collisions(self) -> int:
        return self.field.collisions

    @property
    def counts_collisions(self) -> bool:
        return self.field.stops

    @property
    def contacts(self) -> list:
        return self.field.contacts


def simulate(ctrl, track: Track, robot: RobotProfile, *, seed: int = 0, start=None, laps: int | None = 10,
             max_time: float = 600.0, config: SimConfig = SimConfig(), progress=None,
             give_up_after: float | None = None) -> Run:
    """Run one robot until ``laps`` laps are done or ``max_time`` simulated seconds have passed.

    Laps are judged online (sim/judge/metrics.py) and checked every ``CHUNK`` ticks, so a run ends
    within CHUNK ticks after its last lap. ``laps=None`` runs for ``max_time``. On a track that
    cannot count laps, asking for laps is an error.
    ``give_up_after``: also stop once this many simulated seconds pass without a lap being
    completed (since the start or the last lap): a lost robot's run ends early.
    """
    start = tuple(start if start is not None else track.start)
    config = for_robot(config, robot, ctrl.spec.rate)
    return control_loop(ctrl, KinematicWorld(track, robot, config, seed, start), track, robot, seed=seed,
                        start=start, laps=laps, max_time=max_time, config=config, progress=progress,
                        give_up_after=give_up_after)


def control_loop(ctrl, world, track: Track, robot: RobotProfile, *, seed, start, laps, max_time, config,
                 progress=None, give_up_after=None) -> Run:
    """The control loop of one robot in a world (KinematicWorld, sim/engine/enki.py's EnkiWorld)."""
    steps = robot_ticks(ctrl, world, track, robot, seed=seed, start=start, laps=laps, max_time=max_time,
                        config=config, progress=progress, give_up_after=give_up_after)
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value


DECIDED, DROVE = "decided", "drove"  # where robot_ticks pauses in each tick


def robot_ticks(ctrl, world, track: Track, robot: RobotProfile, *, seed, start, laps, max_time, config,
                progress=None, give_up_after=None):
    """control_loop, one robot's ticks as a generator: it pauses (yields DECIDED) once the tick's
    command is known, and again (DROVE) once the world has been told to drive it, before the pose
    is read; its Run is the StopIteration's value. A scene of several robots (sim/engine/scene.py)
    steps every robot to DECIDED, then every one to DROVE, so that they all sense the same instant."""
    if laps is not None and not track.can_count_laps:
        raise NoCentreline(track.name)
    order = sensor_order(ctrl, robot)
    ctrl.reset()
    x, y, yaw = start
    ox, oy, oyaw = x, y, yaw  # odometry starts calibrated in the track frame, as the report's did
    clock = Ticks.of(config, robot, max_time)
    period, sample_every = clock.period, clock.sample_every
    base, limit = robot.wheel_base, robot.max_wheel_speed
    pending = [(0.0, 0.0)] * config.motor_lag
    measured = getattr(world, "odometry", None) is not None
    stamp = 0.0  # the last odometry interval's closing stamp error (s)
    judge = LapJudge(track, 1, period) if track.can_count_laps else None
    fed = 0
    T, X, Y, YAW, OD, RD, ST, FI, V, W = [], [], [], [], [], [], [], [], [], []
    LED, SND = [], []  # a machine with outputs: its LEDs and sounds, every tick
    lit = ctrl.spec.has_outputs
    buttons = idle_inputs(ctrl.spec, proximity=hasattr(world, "proximity"))
    prox = [(k, PROXIMITY.index(name)) for k, (name, kind) in enumerate(ctrl.spec.inputs) if kind == "proximity"]
    prox_every = max(1, round(PROX_PERIOD / period))  # the prox event's 10 Hz: a faster machine reads the last
    IN = [] if ctrl.spec.inputs else None
    reading = None
    wall0 = time.perf_counter()
    max_ticks = clock.last
    step = ctrl.step
    in_order = order == list(range(len(order)))  # the machine reads the robot's sensors in its order
    lag = config.motor_lag
    # the columns' appends, looked up once (the loop's own cost is a good part of a tick: docs/benchmarks.md)
    aT, aX, aY, aYAW, aOD, aRD, aST, aFI, aV, aW = (c.append for c in (T, X, Y, YAW, OD, RD, ST, FI, V, W))
    terminal = frozenset(name for name, st in ctrl.spec.states.items() if st.terminal)
    for k in range(max_ticks + 1):
        t = k * period
        world.tick()
        if k % sample_every == 0 or reading is None:
            raw = world.readings()
            reading = tuple(raw) if in_order else tuple(raw[i] for i in order)
        if prox and k % prox_every == 0:
            values = world.proximity()
            now = list(buttons)
            for at, i in prox:
                now[at] = float(values[i])
            buttons = tuple(now)
        cmd = step(Observation(t, reading, (ox, oy, oyaw), buttons))
        if IN is not None:
            IN.append(buttons)
        aT(t)
        aX(x)
        aY(y)
        aYAW(yaw)
        aOD((ox, oy, oyaw))
        aRD(reading)
        aST(cmd.state)
        aFI(cmd.fired)
        aV(cmd.v)
        aW(cmd.w)
        if lit:
            LED.append(cmd.leds.row)
            SND.append(cmd.sound)
        if cmd.state in terminal:  # the machine stops here: the run is over (its last command is this tick's)
            break
        if judge is not None and k - fed == CHUNK - 1:
            fed = k + 1
            if judge_chunk(judge, X, Y, YAW, fed - CHUNK, t, laps, give_up_after):
                break
        if progress is not None and k % 200 == 0:
            progress(t)
        yield DECIDED
        left, right = wheel_speeds(cmd.v, cmd.w, base, limit)
        if lag:
            pending.append((left, right))
            left, right = pending.pop(0)
        world.drive(left, right)
        yield DROVE
        if measured:
            ox, oy, oyaw = world.odometry
        else:  # what the robot believes: its commands, one exact arc over the interval its stamps give
            # (report profile: the ROS driver times each odometry interval by its messages' stamps,
            # so an interval is off by the difference of two stamp errors; see thymio2_point.yaml)
            new = world.stamp  # 0.0 without jitter, and then period + 0.0 - 0.0 is exactly period
            ox, oy, oyaw = arc(ox, oy, oyaw, left, right, base, period + new - stamp)
            stamp = new
        x, y, yaw = world.pose()
    run = finish_run(ctrl, track, robot, (T, X, Y, YAW, OD, RD, ST, FI, V, W), judge, fed, laps,
                     time.perf_counter() - wall0, seed, start, config, (LED, SND) if lit else None, IN)
    run.summary["simulator"] = getattr(world, "name", type(world).__name__)
    if getattr(world, "counts_collisions", False):  # obstacles on the track, or other robots in a scene
        run.summary["collisions"] = world.collisions
        run.contacts = tuple(world.contacts)
    return run


def judge_chunk(judge, X, Y, YAW, fed: int, t: float, laps, give_up_after) -> bool:
    """Feed the lap judge the ticks since ``fed``; True when the run is over (its laps are done, or
    no lap was completed for ``give_up_after`` seconds)."""
    judge.feed(X[fed:], Y[fed:], YAW[fed:])
    done = judge.laps[0]
    if laps is not None and len(done) >= laps:
        return True
    return give_up_after is not None and t - (done[-1].t_end if done else 0.0) > give_up_after


def finish_run(ctrl, track, robot, columns, judge, fed: int, laps, wall: float, seed, start, config,
               outputs=None, inputs=None) -> Run:
    """The Run of a finished loop: its trace from the recorded columns (and ``outputs``, the LEDs
    and sounds of a machine that has them; ``inputs``, each tick's other inputs, else the idle ones
    a simulated Thymio gives: its buttons released), and its judged laps."""
    T, X, Y, YAW, OD, RD, ST, FI, V, W = columns
    leds, sounds = (np.array(outputs[0], dtype=np.int8).reshape(len(T), -1), outputs[1]) if outputs else (None, None)
    names = tuple(name for name, _ in ctrl.spec.inputs)
    values = None
    if names:
        values = (np.array(inputs, dtype=float).reshape(len(T), len(names)) if inputs is not None
                  else np.tile(np.array(idle_inputs(ctrl.spec), dtype=float), (len(T), 1)))
    trace = Trace(np.array(T), np.array(X), np.array(Y), np.array(YAW), np.array(OD), np.array(RD, dtype=np.int16),
                  ST, FI, np.array(V), np.array(W), tuple(ctrl.spec.sensors), leds, sounds, names, values)
    lap_list = []
    if judge is not None:
        judge.feed(X[fed:], Y[fed:], YAW[fed:])
        lap_list = judge.laps[0][:laps] if laps is not None else judge.laps[0]
    summary = summarize(track, trace, lap_list, wall, laps)
    last = ST[-1] if ST else None
    summary["stopped_in"] = last if last is not None and ctrl.spec.states[last].terminal else None
    return Run(trace, lap_list, summary, seed,
               tuple(start if start is not None else track.start), config, track, robot)


__all__ = ["SimConfig", "DEFAULT_RATE", "for_robot", "Trace", "Run", "idle_inputs", "sensor_order", "stop_at_walls", "walls_problem",
           "KinematicWorld", "simulate", "control_loop", "robot_ticks", "DECIDED", "DROVE", "judge_chunk", "finish_run"]
