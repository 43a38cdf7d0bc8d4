"""``--sim enki``: the same machine, track and start in real Enki (Debian's python3-enki2).

The track becomes a PPM texture whose grey levels give the track's readings through Enki's
response (sim/physics/enki_sensor.py); the robot is ``pyenki.Thymio2``, ticked at the control rate over
physics steps. The controller sees Enki's readings and the odometry the simulator gives it
(commanded, as sim/engine/run.py); the lap judge sees Enki's true pose. Both of Enki's random streams
are seeded from the run's seed: the world's (wheel slip) and libc's ``rand`` (sensor noise).

Enki's world has walls at the texture's border, which this sim's floor does not: the texture
has the track's margin around it.

**Proximity sensors.** Debian's Enki (1.6.99) never resets a proximity ray's value between steps
(IRSensor::init fills an empty range: Enki issue #68, fixed upstream in 7dbaa0b, 2021). A ray that
meets nothing keeps the value of the last thing it met, so a robot goes on seeing an obstacle, or
another robot, that has gone. ``proximity="fixed"`` gives the controller what upstream's fixed
sensor reads instead: this package's model of it (sim/physics/proximity.py, held to fresh Enki
worlds at random poses) at Enki's true pose, with Enki's walls, obstacles and the other robots.
``holds_proximity()`` finds out whether the installed Enki has the fault.
"""
from __future__ import annotations

import ctypes
import glob
import math
import os
import sys
import tempfile

import numpy as np

from thymio_fsm.errors import ThymioFSMError
from thymio_fsm.toolkit import READING_HIGH, READING_LOW

from sim.engine.clock import physics_steps
from sim.physics import enki_sensor as E
from sim.world.robot import RobotProfile
from sim.engine.run import Run, SimConfig, control_loop, for_robot
from sim.world.track import Track

# where Debian's python3-enki2 puts the module, for a venv that does not see the system's packages
DEBIAN_PATHS = ("/usr/lib/python3/dist-packages",)
INSTALL = ("Enki is not installed: on Debian or Ubuntu, `apt-get install python3-enki2` (a Python 3.11 "
           "build; thymio-fsm finds it from a venv by itself)")


class EnkiMissing(ThymioFSMError, RuntimeError):
    pass


def import_pyenki():
    """The pyenki module, from the environment or Debian's folder; EnkiMissing with the install line."""
    try:
        import pyenki
        return pyenki
    except ImportError:
        pass
    tag = f"pyenki.cpython-{sys.version_info.major}{sys.version_info.minor}-*.so"  # built for this Python
    for folder in DEBIAN_PATHS:
        if glob.glob(os.path.join(folder, tag)):
            sys.path.append(folder)  # last, so that nothing else of the system's shadows the venv's
            try:
                import pyenki
                return pyenki
            except ImportError:
                pass
            finally:
                sys.path.remove(folder)
    raise EnkiMissing(INSTALL)


def available() -> bool:
    try:
        import_pyenki()
        return True
    except EnkiMissing:
        return False


def texture(track: Track) -> np.ndarray:
    """(rows, cols, 3) uint8 RGB whose grey level (r + g + b) / 765 is the track's quantised grey."""
    total = np.round(E.quantised_grey(track.raster) * 765.0).astype(np.int64)
    rgb = np.empty(track.raster.shape + (3,), dtype=np.uint8)
    base = total // 3
    rest = total - 3 * base
    rgb[..., 0] = base + (rest > 0)
    rgb[..., 1] = base + (rest > 1)
    rgb[..., 2] = base
    return rgb


def write_ppm(path: str, rgb: np.ndarray) -> None:
    """Binary PPM, first row at the top: the raster's last row (its highest y)."""
    rows, cols, _ = rgb.shape
    with open(path, "wb") as f:
        f.write(f"P6 {cols} {rows} 255\n".encode("ascii"))
        f.write(np.ascontiguousarray(rgb[::-1]).tobytes())


STATIC_MASS = 1e6  # kg: an obstacle the robot cannot push (the Thymio is 0.2 kg)


class EnkiWorld:
    """A pyenki world of one track with one Thymio2, in the track's frame (metres, radians)."""

    name = "Enki"  # the simulator, named on every output

    def __init__(self, track: Track, seed: int, proximity: str = "enki"):
        pyenki = import_pyenki()
        if proximity not in PROXIMITY_SOURCES:
            raise ValueError(f"proximity is one of {', '.join(PROXIMITY_SOURCES)}, got {proximity!r}")
        self.track, self.seed, self.source = track, seed, proximity
        self.field = None  # proximity="fixed": the model's view of this world (its obstacles and walls)
        self.peers = ()  # in a scene: the other robots' views
        rows, cols = track.raster.shape
        self.x0, self.y0 = track.origin
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "floor.ppm")
            write_ppm(path, texture(track))
            self.world = pyenki.WorldWithTexturedGround(cols * track.resolution * 100.0,
                                                        rows * track.resolution * 100.0, path)
        self.world.setRandomSeed(int(seed) & 0xFFFFFFFF)
        ctypes.CDLL(None).srand(ctypes.c_uint(int(seed) & 0xFFFFFFFF))  # Enki's sensor noise uses rand()
        self.robot = pyenki.Thymio2()
        self.world.addObject(self.robot)
        self.obstacles = track.obstacles  # the track's, as Enki's own objects; the walls are the texture's border
        self.collisions, self.touching = 0, False
        self.moves, self.contacts = 0, []  # control periods driven; the one at which each collision began
        if self.obstacles is not None:
            self._add_obstacles(pyenki, self.obstacles)

    def _add_obstacles(self, pyenki, obstacles) -> None:
        """Each box a RectangularObject, each cylinder a CircularObject, heavy enough not to be pushed."""
        grey = pyenki.Color(0.5, 0.5, 0.5)
        self.objects = []  # kept: pyenki's objects live only while Python holds them
        for (cx, cy, r), h in zip(obstacles.cylinders, obstacles.cylinder_heights):
            obj = pyenki.CircularObject(r * 100.0, h * 100.0, STATIC_MASS, grey)
            obj.pos = ((cx - self.x0) * 100.0, (cy - self.y0) * 100.0)
            self.world.addObject(obj)
            self.objects.append(obj)
        for poly, h in zip(obstacles.polygons, obstacles.polygon_heights):
            c = np.asarray(poly, dtype=float)  # a box's corners (sim/physics/proximity.box): its sides and heading
            length, width = float(np.hypot(*(c[1] - c[0]))), float(np.hypot(*(c[2] - c[1])))
            obj = pyenki.RectangularObject(length * 100.0, width * 100.0, h * 100.0, STATIC_MASS, grey)
            cx, cy = c.mean(axis=0)
            obj.pos = ((cx - self.x0) * 100.0, (cy - self.y0) * 100.0)
            obj.angle = math.atan2(c[1][1] - c[0][1], c[1][0] - c[0][0])
            self.world.addObject(obj)
            self.objects.append(obj)

    @property
    def counts_collisions(self) -> bool:
        return self.obstacles is not None

    def proximity(self) -> list[float]:
        """The seven proximity readings (prox.horizontal): Enki's own, or upstream Enki's fixed sensor."""
        if self.source == "enki":
            return list(self.robot.proximitySensorValues)
        return fixed_proximity(self, self.pose())

    def place(self, x: float, y: float, yaw: float) -> None:
        self.robot.pos = ((x - self.x0) * 100.0, (y - self.y0) * 100.0)
        self.robot.angle = yaw
        self.world.step(0.0)  # the sensors read the floor at the start pose

    def pose(self) -> tuple[float, float, float]:
        px, py = self.robot.pos
        return px / 100.0 + self.x0, py / 100.0 + self.y0, self.robot.angle

    odometry = None  # the controller's odometry is integrated from its commands (sim/engine/run.py)
    stamp = 0.0  # its stamps are exact: Enki is stepped in lockstep with the control loop

    def readings(self) -> list[int]:
        return [min(READING_HIGH, max(READING_LOW, int(math.floor(v + 0.5)))) for v in self.robot.groundSensorValues]

    def period(self, config: SimConfig) -> None:
        """Drive in control periods of ``config``: its physics steps, of ``config.physics_dt``."""
        self.steps = physics_steps(config.control_rate, config.physics_dt)
        self.dt = 1.0 / config.control_rate / self.steps

    def tick(self) -> None:  # Enki draws its own noise
        pass

    def drive(self, left: float, right: float, steps: int | None = None, dt: float | None = None) -> None:
        """Set the wheel speeds (m/s) and run one control period (or ``steps`` of ``dt``)."""
        self.robot.leftSpeed = left * 100.0
        self.robot.rightSpeed = right * 100.0
        for _ in range(self.steps if steps is None else steps):
            self.world.step(self.dt if dt is None else dt)
        if self.obstacles is not None:  # counted as the kinematic world counts them: the outline meets an obstacle
            from sim.world.obstacles import touches
            _count_contact(self, touches(*self.pose(), self.obstacles))
        self.moves += 1


def _count_contact(world, now: bool) -> None:
    """One control period's contact of a world's robot (an EnkiWorld, a scene's robot): a contact
    that begins counts as one collision, at the period it began in."""
    if now and not world.touching:
        world.collisions += 1
        world.contacts.append(world.moves)
    world.touching = now


class EnkiScene:
    """Several Thymio2s in one Enki world (sim/engine/scene.py): each robot's control loop drives its
    own view (``robots``), which sets its wheels; ``step`` then runs the world's physics once for
    all of them. Enki has one world's random streams, seeded from robot 1's seed, so a robot's
    noise here is not its own: a scene in Enki repeats with its seed, but robot 1 is not the
    single run of its seed."""

    def __init__(self, track: Track, seeds, starts, config: SimConfig, proximity: str = "enki"):
        first = EnkiWorld(track, seeds[0], proximity)
        self.world, self.first = first.world, first
        pyenki = import_pyenki()
        bodies = [first.robot]
        for _ in starts[1:]:
            bot = pyenki.Thymio2()
            self.world.addObject(bot)
            bodies.append(bot)
        self.robots = [_SceneRobot(self, body, k, seed) for k, (body, seed) in enumerate(zip(bodies, seeds))]
        for k, view in enumerate(self.robots):
            view.peers = [o for j, o in enumerate(self.robots) if j != k]
        for view, start in zip(self.robots, starts):
            view.place(*start)
        self.world.step(0.0)  # every sensor reads the floor and the others at the start
        self.steps = physics_steps(config.control_rate, config.physics_dt)
        self.dt = 1.0 / config.control_rate / self.steps

    def step(self) -> None:
        for _ in range(self.steps):
            self.world.step(self.dt)
        from sim.engine.obstacle_field import with_robots
        from sim.physics.proximity import Obstacles
        from sim.world.obstacles import touches
        poses = [r.pose() for r in self.robots]
        for k, view in enumerate(self.robots):  # counted as the kinematic world counts them
            others = with_robots(self.first.obstacles or Obstacles(), [p for j, p in enumerate(poses) if j != k])
            _count_contact(view, touches(*poses[k], others))
            view.moves += 1


class _SceneRobot:
    """One robot of an EnkiScene, as sim/engine/run.py's control loop asks a world."""

    name = "Enki"
    odometry = None
    stamp = 0.0
    counts_collisions = True

    def __init__(self, scene: EnkiScene, body, index: int, seed: int):
        self.scene, self.robot, self.index, self.seed = scene, body, index, seed
        self.collisions, self.touching = 0, False
        self.moves, self.contacts = 0, []
        self.track, self.field, self.peers = scene.first.track, None, ()

    @property
    def x(self) -> float:  # where the other robots' fixed sensors see it
        return self.pose()[0]

    @property
    def y(self) -> float:
        return self.pose()[1]

    @property
    def yaw(self) -> float:
        return self.pose()[2]

    def place(self, x: float, y: float, yaw: float) -> None:
        f = self.scene.first
        self.robot.pos = ((x - f.x0) * 100.0, (y - f.y0) * 100.0)
        self.robot.angle = yaw

    def pose(self) -> tuple[float, float, float]:
        px, py = self.robot.pos
        return px / 100.0 + self.scene.first.x0, py / 100.0 + self.scene.first.y0, self.robot.angle

    def readings(self) -> list[int]:
        return [min(READING_HIGH, max(READING_LOW, int(math.floor(v + 0.5)))) for v in self.robot.groundSensorValues]

    def proximity(self) -> list[float]:
        if self.scene.first.source == "enki":
            return list(self.robot.proximitySensorValues)
        return fixed_proximity(self, self.pose())

    def tick(self) -> None:
        pass

    def park(self) -> None:
        """Its run is over: its wheels stop, and it stays in the world, an obstacle to the others."""
        self.drive(0.0, 0.0)

    def drive(self, left: float, right: float) -> None:
        """Set the wheel speeds (m/s); the scene steps the world once every robot has set its own."""
        self.robot.leftSpeed = left * 100.0
        self.robot.rightSpeed = right * 100.0


PROXIMITY_SOURCES = ("enki", "fixed")


def fixed_proximity(world, pose) -> list[float]:
    """What upstream Enki's fixed IR sensor reads at ``pose`` in ``world`` (an EnkiWorld or a scene's
    robot): the model, over the world's obstacles, its walls (the texture's border) and its peers."""
    if world.field is None:
        from sim.engine.obstacle_field import ObstacleField
        world.field = ObstacleField(world.track, world.track.extent, world.seed, pose)
    world.field.peers = world.peers
    return [float(v) for v in world.field.proximity(*pose)]


_HOLDS: list = []


def holds_proximity() -> bool:
    """Whether the installed Enki keeps a proximity ray's last value when the ray meets nothing (Enki
    issue #68): one robot sees another 9 cm ahead, which is then taken away."""
    if not _HOLDS:
        pyenki = import_pyenki()
        world = pyenki.World(200, 200)
        a, b = pyenki.Thymio2(), pyenki.Thymio2()
        world.addObject(a)
        world.addObject(b)
        a.pos, a.angle, b.pos, b.angle = (50, 100), 0.0, (70, 100), 0.0
        world.step(0.1)
        world.removeObject(b)
        world.step(0.1)
        _HOLDS.append(a.proximitySensorValues[2] > 1000)  # 9 cm: ~2100 while b is there, ~0 once it is not
    return _HOLDS[0]


def proximity_warning(spec, source: str) -> str | None:
    """The warning for a machine that reads proximity sensors in an Enki that holds their readings."""
    if source != "enki" or not any(kind == "proximity" for _, kind in spec.inputs) or not holds_proximity():
        return None
    return (f"machine {spec.name!r} reads proximity sensors, and this Enki (Debian's 1.6.99) holds each "
            "proximity ray's last value when the ray meets nothing (Enki issue #68, fixed upstream in 2021): "
            "a robot goes on seeing obstacles that have gone. --enki-proximity fixed reads upstream's fixed "
            "sensor instead (docs/fidelity.md)")


def simulate_enki(ctrl, track: Track, robot: RobotProfile, *, seed: int = 0, start=None, laps: int | None = 10,
                  max_time: float = 600.0, config: SimConfig = SimConfig(), progress=None,
                  give_up_after: float | None = None, proximity: str = "enki") -> Run:
    """sim.engine.run.simulate's contract, with Enki as the world: the robot profile gives only the
    controller's side (wheel base and limit for the odometry, the sensor order and rate).
    ``proximity``: "enki", Enki's own sensors, or "fixed", upstream's fixed sensor (module doc)."""
    start = tuple(start if start is not None else track.start)
    config = for_robot(config, robot, ctrl.spec.rate)
    world = EnkiWorld(track, seed, proximity)
    world.place(*start)
    world.period(config)
    return control_loop(ctrl, world, track, robot, seed=seed, start=start, laps=laps, max_time=max_time,
                        config=config, progress=progress, give_up_after=give_up_after)


__all__ = ["simulate_enki", "EnkiWorld", "EnkiScene", "PROXIMITY_SOURCES", "fixed_proximity", "holds_proximity",
           "proximity_warning", "EnkiMissing", "available", "import_pyenki", "texture", "INSTALL"]
