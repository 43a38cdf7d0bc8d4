"""machines/firmware_line.yaml is the Thymio firmware's line follower: driven with the same random
readings and buttons, it gives the motor targets and LEDs of ``thymio_behaviors``'
LineFollowingBehavior (a Python port of the firmware's tick_line) on every tick, on every backend.

The port is the reference: it shares no code with this library. The machine's command becomes
motor targets as the Thymio adapter makes them (thymio_fsm.adapters.thymio.targets), and the
port's LED calls are compared as the robot shows them (an intensity above 32 shows as 32: the
port's top LED climbs to 41).
"""
from __future__ import annotations

import numpy as np
import pytest

import thymio_fsm
from thymio_fsm import Observation
from thymio_fsm.adapters.thymio import targets
from tests.support.batch_commands import batch_commands
from tests.support import MACHINES

behaviors = pytest.importorskip("thymio_behaviors", reason="thymio-behaviors (the firmware's port) is not installed: "
                                                           "pip install -e '.[dev]'")
SPEC = thymio_fsm.load_spec(MACHINES / "firmware_line.yaml")
BUTTONS = ("backward", "forward", "left", "right")
TICKS = 100_000
DT = 0.02  # the firmware's 50 Hz, which the port's behaviour assumes (its steps = dt / 0.02)


class PortThymio:
    """What LineFollowingBehavior reads and writes of a Thymio: the readings and buttons given, the
    motor targets and LEDs it sets."""

    def __init__(self):
        self.prox_ground_delta = [0, 0]
        self.button_backward = self.button_forward = self.button_left = self.button_right = 0
        self.button_center = 0
        self.motor_left_target = self.motor_right_target = 0
        self.leds_top = [0, 0, 0]
        self.leds_circle = [0] * 8

    def call_leds_top(self, *args):
        self.leds_top = list(args)

    def call_leds_circle(self, *args):
        self.leds_circle = list(args)


def scenario(rng: np.random.Generator, n: int):
    """``n`` ticks of readings and buttons that visit every branch of tick_line: readings held for a
    few ticks, drawn black, white, between the levels (the hysteresis) or anywhere; each button
    toggled now and then, so that pairs and all four are held together for a while."""
    ground = np.empty((n, 2), dtype=np.int64)
    buttons = np.empty((n, 4), dtype=np.int64)
    held = np.zeros(4, dtype=np.int64)
    reading = np.array([200, 200])
    for k in range(n):
        for side in range(2):
            if rng.random() < 0.2:
                kind = rng.integers(4)
                low, high = ((0, 300), (600, 1024), (300, 601), (0, 1024))[kind]
                reading[side] = rng.integers(low, high)
        toggle = rng.random(4) < np.where(held == 1, 0.05, 0.004)
        held = np.where(toggle, 1 - held, held)
        ground[k] = reading
        buttons[k] = held
    return ground, buttons


def port_run(ground, buttons):
    """The port's (left target, right target, top LED, circle LEDs) on every tick."""
    robot, behaviour = PortThymio(), behaviors.LineFollowingBehavior()
    out = []
    for g, b in zip(ground, buttons):
        robot.prox_ground_delta = [int(g[0]), int(g[1])]
        robot.button_backward, robot.button_forward, robot.button_left, robot.button_right = (int(x) for x in b)
        behaviour(robot, DT)
        shown_top = tuple(min(32, max(0, int(v))) for v in robot.leds_top)  # as the robot shows it
        out.append((robot.motor_left_target, robot.motor_right_target, shown_top, tuple(robot.leds_circle)))
    return out


def machine_row(cmd):
    return (*targets(cmd, SPEC.wheel_base), cmd.leds.top, cmd.leds.circle)


def first_difference(got, want):
    for k, (a, b) in enumerate(zip(got, want)):
        if a != b:
            return k, a, b
    return None


# one numpy robot is ticked through a batch of one (~0.5 ms a tick): its 100,000 ticks run with -m
# conformance; the default run has the numpy backend's array code in the batch test below
@pytest.mark.parametrize("backend", [pytest.param(b, marks=pytest.mark.conformance) if b == "numpy" else b
                                     for b in thymio_fsm.BACKENDS])
def test_the_machine_gives_the_ports_motor_targets_and_leds_on_every_tick(backend):
    ground, buttons = scenario(np.random.default_rng(28), TICKS)
    want = port_run(ground, buttons)
    ctrl = thymio_fsm.backend_class(backend)(SPEC)
    got = []
    for k in range(TICKS):
        obs = Observation(k * DT, (int(ground[k, 0]), int(ground[k, 1])), (0.0, 0.0, 0.0),
                          tuple(float(x) for x in buttons[k]))
        got.append(machine_row(ctrl.step(obs)))
    assert first_difference(got, want) is None, first_difference(got, want)
    # the scenario visited what it is meant to: every direction, the calibrations, both states
    left_targets = {row[0] for row in want}
    assert left_targets == {300, 0, -300}
    assert {row[3] for row in want} >= {(32, 0, 0, 0, 32, 0, 0, 0), (0, 32, 0, 32, 0, 0, 0, 0), (0, 0, 0, 0, 0, 32, 0, 32),
                                        (0, 0, 0, 0, 0, 0, 32, 0), (0, 0, 32, 0, 0, 0, 0, 0), (0,) * 8}
    assert ctrl.coverage["following->calibrating"] > 10 and ctrl.coverage["calibrating->following"] > 10


def test_a_batch_of_robots_each_gives_the_ports_commands():
    """100 robots of 1,000 ticks each, every one with its own readings and buttons: 100,000 ticks of
    the numpy batch (its array code), against the port run once per robot."""
    n, ticks = 100, 1000
    rng = np.random.default_rng(2028)
    runs = [scenario(rng, ticks) for _ in range(n)]
    assert [n_ for n_, _ in SPEC.inputs] == [f"button_{b}" for b in BUTTONS]
    commands = batch_commands(SPEC, np.stack([g for g, _ in runs], axis=1), np.stack([b for _, b in runs], axis=1), DT)
    got = [[machine_row(cmd) for cmd in robot] for robot in commands]
    for i, (g, b) in enumerate(runs):
        want = port_run(g, b)
        assert first_difference(got[i], want) is None, (i, first_difference(got[i], want))
