"""``--sim enki``: the same machine, track and start in real Enki (Debian's python3-enki2).

The track becomes a PPM texture whose grey levels give the track's readings through Enki's
response (sim/physics/enki_sensor.py); the robot is ``pyenki.Thymio2``, ticked at the control rate over
physics steps. The controller sees Enki's readings and the odometry the simulator gives it
(commanded, as sim/engine/run.py); the lap judge sees Enki's true pose. Both of Enki's random streams
are seeded from the run's seed: the world's (wheel slip) and libc's ``rand`` (sensor noise).

Enki's world has walls at the texture's border, which this sim's floor does not: the texture
has the track's margin around it.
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

    def __init__(self, track: Track, seed: int):
        pyenki = import_pyenki()
        self.track = track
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

    def proximity(self) -> list[float]:
        """Enki's own seven proximity readings (prox.horizontal)."""
        return list(self.robot.proximitySensorValues)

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
            now = touches(*self.pose(), self.obstacles)
            self.collisions += int(now and not self.touching)
            self.touching = now


def simulate_enki(ctrl, track: Track, robot: RobotProfile, *, seed: int = 0, start=None, laps: int | None = 10,
                  max_time: float = 600.0, config: SimConfig = SimConfig(), progress=None,
                  give_up_after: float | None = None) -> Run:
    """sim.engine.run.simulate's contract, with Enki as the world: the robot profile gives only the
    controller's side (wheel base and limit for the odometry, the sensor order and rate)."""
    start = tuple(start if start is not None else track.start)
    config = for_robot(config, robot, ctrl.spec.rate)
    world = EnkiWorld(track, seed)
    world.place(*start)
    world.period(config)
    return control_loop(ctrl, world, track, robot, seed=seed, start=start, laps=laps, max_time=max_time,
                        config=config, progress=progress, give_up_after=give_up_after)


__all__ = ["simulate_enki", "EnkiWorld", "EnkiMissing", "available", "import_pyenki", "texture", "INSTALL"]
