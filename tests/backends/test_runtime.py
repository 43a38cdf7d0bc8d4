"""The runtime contract: bad observations never become a silent motor command."""
from __future__ import annotations

import math

import pytest

import thymio_fsm
from thymio_fsm import Command, Observation, ObservationError
from tests.support import MACHINES

GOOD = {"left": 862, "right": 862}


class BackendSuite:
    """The runtime contract, for one backend: every backend's suite is a subclass naming it (as
    transitions' own tests subclass one suite per machine kind), so a new backend's suite is a
    subclass too, and each test says which backend broke it."""

    backend = ""

    @pytest.fixture
    def ctrl(self):
        return thymio_fsm.load(MACHINES / "square_track.yaml", backend=self.backend)

    @pytest.mark.parametrize("observation, field", [
        (Observation(0, {"left": 862}), "ground.right"),
        (Observation(0, {"left": math.nan, "right": 862}), "ground.left"),
        (Observation(0, {"left": 862, "right": 1024}), "ground.right"),
        (Observation(0, {"left": -1, "right": 862}), "ground.left"),
        (Observation(0, {"left": "blue", "right": 862}), "ground.left"),
        (Observation(0, {"left": True, "right": 862}), "ground.left"),
        (Observation(0, [862]), "ground"),
        (Observation(math.nan, GOOD), "t"),
        (Observation(0, GOOD, (0.0, math.inf, 0.0)), "pose.y"),
        (Observation(0, GOOD, (0.0, 0.0)), "pose"),
    ])
    def test_bad_observation_raises_naming_the_field(self, ctrl, observation, field):
        with pytest.raises(ObservationError) as info:
            ctrl.step(observation)
        assert info.value.field == field
        assert field in str(info.value)


    def test_time_going_backwards_is_an_error(self, ctrl):
        ctrl.step(Observation(1.0, GOOD))
        with pytest.raises(ObservationError, match="backwards"):
            ctrl.step(Observation(0.5, GOOD))


    def test_on_bad_input_stop_gives_a_stop_command_and_records_the_fault(self, tmp_path):
        path = tmp_path / "m.yaml"
        path.write_text(f"extends: {MACHINES / 'square_track.yaml'}\non_bad_input: stop\n")
        ctrl = thymio_fsm.load(path, backend=self.backend)
        ctrl.step(Observation(0, GOOD))
        cmd = ctrl.step(Observation(0.1, {"left": math.nan, "right": 862}))
        assert (cmd.v, cmd.w) == (0.0, 0.0) and "ground.left" in cmd.fault
        assert ctrl.faults == [cmd.fault]
        assert ctrl.step(Observation(0.2, GOOD)).fault is None, "the machine goes on once input is good again"


    def test_non_finite_drive_is_a_fault_not_a_command(self):
        ctrl = thymio_fsm.loads("states:\n  s:\n    drive: {v: 1 / (raw(left) - 862)}\n    terminal: true\n",
                                backend=self.backend)
        assert ctrl.step(Observation(0, {"left": 900, "right": 900})).v == pytest.approx(1 / 38)
        with pytest.raises(thymio_fsm.ThymioFSMError, match="non-finite"):
            ctrl.step(Observation(0.1, {"left": 862, "right": 900}))


    def test_commands_are_clipped_to_the_declared_limits(self):
        ctrl = thymio_fsm.loads("limits: {v: 0.1 m/s, w: 1 rad/s}\nstates:\n  s:\n    drive: {v: 5, w: -5}\n"
                                "    terminal: true\n", backend=self.backend)
        cmd = ctrl.step(Observation(0, GOOD))
        assert (cmd.v, cmd.w) == (0.1, -1.0)


    def test_ground_may_be_a_sequence_in_sensor_order(self, ctrl):
        assert ctrl.step(Observation(0, [862, 1023])).state == "forward"
        assert ctrl.colour_of("right") == "floor"


    def test_reset_returns_to_the_initial_state_and_the_trace_records_ticks(self):
        ctrl = thymio_fsm.load(MACHINES / "square_track.yaml", backend=self.backend, trace=True)
        ctrl.step(Observation(0, GOOD))
        ctrl.step(Observation(0.1, {"left": 730, "right": 730}))
        assert [e.state for e in ctrl.trace] == ["forward", "advance"]
        assert ctrl.trace[1].fired == "forward->advance"
        ctrl.reset()
        assert ctrl.state == "look_around" and ctrl.trace == []
        assert ctrl.step(Observation(0, GOOD)).state == "forward", "time may restart after a reset"


    @pytest.mark.parametrize("ground", [(True, 862), (862, math.nan), [862, 2000], (862.0, -0.5), (-1, 862), (862, 1024),
                                        (862, 1023.5)])
    def test_fast_path_rejects_what_the_full_check_rejects(self, ctrl, ground):
        with pytest.raises(ObservationError):
            ctrl.step(Observation(0.0, ground, (0.0, 0.0, 0.0)))


    def test_an_int_reading_and_the_same_float_are_the_same_colour(self):
        """The fast path indexes the colour table by an int reading itself and rounds a float half
        up: the two must agree on every reading of the range (and a float's half-way cases round up)."""
        ctrl = thymio_fsm.load(MACHINES / "square_track.yaml", backend=self.backend)
        for r in range(1024):
            colours = []
            for ground in ((r, r), (float(r), float(r)), (r - 0.5 if r else 0.0, min(r + 0.49, 1023.0))):
                ctrl.reset()
                ctrl.step(Observation(0.0, ground, (0.0, 0.0, 0.0)))
                colours.append(list(ctrl.colour))
            assert colours[0] == colours[1] == colours[2] == [ctrl._table[r]] * 2, r


    def test_numpy_values_are_accepted_and_give_the_same_command(self, ctrl):
        import numpy as np
        a = ctrl.step(Observation(np.float64(0.0), np.array([862, 730], dtype=np.int16),
                                  (np.float32(0.0), 0.0, np.float64(0.0))))
        ctrl.reset()
        b = ctrl.step(Observation(0.0, (862, 730), (0.0, 0.0, 0.0)))
        assert a == b


    def test_fast_path_catches_time_going_backwards(self, ctrl):
        ctrl.step(Observation(1.0, (862, 862), (0.0, 0.0, 0.0)))
        with pytest.raises(ObservationError, match="backwards"):
            ctrl.step(Observation(0.5, (862, 862), (0.0, 0.0, 0.0)))

    def test_passes_the_public_conformance_suite(self):
        from thymio_fsm.testing import conformance
        conformance(self.backend, examples=25)

    @pytest.mark.conformance  # CI runs it (.ci/run): 200 derandomised machines a backend, about half a minute each
    def test_passes_the_conformance_suite_at_200_machines(self):
        from thymio_fsm.testing import conformance
        conformance(self.backend, examples=200)


class TestTransitions(BackendSuite):
    """The reference backend, and what only it has: a real transitions Machine."""

    backend = "transitions"

    def test_machine_is_a_real_transitions_machine_users_can_extend(self, ctrl):
        from transitions import Machine

        assert isinstance(ctrl.machine, Machine)
        entered = []
        ctrl.machine.get_state("advance").add_callback("enter", lambda: entered.append("advance"))
        ctrl.step(Observation(0, GOOD))
        ctrl.step(Observation(0.1, {"left": 730, "right": 862}))
        assert entered == ["advance"]


    def test_the_machines_conditions_are_compiled_callables_never_names(self, ctrl):
        """Every row's condition is checked by calling it: transitions' name resolution (which can
        import modules) has nothing to resolve."""
        from thymio_fsm.backends.transitions import _Guard

        rows = [t for ts in ctrl.machine.events["tick"].transitions.values() for t in ts]
        assert rows and all(type(c) is _Guard and c.direct and callable(c.func) for t in rows for c in t.conditions)


    def test_a_condition_a_user_adds_by_name_is_resolved_as_transitions_resolves_it(self, ctrl):
        ctrl.step(Observation(0, GOOD))
        assert ctrl.state == "forward"
        ctrl.allowed = lambda: True
        ctrl.machine.add_transition("nudge", "forward", "advance", conditions="allowed")
        assert not ctrl.machine.get_transitions("nudge")[0].conditions[0].direct
        ctrl.nudge()
        assert ctrl.state == "advance"


class TestCompiled(BackendSuite):
    backend = "compiled"


class TestNumpy(BackendSuite):
    backend = "numpy"


def test_every_registered_built_in_backend_has_its_suite():
    suites = {cls.backend for cls in BackendSuite.__subclasses__()}
    assert suites == {"transitions", "compiled", "numpy"}


def test_wheel_speeds_of_a_command():
    left, right = Command(0.1, 1.0, "s").wheel_speeds(0.094)
    assert (left, right) == pytest.approx((0.1 - 0.047, 0.1 + 0.047))


def test_unknown_backend_is_an_error():
    with pytest.raises(ValueError, match="backends are"):
        thymio_fsm.load(MACHINES / "square_track.yaml", backend="quantum")


def test_errors_survive_pickling_between_processes():
    import pickle
    from thymio_fsm import DefinitionError
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.loads("states: {a: {transitions: [{to: b}]}}\n", "x.yaml")
    again = pickle.loads(pickle.dumps(info.value))
    assert again.problems == info.value.problems and str(again) == str(info.value)
    err = pickle.loads(pickle.dumps(ObservationError("ground.left", "missing")))
    assert err.field == "ground.left" and str(err) == "observation field 'ground.left': missing"
