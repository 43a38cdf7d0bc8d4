"""The proximity sensors' model (sim/physics/proximity.py) against real Enki: the same seven
readings at random poses near a wall, a box, a cylinder and another Thymio.

Used by tests/sim/test_proximity.py (-m fidelity) and by benchmarks/enki_fidelity.py, which puts
the table in docs/fidelity.md. Needs Debian's python3-enki2 (sim.engine.enki.import_pyenki).
"""
from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from sim.physics import proximity as P

SCENES = ("wall", "box", "cylinder", "robot")
OTHER_YAW = 0.7  # the other Thymio's heading
BOX = (0.12, 0.06, 0.5)  # m, m, rad: the box's length, width and heading, at (0.5, 0.5), 10 cm tall
CYLINDER = 0.04  # m: its radius, at (0.5, 0.5), 10 cm tall


@dataclass(frozen=True)
class SceneResult:
    scene: str
    poses: int
    worst: float  # the largest |model - Enki| of any reading, counts
    mean_abs: float  # the mean |model - Enki| over the readings that saw something in either
    seen: int  # readings above 100 in Enki: how many saw the obstacle
    failures: tuple  # (pose, model, Enki) where a reading differs by more than the bound


def poses(rng: np.random.Generator, n: int, scene: str) -> list:
    """Poses (cm, rad) in Enki's frame whose sensors reach the obstacle, facing anywhere."""
    out = []
    for _ in range(n):
        a = rng.uniform(-math.pi, math.pi)
        if scene == "wall":  # near the bottom wall (y = 0) of a 100 x 100 cm arena
            out.append((rng.uniform(20, 80), rng.uniform(6.5, 20), a))
        else:  # round the obstacle at (50, 50), outside it (a robot's outline is 8 cm from its axle at most)
            inner = {"box": 11.5, "cylinder": 9.5, "robot": 14.5}[scene]
            r, b = rng.uniform(inner, 26), rng.uniform(-math.pi, math.pi)
            out.append((50 + r * math.cos(b), 50 + r * math.sin(b), a))
    return out


def enki_readings(pyenki, scene: str, pose) -> tuple:
    """Enki's pose after one 10 ms step (cm, rad), and its seven readings."""
    world = pyenki.World(100.0, 100.0) if scene == "wall" else pyenki.World()
    grey = pyenki.Color(0.5, 0.5, 0.5)
    if scene == "box":
        obj = pyenki.RectangularObject(BOX[0] * 100, BOX[1] * 100, 10.0, 1e6, grey)
        obj.pos, obj.angle = (50.0, 50.0), BOX[2]
        world.addObject(obj)
    elif scene == "cylinder":
        obj = pyenki.CircularObject(CYLINDER * 100, 10.0, 1e6, grey)
        obj.pos = (50.0, 50.0)
        world.addObject(obj)
    elif scene == "robot":
        other = pyenki.Thymio2()
        other.pos, other.angle = (50.0, 50.0), OTHER_YAW
        world.addObject(other)
    robot = pyenki.Thymio2()
    robot.pos, robot.angle = pose[:2], pose[2]
    world.addObject(robot)
    world.step(0.01, 1)
    x, y = robot.pos
    return (x, y, robot.angle), np.array(list(robot.proximitySensorValues))


def model_obstacles(scene: str) -> P.Obstacles:
    """The same scene for the model, in metres."""
    if scene == "wall":
        return P.Obstacles(walls=(0.0, 0.0, 1.0, 1.0))
    if scene == "box":
        return P.Obstacles(polygons=(P.box(0.5, 0.5, *BOX),), polygon_heights=(0.10,))
    if scene == "robot":
        return P.Obstacles(polygons=(P.thymio_hull(0.5, 0.5, OTHER_YAW),), polygon_heights=(P.HULL_HEIGHT,),
                           polygon_discs=((0.5, 0.5, P.HULL_RADIUS),))
    return P.Obstacles(cylinders=np.array([(0.5, 0.5, CYLINDER)]), cylinder_heights=np.array([0.10]))


def compare(pyenki, scene: str, n: int = 50, seed: int | None = None, bound: float = 5 * P.NOISE_SD) -> SceneResult:
    """The model and Enki at ``n`` random poses of one scene (seeded per scene unless given)."""
    seed = SCENES.index(scene) + 1 if seed is None else seed
    rng = np.random.default_rng(seed)
    ctypes.CDLL(None).srand(ctypes.c_uint(seed))  # Enki's noise comes from rand(): the same table every time
    obstacles = model_obstacles(scene)
    worst, diffs, seen, failures = 0.0, [], 0, []
    for pose in poses(rng, n, scene):
        (x, y, a), enki = enki_readings(pyenki, scene, pose)
        ours = P.readings(x / 100.0, y / 100.0, a, obstacles)[0]
        d = np.abs(ours - enki)
        worst = max(worst, float(d.max()))
        diffs += d[(enki > 100) | (ours > 100)].tolist()
        seen += int(np.sum(enki > 100))
        if np.any(d > bound):
            failures.append((pose, ours.round(1).tolist(), enki.round(1).tolist()))
    return SceneResult(scene, n, worst, float(np.mean(diffs)) if diffs else 0.0, seen, tuple(failures))


def table(results) -> str:
    rows = ["| scene | poses | readings that saw it (Enki > 100) | mean difference where seen | worst difference | "
            "beyond 5 sigma (14.4) |", "|---|---|---|---|---|---|"]
    for r in results:
        rows.append(f"| {r.scene} | {r.poses} | {r.seen} | {r.mean_abs:.2f} | {r.worst:.2f} | {len(r.failures)} |")
    return "\n".join(rows)


def section(pyenki, n: int = 50) -> str:
    """docs/fidelity.md's section on the proximity sensors."""
    results = [compare(pyenki, s, n) for s in SCENES]
    return "\n".join([
        "## Proximity sensors", "",
        f"The seven horizontal proximity readings of sim/physics/proximity.py against Enki's Thymio2 at {n} random",
        "poses per scene, each facing anywhere with its sensors in reach: near the arena's wall, a box",
        "(12 x 6 cm), a cylinder (4 cm radius) and another Thymio (sim/studies/proximity_fidelity.py). The model",
        "is noise-free here; Enki adds Gaussian noise of sigma 2.87 counts to each reading, so a difference of",
        "about 3 sigma (8.6) is the largest that noise alone gives over 350 readings. Differences are in counts,",
        "of readings up to 4,505.", "",
        table(results), ""])


__all__ = ["SCENES", "SceneResult", "poses", "enki_readings", "model_obstacles", "compare", "table", "section"]
