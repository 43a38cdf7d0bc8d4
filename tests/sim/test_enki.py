"""Issue 14: the Enki-exact profile (thymio2_enki) and ``--sim enki`` (Debian's python3-enki2).

The model's tests run everywhere; those that drive real Enki skip, with the install line, where
python3-enki2 is missing (CI installs it).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import thymio_fsm
from sim.physics import enki_sensor as ES
from sim.engine.batch import simulate_batch
from sim.body.floor import GroundSensors
from sim.physics.kinematics import physics_steps, physics_steps_batch
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import load_track
from tests.support import MACHINES

ENKI = load_robot("thymio2_enki")
TRACK = load_track("enki_square")
COLOURS = {"blue": 800, "red": 650, "floor": 938}  # enki_square's readings (sim/tracks/enki_square.yaml)


def enki_or_skip():
    from sim.engine.enki import EnkiMissing, import_pyenki
    try:
        return import_pyenki()
    except EnkiMissing as exc:
        pytest.skip(str(exc))


def by_hand(grey_of_point, x, y):
    """Enki's reading by its definition, written out again here: 81 points, weights, sigmoid."""
    total = wsum = 0.0
    for a in range(-4, 5):
        for b in range(-4, 5):
            w = math.exp(-((a * 0.0025) ** 2 + (b * 0.0025) ** 2) / (2 * 0.004 ** 2))
            total += w * grey_of_point(x + b * 0.0025, y + a * 0.0025)
            wsum += w
    g = total / wsum
    return 884.0 / (1.0 + math.exp(-9.0 * (g - 0.44))) + 60.0


class Edge:
    """A floor of red left of x = 0 and blue right of it, as a one-row track raster would give it."""

    def __init__(self):
        self.red, self.blue = ES.quantised_grey(650.0), ES.quantised_grey(800.0)

    def __call__(self, x, y):
        return self.red if math.floor(x / 0.001) < 0 else self.blue


def edge_sensors():
    from dataclasses import replace
    res = 0.001
    raster = np.full((400, 400), 800.0, dtype=np.float32)
    raster[:, :200] = 650.0  # x < 0 is red: the origin is at x = -0.2 m
    track = replace(TRACK, raster=raster, resolution=res, origin=(-0.2, -0.2), _cache={})
    one = ENKI.with_(sensors=ENKI.sensors[:1])
    return GroundSensors(track, one, 0.0), track


@pytest.mark.parametrize("mm", range(7))
def test_a_noiseless_reading_across_an_edge_is_the_formula(mm):
    sensors, _ = edge_sensors()
    # a robot whose left sensor sits mm millimetres past the red-to-blue edge, facing +x
    bx, by = ENKI.sensors[0].x, ENKI.sensors[0].y
    x = mm / 1000.0 - bx + 1e-7
    got = sensors.clean(x, -by, 0.0)[0]
    assert got == pytest.approx(by_hand(Edge(), x + bx, 0.0), abs=1e-6)


def test_the_grid_does_not_turn_with_the_robot():
    sensors, _ = edge_sensors()
    bx, by = ENKI.sensors[0].x, ENKI.sensors[0].y
    # the sensor 1 mm past the edge, with the robot turned 30 degrees: the same point in the world
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    px, py = 0.0011, 0.0
    x, y = px - (c * bx - s * by), py - (s * bx + c * by)
    turned = sensors.clean(x, y, math.radians(30))[0]
    assert turned == pytest.approx(by_hand(Edge(), px, py), abs=1e-6)
    assert turned == pytest.approx(sensors.clean(px - bx, py - by, 0.0)[0], abs=1e-6), \
        "world-aligned: the reading depends on where the sensor is, not on how the robot is turned"
    rotated_grid = by_hand(lambda u, v: Edge()(px + c * (u - px) - s * (v - py), 0.0), px, py)
    assert abs(turned - rotated_grid) > 0.5, "a grid that turned with the robot would read otherwise"


def test_a_command_acts_from_the_next_physics_step():
    u = [0.0] * 20  # no slip: 10 physics steps of 10 ms
    # from rest, 0.1 m/s on both wheels: the first step still drives the old command (0)
    x1, _, _ = physics_steps(0.0, 0.0, 0.0, 0.1, 0.1, u[:2], 0.0, 0.094, 0.01, (0.0, 0.0), 1)
    assert x1 == 0.0
    x10, _, _ = physics_steps(0.0, 0.0, 0.0, 0.1, 0.1, u, 0.0, 0.094, 0.01, (0.0, 0.0), 1)
    assert x10 == pytest.approx(0.1 * 0.09)
    assert physics_steps(0.0, 0.0, 0.0, 0.1, 0.1, u, 0.0, 0.094, 0.01)[0] == pytest.approx(0.1 * 0.1)
    xb, _, _ = physics_steps_batch(np.zeros(2), np.zeros(2), np.zeros(2), np.full(2, 0.1), np.full(2, 0.1),
                                   np.zeros((20, 2)), 0.0, 0.094, 0.01, (np.zeros(2), np.zeros(2)), 1)
    assert (xb == x10).all(), "the batch form adds up the same numbers"


def test_the_batch_follows_the_single_run_with_the_exact_profile():
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml", COLOURS)
    starts = [TRACK.start, (0.0, -0.45, 0.1)]
    batch = simulate_batch(spec, TRACK, ENKI, seeds=[3, 4], starts=starts, laps=3, max_time=500)
    for i, (seed, start) in enumerate(zip([3, 4], starts)):
        one = simulate(thymio_fsm.Controller(spec), TRACK, ENKI, seed=seed, start=start, laps=3, max_time=500)
        assert batch.good[i] == [lap.good for lap in one.laps], i
        assert batch.sim_time[i] == pytest.approx(one.summary["sim_time_s"]), i


def test_the_model_reads_what_enki_reads():
    """Averaged over 100 noisy reads at a standing pose (sigma 10 each: a standard error of 1),
    Enki's readings and the model's noiseless ones agree at random poses across the track."""
    enki_or_skip()
    from sim.engine.enki import EnkiWorld
    world = EnkiWorld(TRACK, 1)
    model = GroundSensors(TRACK, ENKI, 0.0)
    rng = np.random.default_rng(0)
    diffs = []
    for _ in range(30):
        x, y, yaw = rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi)
        world.place(x, y, yaw)
        reads = []
        for _ in range(100):
            world.world.step(0.0)
            reads.append(list(world.robot.groundSensorValues))
        diffs.append(np.mean(reads, axis=0) - model.clean(x, y, yaw))
    diffs = np.abs(np.array(diffs))
    assert diffs.max() < 5.0 and diffs.mean() < 1.5, diffs.max()


def test_enki_applies_a_command_one_physics_step_late():
    enki_or_skip()
    from sim.engine.enki import EnkiWorld
    world = EnkiWorld(TRACK, 2)
    world.place(0.0, -0.5, 0.0)
    x0 = world.pose()[0]
    world.drive(0.1, 0.1, 1, 0.01)
    assert abs(world.pose()[0] - x0) < 1e-9, "the first step after a new target does not move"
    world.drive(0.1, 0.1, 1, 0.01)
    assert world.pose()[0] - x0 == pytest.approx(0.001, rel=0.05)


def test_run_with_sim_enki_laps_the_track():
    enki_or_skip()
    from sim.engine.enki import simulate_enki
    ctrl = thymio_fsm.load(MACHINES / "square_track.yaml", COLOURS)
    run = simulate_enki(ctrl, TRACK, ENKI, seed=1, laps=3, max_time=500)
    assert len(run.laps) == 3 and all(lap.good for lap in run.laps)


def test_without_enki_sim_enki_is_a_clear_error(monkeypatch, capsys):
    from sim.engine import enki
    from thymio_fsm.cli import main

    def missing():
        raise enki.EnkiMissing(enki.INSTALL)
    monkeypatch.setattr(enki, "import_pyenki", missing)
    code = main(["run", str(MACHINES / "square_track.yaml"), "--track", "enki_square", "--sim", "enki", "--laps", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "apt-get install python3-enki2" in err and "Traceback" not in err


def drive_into_the_wall(walls: bool):
    """A robot driving east at 0.1 m/s from 0.3 m short of the raster's east edge, for 6 s."""
    from sim.engine.run import KinematicWorld, SimConfig
    x1 = TRACK.extent[1]
    world = KinematicWorld(TRACK, ENKI, SimConfig(noise=0.0, walls=walls), 0, (x1 - 0.3, 0.0, 0.0))
    for _ in range(60):
        world.tick()
        world.drive(0.1, 0.1)
    return world.pose()[0], x1


def test_with_walls_the_body_stops_at_the_border():
    x, x1 = drive_into_the_wall(True)
    assert x == pytest.approx(x1 - 0.08), "the nose (8 cm ahead of the axle) touches the wall"
    x, _ = drive_into_the_wall(False)
    assert x == pytest.approx(x1 - 0.3 + 0.6 - 0.001, abs=1e-6), "no walls: it drives on (one step late)"


def test_enki_stops_the_body_at_its_wall_too():
    enki_or_skip()
    from sim.engine.enki import EnkiWorld
    x1 = TRACK.extent[1]
    world = EnkiWorld(TRACK, 0)
    world.place(x1 - 0.3, 0.0, 0.0)
    for _ in range(60):
        world.drive(0.1, 0.1, 10, 0.01)
    assert world.pose()[0] == pytest.approx(drive_into_the_wall(True)[0], abs=0.01)


def test_the_exact_profile_runs_the_lane_cases_on_a_square_it_can_read():
    from sim.studies import stress
    base = stress.CASES["baseline"]
    assert stress.case_track(base, "square", "exact") == "enki_square"
    assert stress.case_colours(base, "square", "exact") == COLOURS
    assert stress.case_track(base, "square", "report") == "square" and not stress.case_colours(base, "square", "enki")
    # a user's own lane track is the user's: no substitution, and the floor check speaks for it
    assert stress.case_track(base, "rectangle", "exact") == "rectangle"
    assert stress.case_track(stress.CASES["line_oval"], "square", "exact") == "oval"
    assert stress.check_worlds([base, stress.CASES["line_oval"]], "square") == []
    out = stress.run_all(2, 2, cases=[base], profiles=("exact",), progress=False)
    assert out["exact"]["baseline"]["estimate"] == 1.0


def test_stress_with_sim_enki_without_enki_is_a_clear_error(monkeypatch, capsys, tmp_path):
    from sim.engine import enki
    from thymio_fsm.cli import main

    def missing():
        raise enki.EnkiMissing(enki.INSTALL)
    monkeypatch.setattr(enki, "import_pyenki", missing)
    code = main(["stress", "--sim", "enki", "--runs", "1", "--laps", "1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "apt-get install python3-enki2" in err and "Traceback" not in err


def test_debian_enki_holds_a_proximity_reading_and_the_fixed_source_lets_it_go():
    """Enki issue #68 (fixed upstream in 7dbaa0b): IRSensor::init never resets a ray's value, so a
    ray that meets nothing keeps its last one. holds_proximity() finds the fault; an EnkiWorld with
    proximity="fixed" reads what the fixed sensor reads instead: the box, then nothing."""
    enki_or_skip()
    from sim.engine.enki import EnkiWorld, holds_proximity
    track = load_track("boxes")
    readings = {}
    for source in ("enki", "fixed"):
        world = EnkiWorld(track, 3, proximity=source)
        # facing the first box's near face (0.55, 0.5: 20 x 12 cm at 20 deg) from 20 cm, then turned away
        world.place(0.55 - 0.22 * math.cos(math.radians(20)), 0.5 - 0.22 * math.sin(math.radians(20)),
                    math.radians(20))
        near = world.proximity()
        world.place(-0.2, -0.2, math.radians(200))  # open floor: nothing within 50 cm
        far = world.proximity()
        readings[source] = (near, far)
    for source, (near, far) in readings.items():
        assert max(near[1:4]) > 1000, (source, near)
    assert max(readings["fixed"][1][:5]) < 20, readings["fixed"]
    if holds_proximity():  # Debian's 1.6.99: the box is still seen from the open floor
        assert max(readings["enki"][1][:5]) > 1000, readings["enki"]
    else:  # an Enki with the fix reads nothing there either
        assert max(readings["enki"][1][:5]) < 20, readings["enki"]
