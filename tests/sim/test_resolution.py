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
from tests.support import MACHINES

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


@pytest.mark.fidelity  # 3 resolutions x 10 seeds x 20 laps of the rectangle: about a minute
def test_square_track_laps_the_rectangle_alike_at_half_one_and_two_millimetres(tmp_path):
    """The convergence test: the same machine, seeds and start on the rectangle drawn at 0.5, 1 and
    2 mm: good-lap fractions within 3 points of each other over 10 seeds x 20 laps."""
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    robot = load_robot("thymio2")
    fractions = {}
    for res in ("0.5 mm", "1 mm", "2 mm"):
        run = simulate_batch(spec, rectangle(tmp_path, res), robot, seeds=list(range(10)), laps=20,
                             max_time=20 * 150 + 400, give_up_after=400)
        fractions[res] = sum(sum(g) for g in run.good) / 200
    print(fractions)
    assert max(fractions.values()) - min(fractions.values()) <= 0.03, fractions
    assert min(fractions.values()) >= 0.9, fractions
