"""Issue 11, the drift between backends found so far, each fixed once and checked on every backend."""
from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

import thymio_fsm
from thymio_fsm import DefinitionError, Observation, ObservationError
from tests.support import MACHINES

SQUARE = str(MACHINES / "square_track.yaml")
BACKENDS = thymio_fsm.BACKENDS


@pytest.mark.parametrize("text, line_col, fragment", [
    ("states: {s: {transitions: [{to: s, when: 0.5}]}}", (1, 42), "a guard must be a condition"),
    ("states: {s: {transitions: [{to: s, when: 1}]}}", (1, 42), "a guard must be a condition"),
    ("states: {s: {drive: {v: true, w: false}, terminal: true}}", (1, 25), "full speed"),
])
def test_guards_are_conditions_and_drives_are_numbers(text, line_col, fragment):
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.loads_spec(text)
    p = next(p for p in info.value.problems if fragment in p.message)
    assert (p.loc.line, p.loc.col) == line_col


BAD = [Observation(0.0, None, (0.0, 0.0, 0.0)), Observation(0.0, 862, (0.0, 0.0, 0.0)),
       Observation(0.0, (862, 862), None), Observation(0.0, "862,862", (0.0, 0.0, 0.0)),
       Observation(0.0, (862, 862), "0,0,0"), Observation(math.nan, (862, 862), (0.0, 0.0, 0.0)),
       {"t": 0.0, "ground": (862, 862), "pose": (0.0, 0.0, 0.0)}, None]  # not Observations at all


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("obs", BAD, ids=["ground-none", "ground-scalar", "pose-none", "ground-str", "pose-str",
                                          "t-nan", "a-dict", "none"])
def test_a_malformed_observation_is_an_observation_error_on_every_backend(backend, obs, tmp_path):
    with pytest.raises(ObservationError) as info:
        thymio_fsm.load(SQUARE, backend=backend).step(obs)
    assert info.value.field in ("ground", "pose", "t", "observation")
    stop = tmp_path / "stop.yaml"
    stop.write_text(f"extends: {SQUARE}\non_bad_input: stop\n")
    cmd = thymio_fsm.load(stop, backend=backend).step(obs)
    assert (cmd.v, cmd.w) == (0.0, 0.0) and cmd.fault and info.value.field in cmd.fault


def test_the_batch_names_the_field_and_stops_only_the_bad_robots(tmp_path):
    batch = thymio_fsm.load_batch(SQUARE, 3)
    ground = np.array([[862, 862], [862, 2000], [862, 862]])
    with pytest.raises(ObservationError, match=r"robots \[1\]") as info:
        batch.step(0.0, ground, np.zeros((3, 3)))
    assert info.value.field == "ground"
    batch.step(1.0, np.full((3, 2), 862), np.zeros((3, 3)))
    with pytest.raises(ObservationError, match="went backwards"):
        batch.step(0.5, np.full((3, 2), 862), np.zeros((3, 3)))
    stop = tmp_path / "stop.yaml"
    stop.write_text(f"extends: {SQUARE}\non_bad_input: stop\n")
    batch = thymio_fsm.load_batch(stop, 3)
    v, w = batch.step(0.0, ground, np.zeros((3, 3)))
    assert v[1] == 0.0 and w[1] == 0.0 and v[0] > 0 and v[2] > 0
    assert batch.state_names() == ["forward", "look_around", "forward"], "the bad robot keeps its state"
    assert batch.faults and batch.faults[0][0] == 1


def drive(ctrl, ticks, start=0):
    out = []
    for k in range(start, start + ticks):
        left = 730 if 20 <= k < 40 else 862
        out.append(ctrl.step(Observation(0.1 * k, (left, 862), (0.01 * k, 0.0, 0.0))))
    return out


def test_reload_works_on_every_backend_and_they_agree_after_it():
    runs = {}
    for backend in BACKENDS:
        ctrl = thymio_fsm.load(SQUARE, backend=backend)
        before = drive(ctrl, 30)
        state = ctrl.reload(str(MACHINES / "fast_exit.yaml"))
        runs[backend] = (state, [(c.state, c.fired, c.v, c.w) for c in before + drive(ctrl, 40, start=30)])
    ref = runs["transitions"]
    for backend, got in runs.items():
        assert got[0] == ref[0], backend
        assert got[1] == ref[1], backend


def test_a_bounded_param_keeps_its_bounds_in_a_variant(tmp_path):
    child = tmp_path / "child.yaml"
    child.write_text(f"extends: {SQUARE}\nparams:\n  exit_speed: 0.02 m/s\n")
    spec = thymio_fsm.load_spec(child)
    assert spec.params["exit_speed"].value == 0.02 and spec.params["exit_speed"].high == pytest.approx(0.166)
    with pytest.raises(DefinitionError, match="documented range"):
        thymio_fsm.load_spec(child, overrides={"exit_speed": 5})
    restated = tmp_path / "restated.yaml"
    restated.write_text(f"extends: {SQUARE}\nparams:\n  exit_speed: {{value: 0.5 m/s, max: 1 m/s}}\n")
    assert thymio_fsm.load_spec(restated).params["exit_speed"].high == 1.0


def test_one_action_order_on_every_backend():
    """do, then on_exit, then on_enter: the order transitions runs before, exit and enter callbacks in."""
    from thymio_fsm.backends.compiled import source_of
    from thymio_fsm.backends.numpy import BatchController
    spec = thymio_fsm.loads_spec(textwrap.dedent("""
        params: {per_s: 1 s}
        snapshots: [by_do, by_exit]
        states:
          a:
            on_exit: [snapshot by_exit]
            transitions: [{to: b, when: left == red, do: [snapshot by_do]}]
          b:
            transitions: [{to: a, when: left == blue}]
            drive: {v: (by_do.x + by_exit.x) / per_s, w: 0}
        """))
    compiled = source_of(spec)
    assert compiled.index("snap[0] = ") < compiled.index("snap[1] = "), "compiled: do before on_exit"
    numpy_src = BatchController(spec, 1).source
    assert numpy_src.index("SNAP[0]") < numpy_src.index("SNAP[1]"), "numpy: do before on_exit"
    ctrl = thymio_fsm.Controller(spec)
    trig = ctrl.machine.get_transitions("tick", "a", "b")[0]
    assert trig.before and ctrl.machine.get_state("a").on_exit, "transitions runs before, then exit"


def test_batch_and_single_count_the_same_corner_exits():
    from sim.engine.batch import simulate_batch
    from sim.world.robot import load_robot
    from sim.engine.run import simulate
    from sim.studies.stress import corner_stats
    from sim.world.track import load_track
    track, robot = load_track("square"), load_robot("thymio2")
    spec = thymio_fsm.load_spec(SQUARE)
    one = simulate(thymio_fsm.Controller(spec), track, robot, seed=3, laps=2, max_time=400)
    batch = simulate_batch(spec, track, robot, seeds=[3], laps=2, max_time=400)
    stats = corner_stats(one.trace, math.pi / 2, spec)
    assert stats["exit_error"] == pytest.approx(batch.exit_error[0]) and len(stats["exit_error"]) >= 8
    assert stats["overshoot"] == pytest.approx(batch.overshoot[0]) and len(stats["overshoot"]) >= 8


def test_corner_events_come_from_the_state_tags_not_their_names():
    from sim.judge.metrics import corner_events
    spec = thymio_fsm.loads_spec(textwrap.dedent("""
        states:
          cruise: {tags: [lane], transitions: [{to: spin, when: left == red}]}
          spin: {tags: [corner, turn], transitions: [{to: creep, when: turned(mark) > 1.5}]}
          creep: {tags: [corner], transitions: [{to: cruise, when: left == blue}]}
        snapshots: [mark]
        """))
    ev = corner_events(spec)
    assert ev["cruise->spin"] == (True, False, False) and ev["spin->creep"] == (False, True, False)
    assert ev["creep->cruise"] == (False, False, True)


def test_one_function_table_feeds_the_parser_the_translators_the_strategies_and_the_docs():
    from thymio_fsm.lang import expr as E
    from thymio_fsm.lang import functions as F
    from thymio_fsm import testing
    from tests.support import ROOT
    assert set(E.FUNCTIONS) == set(F.TABLE) | set(F.SPECIAL)
    drawn = {n for d in testing.DIMENSIONS for *_, names in testing._calls(d) for n in names}
    assert drawn == set(F.TABLE), "every function is fuzzed"
    doc = (ROOT / "docs" / "language.md").read_text()
    for name in (*F.TABLE, *F.SPECIAL):
        assert f"`{name}(" in doc, f"docs/language.md does not list {name}()"
    rules = {line.split("|")[1].strip(" `"): line for line in doc.splitlines() if line.startswith("| `")}
    for rule in F.RULES.values():
        assert rule.name in rules and rule.doc in rules[rule.name], f"docs/language.md lacks unit rule {rule.name}"
        for fn in (f for f in F.TABLE.values() if f.dims == rule.name):
            assert f"`{fn.name}`" in rules[rule.name], f"docs/language.md's {rule.name} row does not name {fn.name}"
    import thymio_fsm.lang.codegen as C
    import thymio_fsm.backends.numpy as N
    for name in F.TABLE:
        assert C.HELPERS[F.helper(name)] is F.TABLE[name].scalar and N.NP_HELPERS[F.helper(name)] is F.TABLE[name].vector


def test_a_function_whose_numpy_form_parts_from_its_scalar_form_fails_loudly():
    from thymio_fsm.lang import functions as F
    broken = F.TABLE["cos"]._replace(name="cos7", vector=lambda a: a * 0.0 + 7.0)
    with pytest.raises(RuntimeError, match="'cos7' has a numpy form giving \\[7. 7.\\] where the scalar form gives"):
        F.add(broken)
    assert "cos7" not in F.TABLE


def test_an_outside_backend_registers_by_name_and_a_wrong_one_fails_conformance():
    from thymio_fsm.backends.transitions import Controller
    from thymio_fsm.testing import conformance
    thymio_fsm.register_backend("shadow", "thymio_fsm.backends.transitions:Controller")
    try:
        assert isinstance(thymio_fsm.load(SQUARE, backend="shadow"), Controller)

        # an outside backend that computes its commands in float32 (rounding to 2 decimals, as
        # this test first did, left the drawn machines' round speeds like 0.05 unchanged: on some
        # machines' draws no example told it apart)
        class Sloppy(Controller):
            def step(self, obs):
                import numpy as np
                c = super().step(obs)
                return c._replace(v=float(np.float32(c.v)), w=float(np.float32(c.w)))
        with pytest.raises(AssertionError, match="tick"):
            conformance(Sloppy, examples=50, shrink=False)
    finally:
        thymio_fsm.unregister_backend("shadow")
    assert "shadow" not in thymio_fsm.BACKENDS
    with pytest.raises(thymio_fsm.UsageError):
        thymio_fsm.register_backend("bad", "no-colon")


def test_an_angle_given_as_a_plain_number_is_explained_in_both_units():
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.load_spec(SQUARE, overrides={"turn_angle": "100"})
    assert "100 rad = 5730 deg, write 100deg for degrees; the range is 45..135 deg" in str(info.value)
    assert thymio_fsm.load_spec(SQUARE, overrides={"turn_angle": "100deg"}).params["turn_angle"].value == \
        pytest.approx(math.radians(100))
