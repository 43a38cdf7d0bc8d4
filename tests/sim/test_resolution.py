"""Issue 30, item 1: a painted floor has no pixels, so a sensor's reading must not step with the
raster's. A smooth footprint is read between pixel centres, its blur integrated over each pixel
(sim/world/footprints.py, sim/body/floor.py); a point footprint reads the pixel it is over, which a
painted floor is exactly."""
from __future__ import annotations

import math

import numpy as np
import pytest

import thymio_fsm
from sim.body.floor import GroundSensors, bilinear, bilinear_batch
from sim.engine.batch import simulate_batch
from sim.world.robot import load_robot
from sim.world.track import load_track
from tests.support import MACHINES, ROOT

RECT = "kind: rectangle\nwidth: 2.5 m\nheight: 1.2 m\nlane_width: 25 cm\nmargin: 0.15 m\nresolution: {res}\n" \
       "colours: {{blue: 862, red: 730, floor: 1023}}\n"


def rectangle(tmp_path, res: str):
    path = tmp_path / f"rect_{res.replace(' ', '')}.yaml"
    path.write_text(RECT.format(res=res))
    return load_track(str(path))


def test_a_footprint_reads_an_edge_the_same_at_every_resolution(tmp_path):
    """The Enki-like footprint (a Gaussian of sigma 4 mm) read across a red-to-blue edge, noise-free,
    every 0.1 mm: at 0.5, 1 and 2 mm pixels the readings agree within a count, where reading the
    pixel under the sensor stepped by up to 13 counts at 2 mm."""
    robot = load_robot("thymio2")
    curves = {}
    for res in ("0.5 mm", "1 mm", "2 mm"):
        track = rectangle(tmp_path, res)
        # the raster paints a pixel by its centre, so an edge lies on a pixel boundary within half a
        # pixel of where it is drawn; on this rectangle all three put it within 0.25 mm of -1.125 m
        row = track.raster[int((-0.6 - track.origin[1]) / track.resolution)]
        j = int((-1.13 - track.origin[0]) / track.resolution)
        first_blue = j + int(np.argmax(row[j:] == 862.0))
        assert abs(track.origin[0] + first_blue * track.resolution - (-1.125)) < 0.00025, res
        sensors = GroundSensors(track, robot, noise_scale=0.0)
        # lane 1 runs along y = -0.6 from x = -1.25: its first corner square's exit edge is at x = -1.125
        xs = np.arange(-1.14, -1.11, 0.0001)
        curves[res] = np.array([sensors.clean(x - 0.072, -0.6 - 0.0115, 0.0)[0] for x in xs])
    assert np.ptp(curves["1 mm"]) > 100  # it crosses the edge: red (730) to blue (862)
    for res in ("0.5 mm", "2 mm"):
        assert np.max(np.abs(curves[res] - curves["1 mm"])) < 1.0, res
    assert np.all(np.diff(curves["2 mm"]) >= -1e-9)  # and it rises smoothly, never back


def test_the_scalar_and_array_reads_between_pixel_centres_are_the_same_numbers():
    rng = np.random.default_rng(30)
    image = rng.uniform(0, 1023, (7, 9)).astype(np.float32).reshape(-1)
    fi, fj = rng.uniform(-2, 9, 500), rng.uniform(-2, 11, 500)
    one = [bilinear(image, 7, 9, 1023.0, a, b) for a, b in zip(fi, fj)]
    assert np.array_equal(np.array(one), bilinear_batch(image, 7, 9, 1023.0, fi, fj))
    # at a pixel centre it is that pixel; far outside, the floor
    assert bilinear(image, 7, 9, 1023.0, 3.5, 4.5) == float(image[3 * 9 + 4])
    assert bilinear(image, 7, 9, 1023.0, -5.0, 4.5) == 1023.0


# seeds of the rectangle's convergence test. Issue 30 asks for 10; with the default's actuation delay
# seeds 0-9 gave 94.0 / 97.5 / 98.0 % at 0.5 / 1 / 2 mm, and seeds 0-39 95.3 / 96.4 / 95.9 %: a run's
# laps are not independent, so 10 runs cannot resolve 3 points, and the test takes 40
RECT_SEEDS = 40


RESOLUTIONS = ("0.5 mm", "1 mm", "2 mm")


@pytest.fixture(scope="module")
def rectangle_runs(tmp_path_factory):
    """square_track on the rectangle at each resolution, the same 40 seeds x 20 laps, in the batch
    simulator: half a minute, shared by the two measures below."""
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    robot = load_robot("thymio2")
    where = tmp_path_factory.mktemp("rectangles")
    return {res: simulate_batch(spec, rectangle(where, res), robot, seeds=list(range(RECT_SEEDS)), laps=20,
                                max_time=20 * 150 + 400, give_up_after=400) for res in RESOLUTIONS}


@pytest.mark.fidelity
def test_square_track_laps_the_rectangle_alike_at_half_one_and_two_millimetres(rectangle_runs):
    """The convergence test: the same machine, seeds and start on the rectangle drawn at 0.5, 1 and
    2 mm: good-lap fractions within 3 points of each other over 40 seeds x 20 laps."""
    fractions = {res: sum(sum(g) for g in run.good) / (20 * RECT_SEEDS) for res, run in rectangle_runs.items()}
    print(fractions)
    assert max(fractions.values()) - min(fractions.values()) <= 0.03, fractions
    assert min(fractions.values()) >= 0.9, fractions


@pytest.mark.fidelity
def test_the_exit_heading_error_is_the_same_at_half_one_and_two_millimetres(rectangle_runs):
    """The convergence test's other measure: the mean heading error with which the robot leaves a
    corner for its lane (what the exit alignment is for), at 0.5, 1 and 2 mm, over every exit of the
    same runs. Each pair of means agrees within their 95 % intervals (1.96 standard errors of the
    difference)."""
    errs = {res: np.concatenate([np.asarray(e, dtype=float) for e in run.exit_error])
            for res, run in rectangle_runs.items()}
    stats = {res: (e.mean(), e.std(ddof=1) / math.sqrt(len(e)), len(e)) for res, e in errs.items()}
    print(stats)
    assert all(n >= RECT_SEEDS * 20 * 4 * 0.9 for _, _, n in stats.values()), "nearly every corner of every lap was left"
    for a in stats:
        for b in stats:
            (ma, sa, _), (mb, sb, _) = stats[a], stats[b]
            assert abs(ma - mb) <= 1.96 * math.hypot(sa, sb), (a, b, stats)


OVAL = ROOT / "sim" / "tracks" / "oval.yaml"


@pytest.mark.fidelity  # 3 resolutions x 10 seeds x 10 laps of the oval: about half a minute
def test_line_follower_laps_the_oval_alike_at_half_one_and_two_millimetres(tmp_path):
    """The other half of the convergence test: line_follower on the shipped oval (a 3 cm line) drawn
    at 0.5, 1 and 2 mm, the same seeds: every resolution keeps the stress table's verdict (> 90 %
    good laps) and the fractions are within 3 points of each other."""
    spec = thymio_fsm.load_spec(MACHINES / "line_follower.yaml")
    robot = load_robot("thymio2")
    fractions = {}
    for res in ("0.5 mm", "1 mm", "2 mm"):
        path = tmp_path / f"oval_{res.replace(' ', '')}.yaml"
        path.write_text(OVAL.read_text() + f"resolution: {res}\n")
        track = load_track(str(path))
        assert track.resolution == pytest.approx(float(res.split()[0]) / 1000)
        run = simulate_batch(spec, track, robot, seeds=list(range(10)), laps=10,
                             max_time=10 * 150 + 400, give_up_after=400)
        fractions[res] = sum(sum(g) for g in run.good) / 100
    print(fractions)
    assert max(fractions.values()) - min(fractions.values()) <= 0.03, fractions
    assert min(fractions.values()) > 0.9, fractions
