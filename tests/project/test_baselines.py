"""The benchmarks' hand-written square_track baselines decide as the machine does, tick for tick,
so the ratios docs/benchmarks.md reports compare the same work (benchmarks/bench.py checks the
same before timing)."""
from __future__ import annotations

import sys

import numpy as np

from tests.support import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import baselines  # noqa: E402
import bench  # noqa: E402


def test_the_hand_vectorised_square_track_matches_the_numpy_backend_on_every_tick():
    segs = bench.record_sequence(3000)
    rates = bench.vector_pair_speed(segs, 500, 400)  # raises at the first difference, in either form
    from thymio_fsm.backends import jit
    assert set(rates) == {"array", "hand"} | ({"loop"} if jit.numba is not None else set())
    assert all(r > 0 for r in rates.values())


def test_the_hand_vectorised_square_track_visits_the_corner_states():
    segs = bench.record_sequence(3000)
    rows = [r for seg in segs for r in seg]
    hand = baselines.VectorPlain(bench.params(), 1)
    seen = set()
    for k, (t, a, b, x, y, yaw) in enumerate(rows):
        s, _, _ = hand.step(k * 0.1, np.array([[a, b]], dtype=float), np.array([[x, y, yaw]]))
        seen.add(baselines.STATES[s[0]])
    assert {"forward", "advance", "turn", "exit", "align", "leave"} <= seen, seen
