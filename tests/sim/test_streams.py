"""sim/_jit/streams.py draws exactly what numpy's Generator draws for the same PCG64 state."""
from __future__ import annotations

import numpy as np
import pytest

from sim._jit import streams

needs_numba = pytest.mark.skipif(streams.normals is None, reason="numba is not installed: sim/body/noise.py uses numpy")

SEEDS = [0, 1, 7, 123, 2**40 + 5, 987654321]


def _state(rng):
    s = rng.bit_generator.state["state"]
    return [s["state"] >> 64, s["state"] & (2**64 - 1), s["inc"] >> 64, s["inc"] & (2**64 - 1)]


def test_states_are_the_seeds_generators_and_round_trip():
    st = streams.states(SEEDS)
    for row, seed in zip(st, SEEDS):
        assert [int(v) for v in row] == _state(np.random.default_rng(seed))
        assert streams.generator(row).random() == np.random.default_rng(seed).random()


@needs_numba
def test_normals_are_numpys_ziggurat_including_its_tail():
    st = streams.states(SEEDS)
    out = np.empty((len(SEEDS), 400, 500))  # 200,000 a robot: the tail beyond r comes up ~50 times each
    streams.normals(st, out)
    for i, seed in enumerate(SEEDS):
        rng = np.random.default_rng(seed)
        want = rng.standard_normal((400, 500))
        assert np.array_equal(out[i], want), seed
        assert [int(v) for v in st[i]] == _state(rng), seed
    r = 3.6541528853610088  # the ziggurat's base-layer edge: beyond it, the tail branch drew the value
    assert (np.abs(out) > r).sum() > 100


@needs_numba
def test_uniforms_are_numpys_random_scaled_as_noise_does():
    st = streams.states(SEEDS)
    out = np.empty((len(SEEDS), 16, 20))
    streams.uniforms(st, out, 2.0, -1.0)
    for i, seed in enumerate(SEEDS):
        rng = np.random.default_rng(seed)
        want = rng.random((16, 20))
        want *= 2.0
        want -= 1.0
        assert np.array_equal(out[i], want), seed
        assert [int(v) for v in st[i]] == _state(rng), seed


@needs_numba
@pytest.mark.parametrize("normals, steps", [(0, 0), (512, 0), (0, 1), (512, 5120), (3, 2**40 + 3)])
def test_skip_is_drawing_normals_then_advancing(normals, steps):
    st = streams.states(SEEDS)
    streams.skip(st, normals, steps)
    for i, seed in enumerate(SEEDS):
        rng = np.random.default_rng(seed)
        rng.standard_normal(normals)
        rng.bit_generator.advance(steps)
        assert [int(v) for v in st[i]] == _state(rng), (seed, normals, steps)


@needs_numba
def test_streams_that_disagree_with_numpy_are_not_used(monkeypatch):
    """A numba whose tables or arithmetic differ from numpy's would give a batch robot other
    numbers than its single run: the check on first use turns the streams off, with a warning,
    and the batch's noise is drawn through the Generators."""
    from sim.body.noise import BatchNoise, TickNoise
    assert streams.usable() and streams._agrees()
    monkeypatch.setattr(streams, "_usable", None)
    monkeypatch.setattr(streams, "_agrees", lambda: False)
    with pytest.warns(RuntimeWarning, match="differ from numpy's Generator"):
        assert not streams.usable()
    batch = BatchNoise([4, 5], 2, 3)
    assert not batch.compiled
    batch.refill(0)
    g, u, _, _ = TickNoise(np.random.default_rng(5), 2, 3, False).tick()
    assert batch.g[1, 0].tolist() == g and batch.u[1, 0].tolist() == u
