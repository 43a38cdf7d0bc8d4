"""One path for every override (thymio_fsm/lang/overrides.py): a batch robot given per-robot
overrides has the params, and drives the commands, of the single controller loaded with that
robot's values, derived params included; every value is checked where it enters."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

import thymio_fsm
from tests.support.budget import budget
from thymio_fsm import DefinitionError, UsageError
from thymio_fsm.backends.numpy import BatchController
from thymio_fsm.lang.loader import loads_spec
from thymio_fsm.lang.overrides import per_robot
from thymio_fsm.errors import ThymioFSMError
from thymio_fsm.testing import machines, outcome

DERIVED = """
name: d
sensors: [left, right]
colours: {blue: 862, floor: 1023}
params:
  a: 0.02 m/s
  b: {value: a * 2, max: 0.1 m/s}
states:
  go:
    drive: {v: b, w: 0}
"""

# found by this property: p0=0.01 puts p3 below its min, and p4 = p3 * p2 was then evaluated on p3's
# NaN placeholder (a bare ValueError out of the loader)
FOUND_NAN = """params:
  p0: 0.1 m/s
  p1: 0.5 rad/s
  p2: 2
  p3: {value: "p0 * 0.5 + p0 * p2 / 10", min: 0.05 m/s}
  p4: "p3 * p2"
states:
  q0:
    drive: {v: "p4", w: "0.0"}
"""

VALUES = {"p0": st.sampled_from([0.01, 0.05, 0.1, 0.15, 0.3, "0.02 m/s", "4 cm/s", "3 m", -0.2, math.nan]),
          "p1": st.sampled_from([0.1, 0.5, 2.0, "20 deg/s", "1 m/s"]),
          "p2": st.sampled_from([0, 1, 2, 3.5, -1, True])}


def single_params(text, values: dict):
    """Robot i as a single controller would have it: its resolved params, or the error's type."""
    try:
        spec = loads_spec(text, overrides=values)
    except DefinitionError:
        return None
    return {k: p.value for k, p in spec.params.items()}


@budget(ci=50, dev=300, soak=3000)
@given(text=machines(), data=st.data())
def test_a_batch_robot_has_the_params_of_its_single_controller(text, data):
    spec = loads_spec(text)
    n = data.draw(st.integers(1, 3), label="robots")
    names = data.draw(st.lists(st.sampled_from(sorted(VALUES)), min_size=1, max_size=3, unique=True))
    overrides = {k: data.draw(st.lists(VALUES[k], min_size=n, max_size=n), label=k) for k in names}
    singles = [single_params(text, {k: v[i] for k, v in overrides.items()}) for i in range(n)]
    if any(s is None for s in singles):
        with pytest.raises(UsageError, match=r"robot \d"):
            per_robot(spec, n, overrides)
        return
    got = per_robot(spec, n, overrides)
    for i, want in enumerate(singles):
        for k, value in want.items():
            have = np.broadcast_to(got[k], (n,))[i]
            assert have == value, (k, i, have, value)
    # and the batch drives what the singles drive (the compiled numbers are the plan's, to 1e-12)
    batch = BatchController(spec, n, overrides, kernel=False)
    obs = thymio_fsm.Observation(0.0, (862,) * len(spec.sensors), (0.0, 0.0, 0.0), (0,) * len(spec.inputs))
    singles = [outcome(thymio_fsm.loads(text, overrides={k: vals[i] for k, vals in overrides.items()}), obs)
               for i in range(n)]
    try:
        v, w = batch.step(0.0, np.full((n, len(spec.sensors)), 862.0), np.zeros((n, 3)),
                          np.zeros((n, len(spec.inputs))) if spec.inputs else None)
    except ThymioFSMError:  # a drive computed NaN: a single controller refuses the same tick
        assert any(s[0] == "raised" for s in singles), singles
        return
    for i, s in enumerate(singles):
        assert s[0] == batch.state_names()[i] and abs(s[2] - v[i]) <= 1e-12 and abs(s[3] - w[i]) <= 1e-12, \
            (i, s, v[i], w[i])


def test_found_a_derived_param_out_of_range_stops_those_derived_from_it():
    # the property's counterexample (an @example cannot hold st.data(), so it is kept as its own test)
    with pytest.raises(DefinitionError, match=r"param 'p3' = .* is outside its range") as info:
        loads_spec(FOUND_NAN, overrides={"p0": 0.01})
    assert len(info.value.problems) == 1  # p4 is skipped, not a second (NaN) error


def test_the_issue_s_case_a_derived_param_follows_each_robot(machine_file):
    path = machine_file(DERIVED)
    batch = thymio_fsm.load_batch(path, 2, overrides={"a": [0.02, 0.03]})
    v, _ = batch.step(0.0, np.full((2, 2), 862.0), np.zeros((2, 3)))
    assert v.tolist() == [0.04, 0.06]  # was [0.04, 0.04]: b kept robot 0's value for every robot


def test_a_derived_param_out_of_its_range_for_one_robot_names_that_robot(machine_file):
    path = machine_file(DERIVED)
    with pytest.raises(UsageError, match=r"robot 2 \(a=0.06\): param 'b' = a \* 2 = 0.12 is outside its range"):
        thymio_fsm.load_batch(path, 3, overrides={"a": [0.02, 0.03, 0.06]})


@pytest.mark.parametrize("overrides, fragment", [
    ({"a": [0.02, 0.03, 0.04]}, "must be one value or 2 values (one per robot), got 3"),
    ({"a": [True, False]}, "a bool is not a number"),
    ({"a": np.array([True, False])}, "a bool is not a number"),
    ({"a": ["0.02 m/s", "3 m"]}, "robot 1: override a='3 m': 'a' is a speed (m/s), not a length (m)"),
    ({"zz": 1}, "unknown param"),
    ({"a": [10 ** 400, 1]}, "too large for a number"),
    ({"a": "nan"}, "expected a finite number"),
    ({"a": [0.01, math.inf]}, "robot 1"),
    ({"a": np.zeros((2, 2))}, "one value per robot (a flat sequence)"),
    ({"blue": [800, 900]}, "share their colour table"),
    ({"a": {"x": 1}}, "must be one value or a sequence"),
    ({"a": [[1], [2]]}, "a flat sequence"),
    ("a=1", "must be a mapping"),
])
def test_bad_batch_overrides_are_usage_errors(machine_file, overrides, fragment):
    with pytest.raises(UsageError) as info:
        thymio_fsm.load_batch(machine_file(DERIVED), 2, overrides=overrides)
    assert fragment in str(info.value)


@pytest.mark.parametrize("n", [0, -1, True, 2.0, 10 ** 12, "3"])
def test_a_batch_size_is_bounded_before_anything_is_allocated(machine_file, n):
    with pytest.raises(UsageError, match="a whole number from 1 to 1,000,000"):
        thymio_fsm.load_batch(machine_file(DERIVED), n)


@pytest.mark.parametrize("overrides, fragment", [
    ({"blue": 1023}, "colours 'blue' and 'floor' have the same reading 1023 (overridden by blue=1023)"),
    ({"blue": True}, "colour 'blue' takes a reading, a whole number 0..1023"),
    ({"blue": 10 ** 400}, "colour 'blue' takes a reading"),
    ({"a": 10 ** 400}, "an integer of 401 digits is too large for a number"),
])
def test_colour_and_number_overrides_get_the_checks_a_file_gets(overrides, fragment):
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.loads(DERIVED, "d.yaml", overrides=overrides)
    assert fragment in str(info.value)
