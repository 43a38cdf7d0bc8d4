"""The simulator against closed forms, hand-computed readings, synthetic trajectories and seeds."""
from __future__ import annotations

import math

import numpy as np
import pytest

import thymio_fsm
from sim.body.floor import GroundSensors
from sim.world.footprints import gaussian_kernel
from sim.physics.kinematics import arc, arc_batch, wheel_speeds
from sim.judge.metrics import summarize
from sim.world.robot import load_robot
from sim.engine.run import SimConfig, simulate
from sim.world.track import load_track
from tests.support import MACHINES
from thymio_fsm import DefinitionError

TRACK = load_track("square")  # the report's square, built once for the module


# ---------------------------------------------------------------- kinematics
def test_straight_line():
    assert arc(0.0, 0.0, math.pi / 6, 0.1, 0.1, 0.094, 2.0) == pytest.approx(
        (0.2 * math.cos(math.pi / 6), 0.2 * math.sin(math.pi / 6), math.pi / 6))


def test_turn_in_place():
    x, y, yaw = arc(1.0, 2.0, 0.3, -0.047, 0.047, 0.094, 1.0)
    assert (x, y, yaw) == pytest.approx((1.0, 2.0, 1.3))


@pytest.mark.parametrize("left, right, dt", [(0.05, 0.1, 3.0), (0.1, 0.02, 7.5), (-0.03, 0.08, 1.0)])
def test_arc_matches_the_closed_form_circle(left, right, dt):
    b = 0.094
    v, w = (left + right) / 2, (right - left) / b
    r = v / w
    cx, cy = 0.0, r  # start at the origin facing +x: the centre is r to the left
    x, y, yaw = arc(0.0, 0.0, 0.0, left, right, b, dt)
    assert yaw == pytest.approx(w * dt)
    assert math.hypot(x - cx, y - cy) == pytest.approx(abs(r))
    assert (x, y) == pytest.approx((r * math.sin(w * dt), r - r * math.cos(w * dt)))


def test_many_small_arcs_equal_one_big_arc():
    pose = (0.0, 0.0, 0.0)
    for _ in range(1000):
        pose = arc(*pose, 0.07, 0.1, 0.094, 0.001)
    assert pose == pytest.approx(arc(0.0, 0.0, 0.0, 0.07, 0.1, 0.094, 1.0), abs=1e-12)


def test_batch_arc_equals_scalar_arc():
    rng = np.random.default_rng(3)
    x, y, yaw = rng.normal(size=(3, 50))
    left, right = rng.uniform(-0.15, 0.15, size=(2, 50))
    right[:5] = left[:5]  # straight ones too
    bx, by, byaw = arc_batch(x, y, yaw, left, right, 0.094, 0.1)
    for i in range(50):
        assert (bx[i], by[i], byaw[i]) == pytest.approx(arc(x[i], y[i], yaw[i], left[i], right[i], 0.094, 0.1),
                                                        abs=1e-12)


def test_wheel_speeds_clip_each_wheel_to_the_limit():
    assert wheel_speeds(0.1, 0.0, 0.094, 0.166) == (0.1, 0.1)
    assert wheel_speeds(0.2, 0.0, 0.094, 0.166) == (0.166, 0.166)
    left, right = wheel_speeds(0.1, 2.0, 0.094, 0.166)
    assert (left, right) == pytest.approx((0.1 - 0.094, 0.166))


# ---------------------------------------------------------------- sensors
def sensors_at(profile, x, y, yaw=0.0, track=TRACK):
    """Readings with the sensor point placed at world (x, y): the axle is put 7.2 cm behind it."""
    gs = GroundSensors(track, load_robot(profile))
    return gs.clean(x - 0.072, y - 0.0115, yaw)  # left sensor at (x, y)


def test_point_sensor_reads_the_painted_colour():
    assert sensors_at("thymio2_point", 0.0, -0.5)[0] == 862  # middle of the bottom lane
    assert sensors_at("thymio2_point", 0.5, -0.5)[0] == 730  # a corner square
    assert sensors_at("thymio2_point", 0.0, 0.0)[0] == 1023  # the floor inside the square
    assert sensors_at("thymio2_point", 50.0, 50.0)[0] == 1023  # far outside the raster: floor
    assert TRACK.width == 0.25


def test_footprint_far_from_edges_reads_the_colour():
    assert sensors_at("thymio2", 0.0, -0.5)[0] == pytest.approx(862, abs=1e-3)
    assert sensors_at("thymio2", 0.0, 0.0)[0] == pytest.approx(1023, abs=1e-3)


def test_footprint_across_an_edge_is_the_gaussian_weighted_average():
    """The Enki-like footprint's reading is its Gaussian average over the floor as the raster paints
    it (constant over each pixel), wherever the sensor is, not only at pixel centres (issue 30):
    across the lane/corner edge near x = 0.375 (lane 0 ends where the corner square begins), the
    truncated Gaussian's integral, within the bilinear read's error (a quarter count at 1 mm)."""
    x0, y0 = TRACK.origin
    row = TRACK.raster[int((-0.5 - y0) / TRACK.resolution)]
    first_red = int(np.argmax(row[int((0.3 - x0) / TRACK.resolution):] == 730.0)) + int((0.3 - x0) / TRACK.resolution)
    edge = x0 + first_red * TRACK.resolution  # where the raster paints it: a pixel boundary, within 0.5 mm of 0.375
    assert abs(edge - 0.375) <= TRACK.resolution / 2 + 1e-12
    sigma, reach = 0.004, 0.0105  # the window is 21 pixels of 1 mm: 10.5 mm each side

    def cdf(u):
        return 0.5 * (1.0 + math.erf(u / (sigma * math.sqrt(2.0))))
    for d in (-0.006, -0.002, -0.0007, 0.0, 0.0003, 0.003, 0.008):
        blue = (cdf(min(-d, reach)) - cdf(-reach)) / (cdf(reach) - cdf(-reach))
        expected = 730.0 + (862.0 - 730.0) * max(0.0, blue)
        assert sensors_at("thymio2", edge + d, -0.5)[0] == pytest.approx(expected, abs=0.3), d
    half = sensors_at("thymio2", edge, -0.5)[0]
    assert half == pytest.approx((862 + 730) / 2, abs=0.3), "on the edge: half and half"


def test_noise_is_gaussian_rounded_and_clipped():
    gs = GroundSensors(TRACK, load_robot("thymio2"))
    rng = np.random.default_rng(0)
    reads = np.array([gs.read(-0.072, -0.5115 + 0.0115, 0.0, rng.standard_normal(2)) for _ in range(4000)])
    assert reads.dtype.kind == "i"
    assert reads[:, 0].mean() == pytest.approx(862, abs=1.0)
    assert reads[:, 0].std() == pytest.approx(10, rel=0.08)
    on_floor = np.array([gs.read(-0.072, 0.0, 0.0, rng.standard_normal(2)) for _ in range(2000)])
    assert on_floor.max() == 1023 and (on_floor <= 1023).all(), "clipped at 1023"


# the lap metric is tested in tests/sim/test_laps.py, on every kind of track


# ---------------------------------------------------------------- runs
def run(seed=0, start=None, laps=2, max_time=300.0, robot="thymio2", machine="square_track.yaml", **cfg):
    ctrl = thymio_fsm.load(MACHINES / machine)
    return simulate(ctrl, TRACK, load_robot(robot), seed=seed, start=start, laps=laps, max_time=max_time,
                    config=SimConfig(**cfg))


def test_same_seed_same_trace_different_seed_different_trace():
    a, b, c = run(seed=5, laps=1), run(seed=5, laps=1), run(seed=6, laps=1)
    assert np.array_equal(a.trace.x, b.trace.x) and np.array_equal(a.trace.readings, b.trace.readings)
    assert a.trace.state == b.trace.state
    n = min(len(a.trace.x), len(c.trace.x))
    assert not np.array_equal(a.trace.x[:n], c.trace.x[:n])


def test_noiseless_world_is_deterministic_and_exact():
    a = run(seed=1, laps=1, noise=0.0, actuation_delay=0)
    b = run(seed=2, laps=1, noise=0.0, actuation_delay=0)
    assert np.array_equal(a.trace.x, b.trace.x), "with no noise the seed does not matter"
    np.testing.assert_allclose(a.trace.odom[:, 0], a.trace.x, atol=1e-12)  # odometry is then exact


def test_with_the_default_actuation_delay_noiseless_odometry_is_one_step_off_and_no_more():
    # thymio2 applies a command one 10 ms physics step late (issue 30), and its odometry integrates
    # the commands: so it is ahead of the truth by one step's motion after each change of command
    # (1 mm at 0.1 m/s, 0.005 rad at 0.5 rad/s), and the error never adds up, as both ends of a
    # turn come one step late
    a = run(seed=1, laps=1, noise=0.0)
    assert a.laps and a.laps[0].good
    dx, dy = np.abs(a.trace.odom[:, 0] - a.trace.x), np.abs(a.trace.odom[:, 1] - a.trace.y)
    dyaw = np.abs(np.angle(np.exp(1j * (a.trace.odom[:, 2] - a.trace.yaw))))
    assert 0 < dx.max() <= 0.1 * 0.01 + 1e-9 and dy.max() <= 0.1 * 0.01 + 1e-9
    assert 0 < dyaw.max() <= 0.5 * 0.01 + 1e-9


def test_odometry_drifts_from_the_truth_with_wheel_noise():
    r = run(seed=3, laps=1)
    drift = np.hypot(r.trace.odom[:, 0] - r.trace.x, r.trace.odom[:, 1] - r.trace.y)
    assert 0.0 < drift[-1] < 0.2


def test_controller_sees_only_odometry_and_readings():
    r = run(seed=4, laps=1)
    assert r.trace.odom.shape == (len(r.trace.t), 3) and r.trace.readings.shape == (len(r.trace.t), 2)


@pytest.mark.parametrize("start", [
    (0.9, 0.9, math.radians(45)),  # on the floor outside, facing away
    (0.5, -0.5, math.radians(200)),  # in a corner square, facing anywhere
    (0.0, -0.5, -math.pi / 2),  # on a lane, facing out
    (0.0, 0.0, 1.0),  # on the floor inside
], ids=["floor-outside", "corner", "facing-out", "floor-inside"])
def test_strange_starts_run_without_error(start):
    r = run(start=start, laps=1, max_time=120.0)
    assert len(r.trace.t) > 100
    assert np.isfinite(r.trace.x).all()


def test_the_baseline_does_good_laps():
    r = run(seed=1, laps=4, max_time=600.0)
    assert r.summary["laps"] == 4 and r.summary["good_fraction"] >= 0.75


def test_motor_lag_delays_the_command():
    r = run(seed=0, laps=1, max_time=5.0, motor_lag=2, noise=0.0)
    assert r.trace.x[1] == r.trace.x[0] and r.trace.x[2] == r.trace.x[0] and r.trace.x[3] > r.trace.x[0]


def test_summary_fields():
    r = run(seed=2, laps=1)
    assert set(r.summary) == {"laps", "laps_requested", "good_laps", "good_fraction", "longest_good_streak", "off_track_s",
                              "time_to_first_good_lap_s", "sim_time_s", "wall_time_s", "stopped_in",
                              "progress_m", "simulator"}
    assert summarize(TRACK, r.trace, r.laps)["laps"] == 1


# ---------------------------------------------------------------- files
def test_default_track_file_is_the_report_square():
    t = load_track("square")
    assert t.lane_width == 0.25 and len(t.stretches) == 4 and len(t.corners) == 4 and t.resolution <= 0.002
    assert t.colours == {"blue": 862, "red": 730, "floor": 1023}, "named as machines name them (report §II)"


@pytest.mark.parametrize("text, line, col, fragment", [
    ("kind: square\nlane_width: wide\n", 2, 13, "expected a number"),
    ("kind: circle\n", 1, 7, "one of square, rectangle, lanes, path, arena, image"),
    ("kind: square\nsidee: 1 m\n", 2, 1, "did you mean 'side'"),
    ("kind: square\nresolution: 5 mm\n", 2, 13, "2 mm or finer"),
    ("kind: square\ncolours: {blue: 2000}\n", 2, 17, "0..1023"),
    ("kind: square\ncolours: {'#0000ff': 862}\n", 2, 11, "under 'pixels:'"),
    ("kind: square\nroles: {lane: bleu}\n", 2, 15, "did you mean 'blue'"),
])
def test_bad_track_files_say_where(tmp_path, text, line, col, fragment):
    p = tmp_path / "t.yaml"
    p.write_text(text)
    with pytest.raises(DefinitionError) as info:
        load_track(str(p))
    prob = next(pr for pr in info.value.problems if fragment in pr.message)
    assert (prob.loc.line, prob.loc.col) == (line, col)


def test_png_track_with_a_colour_table(tmp_path):
    from PIL import Image
    img = np.full((100, 200, 3), 255, dtype=np.uint8)
    img[40:60, :, :] = (0, 0, 255)  # a blue band across the middle
    Image.fromarray(img).save(tmp_path / "band.png")
    (tmp_path / "band.yaml").write_text("kind: image\nimage: band.png\nresolution: 2 mm\n"
                                        "colours: {floor: 1023, blue: 862}\n"
                                        "pixels: {'#ffffff': floor, '#0000ff': blue}\n")
    t = load_track(str(tmp_path / "band.yaml"))
    assert t.value_at(0.0, 0.0) == 862 and t.value_at(0.0, 0.09) == 1023
    assert t.colour_at(0.0, 0.0) == "blue" and not t.can_count_laps
    (tmp_path / "bad.yaml").write_text("kind: image\nimage: band.png\ncolours: {floor: 1023}\n"
                                       "pixels: {'#ffffff': floor}\n")
    with pytest.raises(DefinitionError, match="like no colour"):
        load_track(str(tmp_path / "bad.yaml"))


def test_unknown_robot_profile_did_you_mean():
    with pytest.raises(DefinitionError, match="did you mean 'thymio2'"):
        load_robot("thymoi2")
