"""machines/explorer.yaml is the Thymio firmware's explorer: driven with the same random proximity
and ground readings and buttons, it gives the motor targets and LEDs of ``thymio_behaviors``'
ExplorerBehavior (a Python port of the firmware's tick_explorer) on every tick, on every backend.

The port is the reference: it shares no code with this library. The machine's command becomes
motor targets as the Thymio adapter makes them (thymio_fsm.adapters.thymio.targets), with the
port's own limit of 600 units (the adapter's is the robot's 500); the port's LED calls are
compared as the robot shows them (its top LED climbs to 41, shown as 32).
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
SPEC = thymio_fsm.load_spec(MACHINES / "explorer.yaml")
TICKS = 100_000
DT = 0.02  # the firmware's 50 Hz, which the port's behaviour assumes (its steps = dt / 0.02)
PORT_LIMIT = 600  # thymio_behaviors.utils.clip_speed's


class PortThymio:
    """What ExplorerBehavior reads and writes of a Thymio."""

    def __init__(self):
        self.prox_horizontal = [0] * 7
        self.prox_ground_delta = [0, 0]
        self.button_forward = self.button_backward = 0
        self.motor_left_target = self.motor_right_target = 0
        self.leds_top = [0, 0, 0]
        self.leds_circle = [0] * 8
        self.leds_bottom_left = [0, 0, 0]
        self.leds_bottom_right = [0, 0, 0]

    def call_leds_top(self, *args):
        self.leds_top = list(args)

    def call_leds_circle(self, *args):
        self.leds_circle = list(args)


def scenario(rng: np.random.Generator, n: int):
    """``n`` ticks that visit every branch of tick_explorer: proximity readings held a few ticks,
    mostly nothing (0), sometimes near (up to 4,500, the firmware's range) and, rarely, anything in
    16 bits; ground readings mostly floor, sometimes a cliff (below 130) or on its edge; the speed
    buttons held now and then, long enough to reverse."""
    prox = np.zeros((n, 7), dtype=np.int64)
    ground = np.empty((n, 2), dtype=np.int64)
    buttons = np.empty((n, 2), dtype=np.int64)
    held = np.zeros(2, dtype=np.int64)
    p = np.zeros(7, dtype=np.int64)
    g = np.array([800, 800])
    for k in range(n):
        for i in range(7):
            if rng.random() < 0.1:
                kind = rng.integers(0, 10)
                p[i] = 0 if kind < 5 else rng.integers(0, 4500) if kind < 9 else rng.integers(0, 32768)
        for side in range(2):
            if rng.random() < 0.05:
                low, high = ((500, 1024), (0, 130), (120, 140), (0, 1024))[rng.integers(0, 4)]
                g[side] = rng.integers(low, high)
        toggle = rng.random(2) < np.where(held == 1, 0.08, 0.01)
        held = np.where(toggle, 1 - held, held)
        prox[k], ground[k], buttons[k] = p, g, held
    return prox, ground, buttons


def port_run(prox, ground, buttons):
    """The port's (left target, right target, top, bottom left, bottom right, circle) on every tick."""
    robot, behaviour = PortThymio(), behaviors.ExplorerBehavior()
    out = []
    for pr, g, b in zip(prox, ground, buttons):
        robot.prox_horizontal = [int(v) for v in pr]
        robot.prox_ground_delta = [int(g[0]), int(g[1])]
        robot.button_forward, robot.button_backward = int(b[0]), int(b[1])
        behaviour(robot, DT)
        shown_top = tuple(min(32, max(0, int(v))) for v in robot.leds_top)  # as the robot shows it
        out.append((robot.motor_left_target, robot.motor_right_target, shown_top, tuple(robot.leds_bottom_left),
                    tuple(robot.leds_bottom_right), tuple(robot.leds_circle)))
    return out


def machine_row(cmd):
    leds = cmd.leds
    return (*targets(cmd, SPEC.wheel_base, limit=PORT_LIMIT), leds.top, leds.bottom_left, leds.bottom_right,
            leds.circle)


def first_difference(got, want):
    for k, (a, b) in enumerate(zip(got, want)):
        if a != b:
            return k, a, b
    return None


def observation(k, prox, ground, buttons):
    inputs = tuple(float(v) for v in prox[k]) + tuple(float(v) for v in buttons[k])
    return Observation(k * DT, (int(ground[k, 0]), int(ground[k, 1])), (0.0, 0.0, 0.0), inputs)


# the reference backend in the default run; the compiled one and one numpy robot (a batch of one, ~0.5 ms a
# tick) with -m conformance, which CI runs: the default run has the numpy backend's array code in the batch
# test below, and must stay within 10 minutes
@pytest.mark.parametrize("backend", [b if b == "transitions" else pytest.param(b, marks=pytest.mark.conformance)
                                     for b in thymio_fsm.BACKENDS])
def test_the_machine_gives_the_ports_motor_targets_and_leds_on_every_tick(backend):
    prox, ground, buttons = scenario(np.random.default_rng(29), TICKS)
    want = port_run(prox, ground, buttons)
    ctrl = thymio_fsm.backend_class(backend)(SPEC)
    got = [machine_row(ctrl.step(observation(k, prox, ground, buttons))) for k in range(TICKS)]
    assert first_difference(got, want) is None, first_difference(got, want)
    # the scenario visited what it is meant to: avoiding, reversing, stopping at a cliff, full speed
    lefts = [row[0] for row in want]
    assert min(lefts) < -100 and max(lefts) >= 500 and lefts.count(0) > 100
    assert sum(1 for row in want if row[3] == (32, 0, 0)) > 100  # the cliff's red
    assert sum(1 for row in want if row[0] != row[1]) > 0.2 * TICKS  # turning away from something


def test_a_batch_of_robots_each_gives_the_ports_commands():
    """100 robots of 1,000 ticks each, every one with its own readings and buttons: 100,000 ticks of
    the numpy batch (its array code), against the port run once per robot."""
    n, ticks = 100, 1000
    rng = np.random.default_rng(2029)
    runs = [scenario(rng, ticks) for _ in range(n)]
    ground = np.stack([r[1] for r in runs], axis=1)
    inputs = np.stack([np.concatenate([r[0], r[2]], axis=1) for r in runs], axis=1)  # proximity, then buttons
    got = [[machine_row(cmd) for cmd in robot] for robot in batch_commands(SPEC, ground, inputs, DT)]
    for i, run in enumerate(runs):
        want = port_run(*run)
        assert first_difference(got[i], want) is None, (i, first_difference(got[i], want))
