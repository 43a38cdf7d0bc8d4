"""docs/architecture.md's recipes, each followed from outside the package: a plugin module written
to a temporary folder adds a function, a unit rule, a sensor footprint or a backend, and the
package's own suites (the parser, the three backends, the strategies, the kernel, both
simulators, the conformance suite) pick it up with no file of the package touched. Each is taken
out again after, since the package's own checks go over the tables. (The track kind's recipe is
tests/sim/test_track_kind_plugin.py.)"""
from __future__ import annotations

import importlib
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings

import thymio_fsm
from thymio_fsm import testing
from thymio_fsm.errors import DefinitionError
from thymio_fsm.lang import functions as F
from thymio_fsm.runtime import Observation

FUNCTION = '''
import math
from thymio_fsm.lang.functions import NUM, Function, UnitRule, Misfit, add, add_rule
from thymio_fsm.lang import dims as D

def _in_cm(dims, where):
    if dims[0] not in (None, D.LENGTH):
        raise Misfit(0, "a length")
    return None

# the unit rule: a length in, a plain number (of centimetres) out
add_rule(UnitRule("of_length", "takes a length, gives a plain number", _in_cm,
                  lambda d, n: [(D.LENGTH,)] if d is None and n == 1 else []))

def cube(a):
    return a * a * a

# the function: its scalar, numpy and loop forms, its rule and an independent reference
add(Function("cube", (NUM,), cube, lambda a: a * a * a, "a number cubed", "same", None, cube,
             lambda a: math.pow(a, 3) if math.isfinite(a) else a * a * a))
add(Function("in_cm", (NUM,), lambda a: a * 100.0, lambda a: a * 100.0, "a length in centimetres",
             "of_length", None, lambda a: a * 100.0, lambda a: 100 * a))
'''


def plugin(tmp_path, name, text):
    """Import ``text`` as the module ``name`` from a folder outside the package."""
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(text))
    sys.path.insert(0, str(tmp_path))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop(name, None)


@pytest.fixture
def functions(tmp_path):
    plugin(tmp_path, "my_functions", FUNCTION)
    yield
    for name in ("cube", "in_cm"):
        F.remove(name)
    F.remove_rule("of_length")


DOC = """
sensors: [left, right]
params: {gap: 4 cm}
snapshots: []
states:
  go:
    drive: {v: 0.001 * cube(3), w: 0}
    transitions:
      - {to: stop, when: "in_cm(x) > 5 and cube(raw(left)) > 0 and gap > 0"}
  stop:
    drive: {v: 0, w: 0}
    terminal: true
"""


def trace(n=40):
    return [Observation(0.1 * k, (900, 900), (0.004 * k, 0.0, 0.0)) for k in range(n)]


def test_a_function_and_a_unit_rule_added_from_outside_reach_every_table(functions):
    spec = thymio_fsm.loads_spec(DOC)
    # the parser knows them, names and units alike
    with pytest.raises(DefinitionError, match=r"in_cm\(\) takes a length, but yaw is an angle"):
        thymio_fsm.loads_spec(DOC.replace("in_cm(x)", "in_cm(yaw)"))
    with pytest.raises(DefinitionError, match="'cube' is reserved"):
        thymio_fsm.loads_spec(DOC.replace("gap: 4 cm", "cube: 4 cm"))
    # the three backends tick it the same: the translators have its forms
    for backend in thymio_fsm.BACKENDS:
        testing.agrees(thymio_fsm.backend_class(backend), spec, trace())
    ctrl = thymio_fsm.Controller(spec)
    fired = [ctrl.step(o).fired for o in trace()]
    assert "go->stop" in fired  # x passes 5 cm at tick 13: the guard is computed, not constant
    assert ctrl.state == "stop" and ctrl.step(Observation(99.0, (900, 900), (0.2, 0.0, 0.0))).v == 0.0


def test_the_strategies_draw_an_added_function(functions):
    seen = set()

    @settings(max_examples=300, database=None, deadline=None)
    @given(testing.number_trees(thymio_fsm.loads_spec(DOC)))
    def draw(tree):
        text = testing.render(tree)
        seen.update(n for n in ("cube", "in_cm") if f"{n}(" in text)
    draw()
    assert seen == {"cube", "in_cm"}


def test_the_batch_kernel_compiles_an_added_function(functions):
    from thymio_fsm.backends import jit
    from thymio_fsm.backends.numpy import BatchController
    if jit.numba is None:
        pytest.skip("numba is not installed: there is no kernel")
    spec = thymio_fsm.loads_spec(DOC)
    batch = BatchController(spec, 3, kernel=True)
    assert batch.kernel is True
    plain = BatchController(spec, 3, kernel=False)
    for o in trace():
        ground = np.array([o.ground] * 3, dtype=float)
        pose = np.array([o.pose] * 3)
        assert np.array_equal(batch.step(o.t, ground, pose)[0], plain.step(o.t, ground, pose)[0])
    assert list(batch.si) == list(plain.si) == [1, 1, 1]


def test_an_added_function_is_taken_out_whole(tmp_path):
    from thymio_fsm.backends import kernel
    from thymio_fsm.lang import codegen, expr, keys
    plugin(tmp_path, "my_functions", FUNCTION)
    assert "cube" in expr.FUNCTIONS and "cube" in keys.RESERVED and "_f_cube" in codegen.HELPERS
    F.remove("cube")
    F.remove("in_cm")
    F.remove_rule("of_length")
    assert "cube" not in expr.FUNCTIONS and "cube" not in keys.RESERVED and "_f_cube" not in codegen.HELPERS
    assert "cube" not in kernel.FORMS
    with pytest.raises(DefinitionError, match="unknown function 'cube'"):
        thymio_fsm.loads_spec(DOC)
    with pytest.raises(thymio_fsm.UsageError, match="'cos' is a built-in function"):
        F.remove("cos")


FOOTPRINT = '''
import numpy as np
from sim.world.footprints import Footprint

class Disc(Footprint):
    """A uniform average over a disc of radius footprint_sigma: a sensor kind of the user's own."""
    name = "disc"
    description = "a uniform disc"

    def image(self, track):
        r = max(1, int(round(self.robot.footprint_sigma / track.resolution)))
        raster = track.raster.astype(float)
        padded = np.pad(raster, r, constant_values=track.floor_value)
        out, count = np.zeros(raster.shape), 0
        for i in range(-r, r + 1):
            for j in range(-r, r + 1):
                if i * i + j * j <= r * r:
                    out += padded[r + i:r + i + raster.shape[0], r + j:r + j + raster.shape[1]]
                    count += 1
        return (out / count).astype(np.float32)
'''


@pytest.fixture
def disc(tmp_path):
    from sim.world.footprints import Footprint
    plugin(tmp_path, "my_footprint", FOOTPRINT)
    robot = tmp_path / "disc.yaml"
    robot.write_text(open("sim/robots/thymio2.yaml").read().replace("footprint: gaussian", "footprint: disc"))
    yield str(robot)
    Footprint.KINDS.pop("disc")


def test_a_footprint_added_from_outside_is_read_by_both_simulators(disc):
    from sim.engine.batch import simulate_batch
    from sim.engine.run import simulate
    from sim.world.robot import load_robot
    from sim.world.track import load_track
    from tests.support import MACHINES
    robot, track = load_robot(disc), load_track("square")
    assert robot.footprint == "disc"
    machine = MACHINES / "square_track.yaml"
    one = simulate(thymio_fsm.load(machine), track, robot, seed=3, laps=1)
    many = simulate_batch(thymio_fsm.load_spec(machine), track, robot, seeds=[3], laps=1)
    assert len(one.laps) == 1
    assert many.good[0] == [lap.good for lap in one.laps]
    assert many.sim_time[0] == pytest.approx(one.summary["sim_time_s"])
    # and the sensors read its image, not the Gaussian's under another name
    from sim.body.floor import GroundSensors
    from sim.world.footprints import Footprint
    image = GroundSensors(track, robot, 0.0).image
    assert np.array_equal(image, Footprint.KINDS["disc"](robot).image(track))
    assert not np.array_equal(image, GroundSensors(track, load_robot("thymio2"), 0.0).image)


BACKEND = '''
from thymio_fsm.backends import Backend, evaluators

class Listed(Backend):
    """The recipe's backend: the five documented methods and nothing else."""
    backend = "listed"

    def build(self, plan):
        self._guards, self._drives = evaluators(plan)
        self._names = plan.names

    @property
    def state(self):
        return self._names[self._index]

    def guard(self, row):
        return bool(self._guards[row.number](self))

    def drive(self, state):
        fv, fw = self._drives[state.index]
        return fv(self), fw(self)

    def state_index(self):
        return self._index

    def set_state_index(self, index):
        self._index = index
'''


def test_a_backend_of_the_five_documented_methods_passes_conformance_on_the_first_try(tmp_path):
    module = plugin(tmp_path, "my_backend", BACKEND)
    sys.modules["my_backend"] = module  # register_backend imports it by name
    try:
        thymio_fsm.register_backend("listed", "my_backend:Listed")
        testing.conformance("listed", examples=60)
        with pytest.raises(thymio_fsm.UsageError, match="backend 'transitions' is registered already"):
            thymio_fsm.register_backend("transitions", "my_backend:Listed")
    finally:
        thymio_fsm.unregister_backend("listed")
        sys.modules.pop("my_backend", None)
    assert "listed" not in thymio_fsm.BACKENDS


def test_a_backend_that_leaves_out_a_documented_method_cannot_be_made():
    from thymio_fsm.backends import Backend

    class Forgetful(Backend):
        backend = "forgetful"

        def build(self, plan):
            pass

    with pytest.raises(TypeError, match="abstract methods drive, guard, set_state_index, state_index"):
        Forgetful(thymio_fsm.loads_spec(DOC.replace("cube(3)", "3").replace(" and cube(raw(left)) > 0", "")
                                        .replace("in_cm(x)", "100 * x")))


def test_the_compiled_backends_fused_step_is_its_template_step():
    """compiled replaces step by one generated function: the template (Backend.step) on the same
    backend gives the same commands, states and counts, tick by tick."""
    from hypothesis import strategies as st

    from thymio_fsm.backends import Backend
    from thymio_fsm.backends.compiled import CompiledController

    @settings(max_examples=40, database=None, deadline=None)
    @given(st.data())
    def run(data):
        spec = thymio_fsm.loads_spec(data.draw(testing.machines()))
        fused, template = CompiledController(spec), CompiledController(spec)
        for obs in data.draw(testing.sensor_traces(spec, length=40)):
            a, b = testing.outcome(fused, obs), outcome_of_template(template, obs)
            assert testing.same(a, b, 0.0), (a, b)
            if a[0] == "raised":
                return
        assert fused.coverage == template.coverage

    def outcome_of_template(ctrl, obs):
        ctrl.step = lambda o: Backend.step(ctrl, o)
        return testing.outcome(ctrl, obs)
    run()
