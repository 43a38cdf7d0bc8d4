"""A batch's noise, held a few ticks at a time, is every robot's single-run stream exactly."""
from __future__ import annotations

import numpy as np
import pytest

from sim.noise import BLOCK, BatchNoise, TickNoise


@pytest.mark.parametrize("stamped", [False, True])
@pytest.mark.parametrize("budget", [1, 8 * 3 * 9 * 16, 10**9])
def test_batch_noise_is_each_robots_tick_noise(stamped, budget):
    seeds, sensors, steps = [0, 7, 123], 2, 3
    batch = BatchNoise(seeds, sensors, steps, stamped, budget)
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
