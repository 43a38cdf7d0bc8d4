"""Obstacles on a track (sim/world/obstacles.py): read from its file and checked at their place,
seen by the proximity sensors, and stopping a robot that drives into them, counted as a
collision; the firmware's explorer among eight boxes, in this simulator and in real Enki."""
from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from hypothesis import assume, given, strategies as st

import thymio_fsm
from thymio_fsm import DefinitionError, UsageError
from sim.engine.run import SimConfig, simulate
from sim.physics.proximity import thymio_hull
from sim.world.obstacles import touches
from sim.world.robot import load_robot
from sim.world.track import load_track
from tests.support import MACHINES
from tests.support.budget import budget

ARENA = "kind: arena\nwidth: 1 m\nheight: 1 m\n"
STRAIGHT = "states:\n  go:\n    drive: {v: 0.1, w: 0}\n"  # drives straight on, reading nothing


def arena(tmp_path, obstacles: str, name="a.yaml"):
    path = tmp_path / name
    path.write_text(ARENA + "obstacles:\n" + textwrap.indent(obstacles, "  "))
    return str(path)


@pytest.mark.parametrize("text, line, col, fragment", [
    ("- {box: [0.2 m, 0 m]}\n", 5, 5, "a box's size is [length, width]"),
    ("- {cylinder: [0.2 m, 0 m]}\n", 5, 5, "a cylinder needs its radius"),
    ("- {box: [0.2 m, 0 m], size: [10 cm, 5 cm], colour: red}\n", 5, 46, "unknown key 'colour' in a box obstacle"),
    ("- {wall: [0 m, 0 m]}\n", 5, 5, "an obstacle is {box: [x, y], size: [length, width]} or {cylinder"),
    ("- {cylinder: [0.2 m, 0 m], radius: -4 cm}\n", 5, 38, "must be a positive length"),
    ("- {cylinder: [0.2 m, 0 m], radius: 1e308 m}\n", 5, 38, "an obstacle's radius must be within 100 m"),
    ("- {box: [1e300 m, 0 m], size: [1 m, 1 cm]}\n", 5, 11, "an obstacle's position must be within 100 m"),
])
def test_a_bad_obstacle_is_refused_at_its_place(tmp_path, text, line, col, fragment):
    with pytest.raises(DefinitionError) as err:
        load_track(arena(tmp_path, text))
    problem = err.value.problems[0]
    assert (problem.loc.line, problem.loc.col) == (line, col) and fragment in problem.message, problem


def test_a_track_may_have_at_most_200_obstacles(tmp_path):
    many = "".join(f"- {{cylinder: [{i % 20 * 0.04 - 0.4:.2f} m, {i // 20 * 0.04 - 0.4:.2f} m], radius: 1 cm}}\n"
                   for i in range(201))
    with pytest.raises(DefinitionError, match="201 obstacles: a track may have at most 200"):
        load_track(arena(tmp_path, many))


def test_a_robot_that_drives_into_a_box_is_stopped_at_it_and_the_collision_counted(tmp_path):
    track = load_track(arena(tmp_path, "- {box: [0.3 m, 0 m], size: [10 cm, 40 cm]}\n"))
    run = simulate(thymio_fsm.Controller(thymio_fsm.loads_spec(STRAIGHT)), track,
                   load_robot("thymio2"), seed=1, start=(0.0, 0.0, 0.0), laps=None, max_time=6.0)
    assert run.summary["collisions"] == 1  # one contact, held for the rest of the run
    x = run.trace.x
    # the front of the outline (8 cm ahead of the axle) stops at the box's face (x = 0.25)
    assert 0.25 - 0.08 - 0.011 <= x[-1] <= 0.25 - 0.08 and np.all(np.diff(x) >= -1e-12)
    assert not any(touches(a, b, c, track.obstacles) for a, b, c in zip(run.trace.x, run.trace.y, run.trace.yaw))


def test_a_start_in_an_obstacle_is_refused_and_a_clear_run_has_no_collision(tmp_path):
    track = load_track(arena(tmp_path, "- {cylinder: [0 m, 0 m], radius: 5 cm}\n"))
    ctrl = thymio_fsm.Controller(thymio_fsm.loads_spec(STRAIGHT))
    with pytest.raises(UsageError, match="puts the robot's body into an obstacle"):
        simulate(ctrl, track, load_robot("thymio2"), start=(0.05, 0.0, 0.0), laps=None, max_time=1.0)
    run = simulate(ctrl, track, load_robot("thymio2"), start=(-0.3, 0.3, 0.0), laps=None, max_time=3.0)
    assert run.summary["collisions"] == 0


def test_the_proximity_sensors_see_the_box_ahead_and_a_run_records_them_at_10_hz(tmp_path):
    """A machine reads its proximity inputs from the world at the prox event's 10 Hz: at 50 Hz it
    reads each value five ticks running; the trace records them (input_* columns)."""
    spec = thymio_fsm.loads_spec("rate: 50 Hz\nsensors: {ground: [left, right], proximity: [front_centre]}\n"
                                 "states:\n  go:\n    drive: {v: 0.05, w: 0}\n    transitions:\n"
                                 "      - {to: stop, when: front_centre > 3000}\n  stop: {terminal: true}\n")
    track = load_track(arena(tmp_path, "- {box: [0.3 m, 0 m], size: [10 cm, 40 cm]}\n"))
    run = simulate(thymio_fsm.Controller(spec), track, load_robot("thymio2"), seed=2, start=(0.0, 0.0, 0.0),
                   laps=None, max_time=10.0)
    seen = run.trace.input_values[:, 0]
    assert run.trace.state[-1] == "stop" and seen[-1] > 3000 and run.summary["collisions"] == 0
    assert np.all(seen[:5] == seen[0]) and len(np.unique(seen[:50])) <= 10  # refreshed every 5th tick
    # the box's face is at x = 0.25, the front-centre sensor 7.95 cm ahead of the axle, and a reading
    # of 3000 is 6.05 cm from a flat face (Enki's response): within a refresh's travel (0.5 cm) of it
    gap = 0.25 - 0.0795 - run.trace.x[-1]
    assert abs(gap - 0.0605) < 0.006, gap


def _clear_starts(track, n, rng):
    out = []
    while len(out) < n:
        x, y, a = rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.8), rng.uniform(-math.pi, math.pi)
        # clear of every box by 10 cm: the explorer starts with nothing in reach
        if not any(touches(x + dx, y + dy, a, track.obstacles) for dx in (-0.1, 0, 0.1) for dy in (-0.1, 0, 0.1)):
            out.append((x, y, a))
    return out


@pytest.mark.parametrize("world", [
    pytest.param("kinematic", marks=pytest.mark.fidelity),  # 10 runs of 10 simulated minutes: 3 minutes (CI runs it)
    # real Enki's physics, with the proximity sensors of upstream's fixed Enki: 0 collisions (3 minutes, CI)
    pytest.param("enki_fixed", marks=pytest.mark.fidelity),
    # Debian's Enki as it is: 26 contacts over the same 10 runs. Its proximity rays keep their last
    # value when they meet nothing (Enki issue #68, fixed upstream): the explorer goes on seeing a
    # box corner it has turned away from, and steers by it (docs/fidelity.md). Kept to show it
    pytest.param("enki", marks=pytest.mark.soak)])
def test_the_explorer_never_touches_a_box_in_10_runs_of_10_minutes(world):
    """Issue 29's arena: 2 x 2 m, eight boxes, walls at the border; random starts clear of the boxes."""
    ctrl = thymio_fsm.Controller(thymio_fsm.load_spec(MACHINES / "explorer.yaml"))
    track, robot = load_track("boxes"), load_robot("thymio2")
    if world.startswith("enki"):
        import functools

        from sim.engine.enki import available, simulate_enki
        if not available():
            pytest.skip("Enki is not installed (apt-get install python3-enki2)")
        runner = functools.partial(simulate_enki, proximity="fixed" if world == "enki_fixed" else "enki")
    else:
        runner = simulate
    total, moved = 0, []
    for seed, start in enumerate(_clear_starts(track, 10, np.random.default_rng(29))):
        run = runner(ctrl, track, robot, seed=seed, start=start, laps=None, max_time=600.0,
                     config=SimConfig(walls=True))
        total += run.summary["collisions"]
        moved.append(float(np.hypot(np.diff(run.trace.x), np.diff(run.trace.y)).sum()))
    assert total == 0, f"{total} collisions in {world}"
    assert min(moved) > 1.0, moved  # each robot explored: metres, not a spin in place (measured: 2.2 to 7.9 m)
    print(f"{world}: 0 collisions in 10 runs of 600 s; path lengths {min(moved):.1f} to {max(moved):.1f} m")


def test_a_batch_explorer_among_boxes_and_walls_ends_where_its_single_run_does():
    """The batch simulator's proximity sensors, obstacles and walls are the single run's, draw for
    draw: three explorers, a minute each, end on the very same pose."""
    from sim.engine.batch import simulate_batch
    spec = thymio_fsm.load_spec(MACHINES / "explorer.yaml")
    track, robot = load_track("boxes"), load_robot("thymio2")
    starts = _clear_starts(track, 3, np.random.default_rng(29))
    batch = simulate_batch(spec, track, robot, seeds=[0, 1, 2], starts=starts, laps=None, max_time=60,
                           config=SimConfig(walls=True))
    for i, start in enumerate(starts):
        one = simulate(thymio_fsm.Controller(spec), track, robot, seed=i, start=start, laps=None, max_time=60,
                       config=SimConfig(walls=True))
        assert batch.pose[i].tolist() == [one.trace.x[-1], one.trace.y[-1], one.trace.yaw[-1]], i
        assert batch.collisions[i] == one.summary["collisions"], i


@budget(ci=5, dev=30, soak=200)
@given(x=st.floats(-0.8, 0.8), y=st.floats(-0.8, 0.8), heading=st.floats(-math.pi, math.pi),
       seed=st.integers(0, 2**16))
def test_the_explorer_from_any_clear_start_touches_no_box_in_a_minute(x, y, heading, seed):
    """machines/explorer.yaml's property: from anywhere in the boxes arena with nothing within 10 cm
    of its body, facing anywhere, it never touches a box or a wall in a minute."""
    track = load_track("boxes")
    assume(not any(touches(x + dx, y + dy, heading, track.obstacles) for dx in (-0.1, 0, 0.1)
                   for dy in (-0.1, 0, 0.1)))
    ctrl = thymio_fsm.load(MACHINES / "explorer.yaml", backend="compiled")
    run = simulate(ctrl, track, load_robot("thymio2"), seed=seed, start=(x, y, heading), laps=None, max_time=60,
                   config=SimConfig(walls=True))
    assert run.summary["collisions"] == 0
    # nor does it reach a wall: a body the walls stopped is right against one (sim/engine/run.py)
    x0, x1, y0, y1 = track.extent
    gap = min(min(h[:, 0].min() - x0, x1 - h[:, 0].max(), h[:, 1].min() - y0, y1 - h[:, 1].max())
              for h in (thymio_hull(a, b, c) for a, b, c in zip(run.trace.x, run.trace.y, run.trace.yaw)))
    assert gap > 0.001, f"its body came within {gap * 1000:.1f} mm of a wall"
