"""Which declared transitions the property runs exercise, per shipped machine; all of square_track's.

Coverage comes from two sources: random sensor traces fed straight to each controller, and
simulated runs from fuzzed start poses at up to three times the default noise.
"""
from __future__ import annotations

import math

import pytest

from collections import Counter

from hypothesis import example, given, strategies as st, target

import thymio_fsm
from thymio_fsm import Observation
from sim.world.robot import load_robot
from sim.engine.run import SimConfig, simulate
from sim.judge.strategies import start_poses
from sim.world.track import load_track
from thymio_fsm.testing import sensor_traces
from tests.support.budget import budget
from tests.support import MACHINES

TRACK = load_track("square")
SHIPPED = {p.name: thymio_fsm.load_spec(p) for p in sorted(MACHINES.glob("*.yaml"))}


def backing_up() -> list:
    """square_track into a corner and out of it off-centre: its exit's first tick sees blue, so it
    backs up, and 1 s on red brings it back to the exit (back_up->exit). Random traces reach this
    row rarely (found missing in one run of the suite); this trace reaches it on purpose."""
    red, blue = 730, 862
    out, x, yaw = [], 0.0, 0.0

    def add(left, right):
        out.append(Observation(round(0.1 * len(out), 9), (left, right), (x, 0.0, yaw)))
    add(red, red)  # look_around -> advance
    while x < 0.25:  # past the 0.197 m advance: -> turn
        x += 0.02
        add(red, red)
    while math.cos(yaw) > 0:  # 90 deg by odometry: -> exit
        yaw += 0.1
        add(red, red)
    add(blue, red)  # the exit's first tick on blue: -> back_up
    for _ in range(15):  # both on red for over 1 s: -> exit
        add(red, red)
    return out


def exercise(name: str, n_traces: int, n_runs: int) -> Counter:
    spec = SHIPPED[name]
    seen: Counter = Counter()

    # square_track's corner trace, for a machine that reads the ground only (firmware_line reads its buttons too)
    corner = example(backing_up()) if not spec.inputs else (lambda f: f)

    @budget(ci=n_traces, dev=4 * n_traces, soak=10 * n_traces)
    @given(sensor_traces(spec, length=300))
    @corner
    def traces(trace):
        ctrl = thymio_fsm.Controller(spec)
        for obs in trace:
            ctrl.step(obs)
        target(float(len(ctrl.coverage)), label="distinct transitions fired")  # steer to deep traces
        seen.update(ctrl.coverage)

    @budget(ci=n_runs, dev=4 * n_runs, soak=10 * n_runs)
    @given(st.one_of(start_poses(TRACK, where="near_track", heading="any", near=0.1),
                     start_poses(TRACK, where="floor_inside", heading="any"),
                     start_poses(TRACK, where="anywhere", heading="any")),
           st.integers(0, 10**6), st.floats(1.0, 3.0), st.sampled_from(["thymio2", "thymio2_point"]))
    @example((0.85, 0.85, -2.356), 1, 1.0, "thymio2")  # far off, facing a corner: seek meets red first
    def runs(start, seed, noise, robot):
        ctrl = thymio_fsm.Controller(spec)
        simulate(ctrl, TRACK, load_robot(robot), seed=seed, start=start, laps=2, max_time=200,
                 config=SimConfig(noise=noise))
        target(float(len(set(ctrl.coverage) - set(seen))), label="new transitions")
        seen.update(ctrl.coverage)

    traces()
    runs()
    return seen


def report(name, seen) -> str:
    declared = [tr.label for tr in SHIPPED[name].all_transitions()]
    lines = [f"{name}: {sum(1 for d in declared if seen[d])}/{len(declared)} transitions exercised"]
    lines += [f"  {'x' if seen[d] else ' '} {d} ({seen[d]})" for d in declared]
    return "\n".join(lines)


@pytest.mark.conformance  # 16 s: in the conformance run (CI), out of the default one
def test_every_transition_of_square_track_is_exercised(capsys):
    seen = exercise("square_track.yaml", n_traces=600, n_runs=30)
    with capsys.disabled():
        print("\n" + report("square_track.yaml", seen))
    declared = {tr.label for tr in SHIPPED["square_track.yaml"].all_transitions()}
    assert declared - set(seen) == set(), report("square_track.yaml", seen)


@pytest.mark.conformance  # 16 s: in the conformance run (CI), out of the default one
def test_coverage_of_the_other_shipped_machines_is_reported(capsys):
    out = []
    for name in SHIPPED:
        if name == "square_track.yaml" or not SHIPPED[name].all_transitions():
            continue  # square_track: the test above; explorer.yaml has one state and no transition to cover
        seen = exercise(name, n_traces=25, n_runs=3)
        out.append(report(name, seen))
        assert seen, f"{name}: no transition fired at all"
    with capsys.disabled():
        print("\n" + "\n".join(out))
