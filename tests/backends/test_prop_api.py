"""The library's entry points fuzzed with what a caller may hand them: ``load_batch`` with any size
and overrides, every backend's ``step`` and the batch's with any observation. Whatever they are
given, they answer or raise one of the library's errors (ThymioFSMError), which says what was
wrong: never another exception, and never a command that is not finite."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import thymio_fsm
from tests.support.budget import budget
from tests.support import MACHINES
from thymio_fsm import Observation
from thymio_fsm.errors import ThymioFSMError

MACHINE = str(MACHINES / "square_track.yaml")
SPEC = thymio_fsm.load_spec(MACHINE)

NUMBERS = st.one_of(st.integers(-10 ** 3, 10 ** 3), st.sampled_from([10 ** 400, -10 ** 400, 2 ** 63, True, False]),
                    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([np.float64(0.02), np.int64(3)]))
JUNK = st.one_of(NUMBERS, st.text(max_size=12), st.sampled_from(["0.02 m/s", "25 cm", "3 m", "fast", "", "20 deg"]),
                 st.none(), st.just({}), st.just(set()), st.just(b"0.02"), st.just(object()))
VALUE = st.one_of(JUNK, st.lists(JUNK, max_size=5), st.lists(NUMBERS, min_size=3, max_size=3),
                  st.sampled_from([np.zeros(3), np.zeros((3, 1)), np.array([True, False, True]),
                                   np.array(["0.01 m/s"] * 3), np.linspace(0.001, 0.2, 3)]))
NAMES = st.one_of(st.sampled_from(["exit_speed", "lane_width", "advance", "turn_angle", "blue", "edge_reading",
                                   "nope"]), st.text(max_size=6), st.integers(0, 3))


SIZED = st.lists(st.one_of(st.floats(-1, 1), NUMBERS, st.sampled_from(["0.02 m/s", "25 cm", "3 m"])),
                 min_size=3, max_size=3)  # one value per robot of a batch of 3: the common call, made wrong


def calls():
    """(n, overrides) for load_batch: mostly a batch of 3 with per-robot values, then any junk."""
    return st.tuples(st.one_of(st.just(3), st.integers(-2, 5), st.sampled_from([10 ** 12, True, 2.5, "3", None])),
                     st.one_of(st.dictionaries(NAMES, st.one_of(SIZED, SIZED.map(np.array), VALUE), max_size=3),
                               JUNK))


@settings(budget(ci=300, dev=1200, soak=5000), suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(args=calls())
def test_load_batch_answers_or_says_what_was_wrong(args):
    n, overrides = args
    try:
        batch = thymio_fsm.load_batch(MACHINE, n, overrides=overrides, kernel=False)
    except ThymioFSMError as exc:
        assert str(exc)
        return
    v, w = batch.step(0.0, np.full((batch.n, 2), 862.0), np.zeros((batch.n, 3)))
    assert np.isfinite(v).all() and np.isfinite(w).all()
    for name, value in batch.params.items():
        assert np.isfinite(np.asarray(value, dtype=float)).all(), name
        p = SPEC.params[name]
        assert (p.low is None or np.all(np.asarray(value) >= p.low)) and \
            (p.high is None or np.all(np.asarray(value) <= p.high)), name  # every robot's params in range


READING = st.one_of(st.integers(-5, 1030), st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([10 ** 400, True, "862", None, np.float32(862), np.int16(730)]))
GROUND = st.one_of(st.tuples(READING, READING), st.lists(READING, max_size=3),
                   st.dictionaries(st.sampled_from(["left", "right", "middle"]), READING, max_size=3),
                   st.sampled_from([np.zeros((2, 2)), np.array([862, 862]), np.array([862.0, np.nan]), "862,862"]),
                   JUNK)
POSE = st.one_of(st.tuples(NUMBERS, NUMBERS, NUMBERS), st.lists(NUMBERS, max_size=4),
                 st.sampled_from([np.zeros(3), np.zeros((3, 1)), (0.0, 0.0)]), JUNK)
TIME = st.one_of(NUMBERS, st.sampled_from([1e308, -1e308, 1.7e308]), st.text(max_size=4), st.none())


@pytest.mark.parametrize("backend", ["transitions", "compiled", "numpy"])
@settings(budget(ci=250, dev=1000, soak=5000), suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture], deadline=None)
@given(ticks=st.lists(st.tuples(TIME, GROUND, POSE), min_size=1, max_size=4))
def test_step_answers_or_names_the_bad_field(backend, ticks):
    ctrl = thymio_fsm.load(MACHINE, backend=backend)
    for t, ground, pose in ticks:
        try:
            cmd = ctrl.step(Observation(t, ground, pose))
        except ThymioFSMError as exc:
            assert str(exc)
            continue
        assert math.isfinite(cmd.v) and math.isfinite(cmd.w), cmd


@settings(budget(ci=250, dev=1000, soak=5000), suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(ticks=st.lists(st.tuples(TIME, st.one_of(st.sampled_from([np.full((3, 2), 862.0), np.zeros((3, 3)),
                                                                  np.full((3, 2), np.nan), np.full((2, 2), 862)]),
                                                 GROUND, st.lists(st.lists(READING, max_size=2), max_size=3)),
                                POSE), min_size=1, max_size=3))
def test_a_batch_step_answers_or_names_the_bad_field(ticks):
    batch = thymio_fsm.load_batch(MACHINE, 3, kernel=False)
    for t, ground, pose in ticks:
        pose = pose if np.shape(pose) == (3, 3) else np.zeros((3, 3)) if isinstance(pose, tuple) else pose
        try:
            v, w = batch.step(t, ground, pose)
        except ThymioFSMError as exc:
            assert str(exc)
            continue
        assert np.isfinite(v).all() and np.isfinite(w).all()
