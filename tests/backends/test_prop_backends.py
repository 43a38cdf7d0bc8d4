"""The three backends are one machine: same states, same transitions, same commands (to 1e-12).

transitions is the reference; compiled is generated straight-line Python; numpy ticks robots as
arrays. Checked on random sensor traces for random and shipped machines, and on whole runs.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, strategies as st

import thymio_fsm
from thymio_fsm.backends.compiled import CompiledController
from thymio_fsm.backends.numpy import BatchController, NumpyController
from thymio_fsm.testing import outcome, same
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.judge.strategies import start_poses
from sim.world.track import load_track
from tests.support.budget import budget
from tests.support.machines import SHIPPED, random_runs, shipped_runs
from tests.support import MACHINES

TRACK = load_track("square")


def check(spec, trace):
    ctrls = [thymio_fsm.Controller(spec), CompiledController(spec), NumpyController(spec)]
    for k, obs in enumerate(trace):
        outs = [outcome(c, obs) for c in ctrls]
        assert same(outs[0], outs[1]) and same(outs[0], outs[2]), f"tick {k}: {outs}"
        if outs[0][0] == "raised":
            return
    assert ctrls[0].coverage == ctrls[1].coverage == ctrls[2].coverage


@budget(ci=70, dev=500, soak=5000)
@given(st.one_of(random_runs(length=80), shipped_runs(length=250)))
def test_backends_agree_on_random_and_shipped_machines(run):
    check(*run)


@pytest.mark.conformance  # 13 s of whole runs: in the conformance run (CI), out of the default one
@budget(ci=6, dev=40, soak=500)
@given(st.sampled_from(sorted(SHIPPED)), start_poses(TRACK, where="near_track", heading="any"),
       st.integers(0, 10**6))
def test_backends_agree_on_whole_simulated_runs(name, start, seed):
    spec = SHIPPED[name]
    robot = load_robot("thymio2")
    runs = [simulate(c, TRACK, robot, seed=seed, start=start, laps=2, max_time=150)
            for c in (thymio_fsm.Controller(spec), CompiledController(spec), NumpyController(spec))]
    for r in runs[1:]:
        assert r.trace.state == runs[0].trace.state
        np.testing.assert_allclose(r.trace.v, runs[0].trace.v, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.trace.w, runs[0].trace.w, rtol=0, atol=1e-12)


def test_a_batch_is_its_robots_side_by_side():
    """N robots in one BatchController equal N scalar controllers, per-robot params included."""
    spec = SHIPPED["square_track.yaml"]
    rng = np.random.default_rng(0)
    n, ticks = 5, 400
    speeds = [0.005, 0.01, 0.02, 0.05, 0.1]
    batch = BatchController(spec, n, {"exit_speed": speeds})
    scalars = [thymio_fsm.load(MACHINES / "square_track.yaml", {"exit_speed": s}) for s in speeds]
    colours = np.array([862, 730, 1023, 800])
    ground = colours[rng.integers(0, 4, size=(ticks // 8 + 1, n, 2))].repeat(8, axis=0)
    pose = np.cumsum(rng.normal(0, 0.02, size=(ticks, n, 3)), axis=0)
    for k in range(ticks):
        v, w = batch.step(k * 0.1, ground[k], pose[k])
        for i, c in enumerate(scalars):
            cmd = c.step(thymio_fsm.Observation(k * 0.1, tuple(int(g) for g in ground[k, i]), tuple(pose[k, i])))
            assert batch.state_names()[i] == cmd.state, (k, i)
            assert abs(v[i] - cmd.v) <= 1e-12 and abs(w[i] - cmd.w) <= 1e-12, (k, i)


def test_compiled_source_is_inspectable_and_has_no_user_text():
    src = CompiledController(SHIPPED["square_track.yaml"]).source
    assert src.startswith("def step(self, obs):")
    assert "import" not in src and "eval" not in src and "__" not in src


def test_batch_rejects_out_of_range_per_robot_params():
    with pytest.raises(ValueError, match="documented range"):
        BatchController(SHIPPED["square_track.yaml"], 2, {"exit_speed": [0.01, 9.0]})


FIRES_INTO_A_FAULT = """\
on_bad_input: stop
states:
  q0:
    drive: {v: "1 / (raw(left) - 862)", w: 0}
    transitions: [{to: q0, when: "left == blue"}]
"""


@pytest.mark.parametrize("text", [FIRES_INTO_A_FAULT])
def test_counterexample_a_transition_into_a_faulting_drive_counts_in_every_backend(text):
    """Found by the backends-agree property on random machines: the compiled and numpy backends skipped the
    coverage count of a transition whose new state's drive was non-finite. It fired, so it counts."""
    spec = thymio_fsm.loads_spec(text)
    obs = [thymio_fsm.Observation(k * 0.1, (862, 862), (0.0, 0.0, 0.0)) for k in range(3)]
    check(spec, obs)
    c = CompiledController(spec)
    assert [c.step(o).fault is not None for o in obs] == [True, True, True]
    assert c.coverage["q0->q0"] == 3
