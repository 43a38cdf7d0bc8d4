"""The random draws of a run: one robot's stream (TickNoise) and a batch's many (BatchNoise).

A robot's stream is fixed by its seed alone: blocks of BLOCK ticks, each block drawn as a
Gaussian per ground sensor and tick, then two uniforms per physics step and tick, then (for
measured odometry) two Gaussians per physics step and tick, then (with odometry jitter) a
Gaussian per tick. A robot of a batch gets exactly the numbers a single run with its seed gets
(tests/sim/test_batch.py, tests/sim/test_noise.py).
"""
from __future__ import annotations

import numpy as np

from sim._jit import accel
from sim._jit import streams

BLOCK = 256  # ticks a block; part of every seed's stream, so changing it changes every trace
# The compiled draws' budget: a refill is written by one compiled pass and read by the next ticks'
# kernels, so held within a core's L2 cache it is read back from there, not from memory. At
# 10,000 robots, 16 ticks of draws (25 MiB) made a batch tick about 1.6x slower than one tick's
# (1.8 MiB) on the bench's machine.
COMPILED_BUDGET = 2 * 2**20


class TickNoise:
    """A robot's random draws, in blocks of whole ticks from its own Generator.

    Every tick takes one row of each block: a Gaussian per ground sensor, two uniforms (one per
    wheel) per physics step, and, for measured odometry, two Gaussians per physics step. The
    blocks are drawn in a fixed order, so the batch simulator, refilling every robot's blocks at
    the same ticks, gets exactly the numbers this one does for the same seed.
    """

    BLOCK = BLOCK

    def __init__(self, rng: np.random.Generator, sensors: int, steps: int, measured: bool, stamped: bool = False,
                 array_u: bool = False, array_g: bool = False):
        self.rng, self.sensors, self.steps, self.measured, self.stamped = rng, sensors, steps, measured, stamped
        # the wheel (sensor) draws as array rows, for a compiled kernel (sim/_jit/accel.py); else lists
        self.array_u, self.array_g = array_u, array_g
        self.k = self.BLOCK

    def draw_block(self):
        """(g, u, o, j) for BLOCK ticks; o and j are None when the robot has no use for them, and
        draw nothing then, so adding them changed no earlier seed's trace."""
        rng, B = self.rng, self.BLOCK
        g = rng.standard_normal((B, self.sensors))
        u = rng.uniform(-1.0, 1.0, (B, 2 * self.steps))
        o = rng.standard_normal((B, 2 * self.steps)) if self.measured else None
        j = rng.standard_normal(B) if self.stamped else None  # one odometry stamp per tick
        return g, u, o, j

    def tick(self):
        if self.k >= self.BLOCK:
            g, u, o, j = self.draw_block()
            self._g, self._u = (g if self.array_g else g.tolist()), (u if self.array_u else u.tolist())
            self._o = o.tolist() if o is not None else None
            self._j = j.tolist() if j is not None else None
            self.k = 0
        k = self.k
        self.k += 1
        return self._g[k], self._u[k], (self._o[k] if self._o is not None else None), \
            (self._j[k] if self._j is not None else 0.0)


class BatchNoise:
    """Every robot's TickNoise stream for a batch, held ``rows`` ticks at a time.

    Holding whole blocks for 10,000 robots took 410 MB (two uniforms per physics step, ten
    steps a tick at 10 Hz). Instead each robot keeps a cursor into each part of its block, and
    the batch holds ``rows`` ticks of every part: a power of two that divides BLOCK, chosen so
    the held draws fit in ``budget`` bytes. A uniform costs exactly one 64-bit output of the
    robot's PCG64, so the cursor into the next part is found by ``advance``; a Gaussian can
    cost more than one, so that part is drawn once (and dropped) to find where it ends.

    The buffers are robot-major, one contiguous row of draws per robot: ``g`` (robots, rows,
    sensors), ``u`` (robots, rows, 2 * steps), ``j`` (robots, rows) or None.

    With numba (``compiled``, the default when sim/_jit/accel.py's kernels are on), the streams and
    cursors are rows of PCG64 states that sim/_jit/streams.py draws from in one compiled pass per
    part: the same numbers as the Generators, without a Python call per robot.
    """

    def __init__(self, seeds, sensors: int, steps: int, stamped: bool = False, budget: int = 32 * 2**20,
                 compiled: bool | None = None):
        n = len(seeds)
        self.sensors, self.steps, self.stamped = sensors, steps, stamped
        self.compiled = (accel.enabled() and streams.usable()) if compiled is None else compiled
        if self.compiled:  # no call per robot to save by holding more: hold what stays in cache
            budget = min(budget, COMPILED_BUDGET)
        per_tick = 8 * n * (sensors + 2 * steps + (1 if stamped else 0))
        rows = BLOCK
        while rows > 1 and rows * per_tick > budget:
            rows //= 2
        self.rows = rows
        self.g = np.empty((n, rows, sensors))
        self.u = np.empty((n, rows, 2 * steps))
        self.j = np.empty((n, rows)) if stamped else None
        if self.compiled:  # each robot's stream and its cursors into the block, as PCG64 states
            self.main = streams.states(seeds)
            self.cg, self.cu = self.main.copy(), self.main.copy()
            self.cj = self.main.copy() if stamped else None
            return
        self.rngs = [np.random.default_rng(int(s)) for s in seeds]
        if rows < BLOCK:  # a cursor into each part of the block, per robot
            start = np.random.SeedSequence(0)  # any: a cursor's state is set before each use

            def cursor():
                return np.random.Generator(np.random.PCG64(start))
            self._cg = [cursor() for _ in range(n)]
            self._cu = [cursor() for _ in range(n)]
            self._cj = [cursor() for _ in range(n)] if stamped else None

    def keep(self, alive) -> None:
        """Hold on only to the robots where ``alive`` holds (sim/engine/batch.py drops finished robots)."""
        alive = np.asarray(alive, dtype=bool)
        self.g, self.u = self.g[alive], self.u[alive]
        if self.j is not None:
            self.j = self.j[alive]
        if self.compiled:
            self.main, self.cg, self.cu = self.main[alive], self.cg[alive], self.cu[alive]
            if self.cj is not None:
                self.cj = self.cj[alive]
            return
        rows = np.flatnonzero(alive)
        self.rngs = [self.rngs[i] for i in rows]
        if self.rows < BLOCK:
            self._cg = [self._cg[i] for i in rows]
            self._cu = [self._cu[i] for i in rows]
            if self._cj is not None:
                self._cj = [self._cj[i] for i in rows]

    def refill(self, k: int) -> None:
        """Draw the rows that start at tick ``k`` (a multiple of ``rows``) for every robot."""
        if self.compiled:
            self._compiled_rows(k)
            return
        if self.rows == BLOCK:
            self._whole_block()
        else:
            if k % BLOCK == 0:
                self._open_block()
            self._next_rows()
        self.u *= 2.0  # uniform(-1, 1) is -1 + 2 * random(): doubling is exact, the sum rounds as numpy's
        self.u -= 1.0

    def _compiled_rows(self, k: int) -> None:
        """refill through sim/_jit/streams.py: the cursors are set at a block's start as _open_block
        sets them, then each part's rows are drawn from its cursor."""
        n = len(self.main)
        if k % BLOCK == 0:
            skip = accel.kernel("skip", n)
            self.cg[:] = self.main
            skip(self.main, BLOCK * self.sensors, 0)  # past the Gaussians
            self.cu[:] = self.main
            skip(self.main, 0, 2 * BLOCK * self.steps)  # past the uniforms: one output each
            if self.cj is not None:
                self.cj[:] = self.main
                skip(self.main, BLOCK, 0)  # past the jitter draws: the next block's start
        normals = accel.kernel("normals", n)
        normals(self.cg, self.g)
        accel.kernel("uniforms", n)(self.cu, self.u, 2.0, -1.0)  # uniform(-1, 1), rounded as *= and -= round
        if self.j is not None:
            normals(self.cj, self.j)

    def _whole_block(self):
        g, u, j = self.g, self.u, self.j
        for i, rng in enumerate(self.rngs):
            rng.standard_normal(out=g[i])
            rng.random(out=u[i])
            if j is not None:
                rng.standard_normal(out=j[i])

    def _open_block(self):
        B, S, U = BLOCK, self.sensors, 2 * BLOCK * self.steps
        for i, rng in enumerate(self.rngs):
            bits = rng.bit_generator
            self._cg[i].bit_generator.state = bits.state
            rng.standard_normal(B * S)  # past the Gaussians, to where the uniforms begin
            self._cu[i].bit_generator.state = bits.state
            bits.advance(U)
            if self._cj is not None:
                self._cj[i].bit_generator.state = bits.state
                rng.standard_normal(B)  # past the jitter draws: rng now starts the next block

    def _next_rows(self):
        g, u, j = self.g, self.u, self.j
        for i in range(len(self.rngs)):
            self._cg[i].standard_normal(out=g[i])
            self._cu[i].random(out=u[i])
            if j is not None:
                self._cj[i].standard_normal(out=j[i])


__all__ = ["BLOCK", "COMPILED_BUDGET", "TickNoise", "BatchNoise"]
