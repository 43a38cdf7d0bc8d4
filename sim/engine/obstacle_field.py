"""The kinematic world's obstacles: what its proximity sensors read, and what stops the robot.

- **Readings.** The seven proximity sensors (sim/physics/proximity.py) see the track's obstacles
  and, with ``--walls``, the arena's walls at the raster's border. Their noise comes from a
  Generator of its own, seeded by the run's seed: drawing it from the world's would change the
  random stream, and so every run, of every machine that reads no proximity sensor.
- **Collisions.** A move that would put the robot's outline (Enki's Thymio2 hull) into an obstacle
  does not happen: the robot stays where it was, as a wall stops it. Each time a free robot is
  stopped so counts as one collision; the summary reports them.
- **Other robots.** In a scene (sim/engine/scene.py) each robot's field has the others as its
  ``peers``: their hulls, where they are now, are obstacles too, for the sensors and for the body.
"""
from __future__ import annotations

import numpy as np

from thymio_fsm.errors import UsageError

from sim.physics import proximity as P
from sim.world.obstacles import touches, with_walls

NOISE_STREAM = 29  # the proximity noise's Generator: seeded by (the run's seed, this)


class ObstacleField:
    def __init__(self, track, walls, seed: int, start):
        self.obstacles = getattr(track, "obstacles", None)
        seen = self.obstacles if self.obstacles is not None else P.Obstacles()
        if walls is not None:  # the track's extent: (x0, x1, y0, y1)
            x0, x1, y0, y1 = walls
            seen = with_walls(seen, (x0, y0, x1, y1))
        self.seen, self.seed = seen, seed
        self.peers = ()  # the other robots' worlds (their x, y, yaw), in a scene
        self.rng = None
        self.collisions, self.touching = 0, False
        self.moves, self.contacts = 0, []  # moves tried; the move (tick) at which each collision began
        # each obstacle's bounding disc (x, y, radius): a robot farther than its hull's radius from
        # every one touches none, and is not asked the exact question
        self._discs = _discs(self.obstacles) if self.obstacles is not None else np.zeros((0, 3))
        if self.obstacles is not None and touches(*start, self.obstacles):
            raise UsageError(f"the start ({start[0]:.3g}, {start[1]:.3g}) m puts the robot's body into an obstacle "
                             "of the track; start it clear of them")

    def noise(self) -> np.random.Generator:
        if self.rng is None:
            self.rng = np.random.default_rng((self.seed, NOISE_STREAM))
        return self.rng

    @property
    def stops(self) -> bool:
        """Whether anything can stop the robot: the track's obstacles, or other robots."""
        return self.obstacles is not None or bool(self.peers)

    def proximity(self, x: float, y: float, yaw: float) -> np.ndarray:
        return P.readings(x, y, yaw, with_robots(self.seen, self._peer_poses()), self.noise())[0]

    def _peer_poses(self) -> list:
        return [(p.x, p.y, p.yaw) for p in self.peers]

    def stop(self, before, after):
        """The pose after a move: ``after``, or ``before`` where ``after`` would touch an obstacle."""
        d = self._discs
        poses = self._peer_poses()
        if poses:
            d = np.vstack([d, [(x, y, P.HULL_RADIUS) for x, y, _ in poses]])
        near = bool(len(d)) and bool(np.any((d[:, 0] - after[0]) ** 2 + (d[:, 1] - after[1]) ** 2
                                            <= (d[:, 2] + P.HULL_RADIUS) ** 2))
        self.moves += 1
        if near and touches(*after, with_robots(self.obstacles or P.Obstacles(), poses)):
            if not self.touching:
                self.collisions += 1
                self.contacts.append(self.moves - 1)
            self.touching = True
            return before
        self.touching = False
        return after


def with_robots(obstacles: P.Obstacles, poses) -> P.Obstacles:
    """``obstacles`` and a Thymio's hull at each of ``poses`` (x, y, yaw), each bounded as Enki bounds
    a robot: by a disc round its axle, of its hull's farthest point (sim/physics/proximity.py)."""
    if not poses:
        return obstacles
    hulls = tuple(P.thymio_hull(*p) for p in poses)
    discs = obstacles.polygon_discs
    if discs is None:
        discs = tuple(tuple(d) for d in _discs(P.Obstacles(polygons=obstacles.polygons)))
    return P.Obstacles(obstacles.cylinders, obstacles.cylinder_heights, obstacles.polygons + hulls,
                       obstacles.polygon_heights + (P.HULL_HEIGHT,) * len(hulls), obstacles.walls,
                       tuple(discs) + tuple((x, y, P.HULL_RADIUS) for x, y, _ in poses))


def _discs(obstacles: P.Obstacles) -> np.ndarray:
    rows = [tuple(c) for c in obstacles.cylinders]
    for poly in obstacles.polygons:
        poly = np.asarray(poly, dtype=float)
        c = poly.mean(axis=0)
        rows.append((c[0], c[1], float(np.max(np.hypot(*(poly - c).T)))))
    return np.array(rows, dtype=float).reshape(-1, 3)


class ObstacleFleet:
    """Every robot of a batch (sim/engine/batch.py) in its own ObstacleField: each reads and is stopped
    as the single run of its seed and start is. Robots of a batch do not see each other."""

    def __init__(self, spec, track, seeds, starts, walls=None):
        from thymio_fsm.toolkit import PROXIMITY
        self.walls = walls
        self.columns = [(k, PROXIMITY.index(name)) for k, (name, kind) in enumerate(spec.inputs)
                        if kind == "proximity"]
        self.reads = bool(self.columns)
        self.stop = getattr(track, "obstacles", None) is not None
        self.fields = ([ObstacleField(track, walls, s, tuple(p)) for s, p in zip(seeds, starts)]
                       if self.reads or self.stop else [])
        self._at = np.array([k for k, _ in self.columns], dtype=int)
        self._of = np.array([i for _, i in self.columns], dtype=int)

    def read_into(self, ids, x, y, yaw, inputs) -> None:
        """Each running robot's (row i is robot ``ids[i]``) proximity readings into its inputs' row:
        the rays of all at once, then each robot's noise from its own Generator, in a single run's
        order (the numbers are the same: tests/sim/test_square_obstacles.py)."""
        value = P.responses(x, y, yaw, self.fields[0].seen)
        for i, j in enumerate(ids):
            inputs[i, self._at] = P.with_noise(value[i:i + 1], self.fields[j].noise())[0, self._of]

    def stop_all(self, ids, before, pose) -> np.ndarray:
        """Move back (in ``pose``, (3, robots)) every robot whose move would touch an obstacle; the
        rows moved back."""
        moved = []
        for i, j in enumerate(ids):
            after = (float(pose[0, i]), float(pose[1, i]), float(pose[2, i]))
            back = self.fields[j].stop(tuple(before[:, i]), after)
            if back is not after:
                pose[:, i] = before[:, i]
                moved.append(i)
        return np.array(moved, dtype=int)

    def collisions(self) -> np.ndarray:
        return np.array([f.collisions for f in self.fields], dtype=int)


__all__ = ["ObstacleField", "ObstacleFleet", "with_robots", "NOISE_STREAM"]
