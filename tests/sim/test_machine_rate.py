"""A machine's own ``rate:`` is the simulators' and adapters' default tick (docs/language.md, "The
machine's rate"); --control-rate still overrides it, and a sensor slower than the machine is read
at its own rate, the machine seeing its last value in between."""
from __future__ import annotations

import numpy as np

import thymio_fsm
from sim.engine.run import SimConfig, simulate
from sim.world.robot import load_robot
from sim.world.track import load_track

FIFTY = "rate: 50 Hz\nstates:\n  a:\n    drive: {v: 0.05, w: 0}\n"


def run(text, config=SimConfig()):
    ctrl = thymio_fsm.loads(text)
    return simulate(ctrl, load_track("square"), load_robot("thymio2"), seed=1, laps=None, max_time=2.0, config=config)


def test_a_machine_at_50_hz_is_ticked_every_20_ms_and_reads_the_10_hz_ground_sensors_every_fifth_tick():
    trace = run(FIFTY).trace
    assert np.allclose(np.diff(trace.t), 0.02)
    changes = np.flatnonzero(np.any(np.diff(trace.readings, axis=0) != 0, axis=1)) + 1
    assert len(changes) > 3 and set(changes % 5) == {0}  # a new reading only every fifth tick


def test_the_control_rate_option_overrides_the_machines_rate():
    assert np.allclose(np.diff(run(FIFTY, SimConfig(control_rate=20.0)).trace.t), 0.05)


def test_without_a_rate_the_machine_ticks_at_the_reports_10_hz():
    assert np.allclose(np.diff(run(FIFTY.replace("rate: 50 Hz\n", "")).trace.t), 0.1)


def test_the_adapters_tick_at_the_machines_rate_unless_told_otherwise():
    from thymio_fsm.adapters.ros2 import Ros2Logic
    from thymio_fsm.adapters.thymio import ThymioLink
    ctrl = thymio_fsm.loads(FIFTY)
    assert ThymioLink(ctrl).period == 0.02 and Ros2Logic(ctrl).period == 0.02
    assert ThymioLink(ctrl, period=0.1).period == 0.1
    assert ThymioLink(thymio_fsm.loads(FIFTY.replace("rate: 50 Hz\n", ""))).period == 0.1


def test_the_robot_program_ticks_on_timer_0_at_the_machines_rate():
    from thymio_fsm.aseba.robot import compile_for_robot
    program = compile_for_robot(thymio_fsm.loads_spec(FIFTY.replace("rate: 50 Hz", "rate: 20 Hz")))
    assert "onevent timer0" in program.source and "timer.period[0] = 50" in program.source
    assert "onevent prox  # the tick" in compile_for_robot(thymio_fsm.loads_spec(FIFTY.replace("50 Hz", "10 Hz"))).source


def test_a_machine_that_reads_inputs_the_simulator_lacks_is_refused_before_it_runs():
    import pytest
    from thymio_fsm.errors import UsageError
    text = "sensors: {tap: true}\nstates:\n  a:\n    drive: {v: \"if(tap, 0.05, 0)\", w: 0}\n"
    with pytest.raises(UsageError, match="reads tap, which this simulator does not simulate"):
        run(text)
