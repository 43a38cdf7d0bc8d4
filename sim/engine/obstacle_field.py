"""The kinematic world's obstacles: what its proximity sensors read, and what stops the robot.

- **Readings.** The seven proximity sensors (sim/physics/proximity.py) see the track's obstacles
  and, with ``--walls``, the arena's walls at the raster's border. Their noise comes from a
  Generator of its own, seeded by the run's seed: drawing it from the world's would change the
  random stream, and so every run, of every machine that reads no proximity sensor.
- **Collisions.** A move that would put the robot's outline (Enki's Thymio2 hull) into an obstacle
  does not happen: the robot stays where it was, as a wall stops it. Each time a free robot is
  stopped so counts as one collision; the summary reports them.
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
        self.rng = None
        self.collisions, self.touching = 0, False
        if self.obstacles is not None and touches(*start, self.obstacles):
            raise UsageError(f"the start ({start[0]:.3g}, {start[1]:.3g}) m puts the robot's body into an obstacle "
                             "of the track; start it clear of them")

    def proximity(self, x: float, y: float, yaw: float) -> np.ndarray:
        if self.rng is None:
            self.rng = np.random.default_rng((self.seed, NOISE_STREAM))
        return P.readings(x, y, yaw, self.seen, self.rng)[0]

    def stop(self, before, after):
        """The pose after a move: ``after``, or ``before`` where ``after`` would touch an obstacle."""
        if touches(*after, self.obstacles):
            if not self.touching:
                self.collisions += 1
            self.touching = True
            return before
        self.touching = False
        return after


__all__ = ["ObstacleField", "NOISE_STREAM"]
