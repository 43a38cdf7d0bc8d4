"""A batch's noise, held a few ticks at a time, is every robot's single-run stream exactly."""
from __future__ import annotations

import numpy as np
import pytest

from sim._jit import streams
from sim.body.noise import BLOCK, BatchNoise, TickNoise

DRAWS = [pytest.param(False, id="generators"),
         pytest.param(True, id="compiled", marks=pytest.mark.skipif(streams.normals is None, reason="needs numba"))]


@pytest.mark.parametrize("compiled", DRAWS)
@pytest.mark.parametrize("stamped", [False, True])
@pytest.mark.parametrize("budget", [1, 8 * 3 * 9 * 16, 10**9])
def test_batch_noise_is_each_robots_tick_noise(stamped, budget, compiled):
    seeds, sensors, steps = [0, 7, 123], 2, 3
    batch = BatchNoise(seeds, sensors, steps, stamped, budget, compiled=compiled)
    assert batch.rows in ({1: 1, 8 * 3 * 9 * 16: 16, 10**9: BLOCK}[budget],), batch.rows
    singles = [TickNoise(np.random.default_rng(s), sensors, steps, False, stamped) for s in seeds]
    ticks = 2 * BLOCK + 40  # into a third block, across block and row boundaries
    for k in range(ticks):
        r = k % batch.rows
        if r == 0:
            batch.refill(k)
        for i, one in enumerate(singles):
            g, u, _, j = one.tick()
            assert batch.g[i, r].tolist() == g, (k, i)
            assert batch.u[i, r].tolist() == u, (k, i)
            if stamped:
                assert batch.j[i, r] == j, (k, i)
    assert batch.j is None or batch.j.shape == (3, batch.rows)


@pytest.mark.parametrize("compiled", DRAWS)
def test_a_robot_dropped_from_the_batch_leaves_the_others_streams_as_they_were(compiled):
    seeds = [3, 4, 5, 6]
    batch = BatchNoise(seeds, 2, 2, True, 8 * 4 * 7 * 4, compiled=compiled)
    singles = [TickNoise(np.random.default_rng(s), 2, 2, False, True) for s in seeds]
    alive = list(range(4))
    for k in range(BLOCK + 12):
        if k == 9:  # mid-rows and mid-block: robots 0 and 2 leave
            batch.keep(np.array([False, True, False, True]))
            alive = [1, 3]
        r = k % batch.rows
        if r == 0:
            batch.refill(k)
        for row, i in enumerate(alive):
            g, u, _, j = singles[i].tick()
            assert (batch.g[row, r].tolist(), batch.u[row, r].tolist(), batch.j[row, r]) == (g, u, j), (k, i)
        for i in set(range(4)) - set(alive):
            singles[i].tick()
