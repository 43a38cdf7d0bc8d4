"""Scenes: several robots in one world (sim/world/scene.py, sim/engine/scene.py, thymio-fsm scene).

The robots see each other's hulls and are stopped by them; a robot that nothing touches moves as
it would alone, tick for tick; and the follower of sim/scenes/two_on_square.yaml keeps its
distance from the robot ahead."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, strategies as st

from thymio_fsm.errors import DefinitionError, UsageError
from sim.cli.scene import members_of
from sim.engine.obstacle_field import with_robots
from sim.engine.run import simulate
from sim.engine.scene import Member, simulate_scene
from sim.physics import proximity as P
from sim.world.obstacles import touches
from sim.world.robot import load_robot
from sim.world.scene import MAX_ROBOTS, load_scene
from sim.world.track import load_track
from tests.support import MACHINES
from tests.support.budget import budget

TWO = load_scene("two_on_square")
SQUARE = load_track(TWO.track)


def overlaps(runs) -> int:
    """Ticks at which two robots' hulls overlap (there should be none: a move into one is refused)."""
    n = min(len(r.trace) for r in runs)
    bad = 0
    for i in range(n):
        poses = [(r.trace.x[i], r.trace.y[i], r.trace.yaw[i]) for r in runs]
        for k, p in enumerate(poses):
            if touches(*p, with_robots(P.Obstacles(), poses[:k] + poses[k + 1:])):
                bad += 1
    return bad


def two_robots(seed: int, laps: int):
    members = members_of(TWO, seed, SQUARE)
    runs = simulate_scene(members, SQUARE, laps=laps, max_time=laps * 150 + 400, give_up_after=400)
    alone = simulate(members[0].ctrl, SQUARE, members[0].robot, seed=members[0].seed, start=members[0].start,
                     laps=laps, max_time=laps * 150 + 400, give_up_after=400)
    return runs, alone


def check_two(runs, alone, laps: int) -> None:
    lead, follower = runs
    assert [r.summary["collisions"] for r in runs] == [0, 0]
    # nothing touched the first robot, and its noise is its own: it lapped as it does alone
    assert [(lap.good, lap.t_end) for lap in lead.laps] == [(lap.good, lap.t_end) for lap in alone.laps]
    assert np.array_equal(lead.trace.x, alone.trace.x[:len(lead.trace)])
    # the follower met the robot ahead, waited for it, and still did its laps
    assert "blocked" in follower.trace.state
    assert len(follower.laps) == laps


@pytest.mark.parametrize("seed", [0, 1])
def test_the_follower_keeps_its_distance_and_the_first_robot_laps_as_if_alone(seed):
    runs, alone = two_robots(seed, laps=4)
    check_two(runs, alone, 4)


@pytest.mark.fidelity
def test_two_robots_on_the_square_20_laps_10_seeds_no_collision():
    """Issue 29: two robots on the square, 20 laps x 10 seeds: 0 collisions, and the first robot's
    good laps unchanged (measured: 200/200 good laps each, as the first robot alone)."""
    for seed in range(10):
        runs, alone = two_robots(seed, laps=20)
        check_two(runs, alone, 20)
        assert overlaps(runs) == 0


@budget(ci=3, dev=20, soak=150)
@given(lead_x=st.floats(0.0, 0.2), gap=st.floats(0.2, 0.45), seed=st.integers(0, 2**16))
def test_the_follower_keeps_its_distance_from_any_start_behind_the_first_robot(lead_x, gap, seed):
    """machines/square_follower.yaml's property: started anywhere from 20 to 45 cm (axle to axle)
    behind the first robot on its lane, for 3 laps it never touches it, and the first robot laps
    exactly as it does alone."""
    import thymio_fsm
    robot = load_robot("thymio2")
    lead = Member(thymio_fsm.load(MACHINES / "square_track.yaml", backend="compiled"), robot, (lead_x, -0.5, 0.0), seed)
    follow = Member(thymio_fsm.load(MACHINES / "square_follower.yaml", backend="compiled"), robot,
                    (lead_x - gap, -0.5, 0.0), seed + 1)
    runs = simulate_scene([lead, follow], SQUARE, laps=3, max_time=850, give_up_after=400)
    alone = simulate(thymio_fsm.load(MACHINES / "square_track.yaml", backend="compiled"), SQUARE, robot, seed=seed,
                     start=lead.start, laps=3, max_time=850, give_up_after=400)
    check_two(runs, alone, 3)


def test_a_robot_that_drives_into_another_is_stopped_and_each_contact_is_counted():
    # two blind robots (square_track reads no proximity sensor), the second faster: it catches up
    import thymio_fsm
    slow = thymio_fsm.load(MACHINES / "square_track.yaml", backend="compiled")
    fast = thymio_fsm.load(MACHINES / "square_track.yaml", {"cruise_speed": 0.15}, backend="compiled")
    robot = load_robot("thymio2")
    members = [Member(slow, robot, (0.1, -0.5, 0.0), 0), Member(fast, robot, (-0.2, -0.5, 0.0), 1)]
    runs = simulate_scene(members, SQUARE, laps=None, max_time=60)
    assert runs[1].summary["collisions"] >= 1
    assert runs[0].summary["collisions"] >= 1  # a contact is both robots'
    assert overlaps(runs) == 0


def test_each_robot_sees_the_other_through_its_proximity_sensors():
    import thymio_fsm
    spec = MACHINES / "square_follower.yaml"
    robot = load_robot("thymio2")
    # the follower's nose 6 cm behind the first robot's back: its front-centre sensor reads it
    members = [Member(thymio_fsm.load(spec), robot, (0.2, -0.5, 0.0), 0),
               Member(thymio_fsm.load(spec), robot, (0.2 - 0.03 - 0.06 - 0.08, -0.5, 0.0), 1)]
    runs = simulate_scene(members, SQUARE, laps=None, max_time=3)
    ahead, behind = (r.trace.input_values[0] for r in runs)
    assert behind[2] > 2500, behind  # front_centre, 6.05 cm from the back ahead: Enki's response gives ~3000
    assert max(ahead) < 40, ahead  # the first one sees nothing ahead
    assert "blocked" in runs[1].trace.state[:5] and "blocked" not in runs[0].trace.state


def test_one_controller_cannot_drive_two_robots():
    import thymio_fsm
    ctrl, robot = thymio_fsm.load(MACHINES / "square_track.yaml"), load_robot("thymio2")
    with pytest.raises(UsageError, match="a controller of its own"):
        simulate_scene([Member(ctrl, robot, (0.1, -0.5, 0.0), 0), Member(ctrl, robot, (-0.2, -0.5, 0.0), 1)],
                       SQUARE, laps=None, max_time=1)


def test_robots_may_not_start_inside_each_other():
    import thymio_fsm
    robot = load_robot("thymio2")
    a, b = (thymio_fsm.load(MACHINES / "square_track.yaml") for _ in range(2))
    with pytest.raises(UsageError, match=r"robots 1 and 2 start inside each other, at \(0.1, -0.5\) and \(0.15, -0.5\) m"):
        simulate_scene([Member(a, robot, (0.1, -0.5, 0.0), 0), Member(b, robot, (0.15, -0.5, 0.0), 1)],
                       SQUARE, laps=None, max_time=1)


@pytest.mark.parametrize("text,where,what", [
    ("track: square\nrobots:\n  - {machine: square_track}\n  - {machine: square_follower}\n", "4:5",
     "robot 2 needs its start"),
    ("track: square\nrobots:\n  - {machine: square_trak}\n", "3:15", "did you mean 'square_track'"),
    ("track: square\nrobots:\n  - {machine: square_track, speed: 3}\n", "3:29", "unknown key 'speed'"),
    ("track: square\nrobots: []\n", "2:9", "a scene needs robots"),
    ("robots:\n  - {machine: square_track}\n", "1:1", "a scene needs track"),
    ("track: squar\nrobots:\n  - {machine: square_track}\n", "1:8", "did you mean 'square'"),
    ("track: square\nrobots:\n" + "".join(f"  - {{machine: square_track, start: [{k} m, 0 m, 0 deg], seed: {k}}}\n"
                                          for k in range(MAX_ROBOTS + 1)), "3:3", f"at most {MAX_ROBOTS}"),
    ("track: square\nrobots:\n  - {machine: square_track, seed: 1}\n  - {machine: square_track, seed: 1, "
     "start: [0 m, 0 m, 0 deg]}\n", "3:3", "same seed offset"),
    ("track: square\nrobots:\n  - {machine: square_track, set: {cruise_speed: [1]}}\n", "3:49", "a param's value"),
])
def test_a_wrong_scene_file_is_an_error_at_its_place(tmp_path, text, where, what):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(DefinitionError) as err:
        load_scene(str(path))
    assert f"scene.yaml:{where}" in str(err.value) and what in str(err.value), str(err.value)


def test_thymio_fsm_scene_prints_each_robot_and_names_a_bad_param_at_its_robot(tmp_path):
    out = subprocess.run([sys.executable, "-m", "thymio_fsm.cli", "scene", "two_on_square", "--laps", "1", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    robots = json.loads(out.stdout)["robots"]
    assert [r["machine"] for r in robots] == ["square_track", "square_follower"]
    assert [r["collisions"] for r in robots] == [0, 0] and [r["laps"] for r in robots] == [1, 1]
    bad = tmp_path / "bad.yaml"
    bad.write_text("track: square\nrobots:\n  - {machine: square_track, set: {cruise_sped: 0.1}}\n")
    out = subprocess.run([sys.executable, "-m", "thymio_fsm.cli", "scene", str(bad)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode != 0 and "Traceback" not in out.stderr
    assert "bad.yaml:3:5: robot 1:" in out.stderr and "cruise_sped" in out.stderr, out.stderr


def test_in_enki_every_robot_of_a_scene_shares_one_world():
    from sim.engine.enki import available
    if not available():
        pytest.skip("Enki is not installed (apt-get install python3-enki2)")
    import thymio_fsm
    track = load_track("enki_square")
    colours = {"blue": 800, "red": 650, "floor": 938}  # what Enki's sensor reads of enki_square
    def ctrl(**more):
        return thymio_fsm.load(MACHINES / "square_track.yaml", {**colours, **more}, backend="compiled")
    robot = load_robot("thymio2")
    # opposite sides of the square: two blind robots that never meet
    members = [Member(ctrl(), robot, (0.1, -0.5, 0.0), 0), Member(ctrl(), robot, (-0.1, 0.5, math.pi), 1)]
    runs = simulate_scene(members, track, laps=2, max_time=400, world="enki")
    assert [r.summary["simulator"] for r in runs] == ["Enki", "Enki"]
    assert [len(r.laps) for r in runs] == [2, 2]
    assert [r.summary["collisions"] for r in runs] == [0, 0]
    # one world: a faster robot behind a slower one runs into it there, as in the kinematic world
    members = [Member(ctrl(), robot, (0.1, -0.5, 0.0), 0), Member(ctrl(cruise_speed=0.15), robot, (-0.2, -0.5, 0.0), 1)]
    runs = simulate_scene(members, track, laps=None, max_time=60, world="enki")
    assert runs[0].summary["collisions"] >= 1 and runs[1].summary["collisions"] >= 1
