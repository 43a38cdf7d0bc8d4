"""The simulator's proximity sensors (sim/physics/proximity.py) against real Enki (pyenki's Thymio2)
at random poses near a wall, a box, a cylinder and another Thymio: the same seven readings, within
Enki's own noise. Enki is the reference: the model was written from its source, and shares no
code with it. The Enki comparison is skipped, with the install line, where python3-enki2 is missing."""
from __future__ import annotations

import numpy as np
import pytest

from sim.physics import proximity as P
from sim.studies import proximity_fidelity as F


def _pyenki():
    from sim.engine.enki import EnkiMissing, import_pyenki
    try:
        return import_pyenki()
    except EnkiMissing as exc:
        pytest.skip(str(exc))


@pytest.mark.fidelity
@pytest.mark.parametrize("scene", F.SCENES)
def test_the_seven_readings_are_enkis_within_its_noise_at_50_random_poses(scene):
    """Within 5 sigma of Enki's noise, every reading at every pose. Measured: the worst is 7.6 to
    9.4 counts per scene over several draws of Enki's noise, what noise alone gives over 350
    readings (docs/fidelity.md has the table). Found on the way: Enki tries the
    walls with a sensor only when the robot's centre is within the sensor's reach (its centre ray's
    end) of one, so a rear sensor misses a wall that only its side rays reach; the model does so too."""
    result = F.compare(_pyenki(), scene, 50)
    assert not result.failures, result.failures[:3]
    assert result.seen >= 25, f"{scene}: only {result.seen} readings saw the obstacle; the poses do not test the model"
    print(f"{scene}: worst {result.worst:.2f}, mean {result.mean_abs:.2f} counts; {result.seen} readings above 100")


def test_a_flat_wall_square_ahead_reads_the_response_at_its_distance():
    """Enki's centre ray subtracts twice the response at d / cos 15 deg, what each side ray gives
    of a flat wall: so the wall square ahead at d reads F(d), the response's own value."""
    for d in (0.01, 0.03, 0.08, 0.13):
        wall_x = 0.0795 + d  # the front-centre sensor is 7.95 cm ahead of the axle
        obstacles = P.Obstacles(polygons=(P.box(wall_x + 0.5, 0.0, 1.0, 2.0),), polygon_heights=(0.1,))
        got = P.readings(0.0, 0.0, 0.0, obstacles)[0, 2]
        assert got == pytest.approx(float(P.response(d * 100.0)), rel=1e-12)


def test_nothing_in_reach_reads_zero_and_a_low_obstacle_is_not_seen():
    far = P.Obstacles(cylinders=np.array([(1.0, 0.0, 0.05)]), cylinder_heights=np.array([0.1]))
    low = P.Obstacles(cylinders=np.array([(0.12, 0.0, 0.02)]), cylinder_heights=np.array([0.02]))
    assert not P.readings(0.0, 0.0, 0.0, far).any() and not P.readings(0.0, 0.0, 0.0, low).any()
    near = P.Obstacles(cylinders=np.array([(0.12, 0.0, 0.02)]), cylinder_heights=np.array([0.1]))
    assert P.readings(0.0, 0.0, 0.0, near)[0, 2] > 3000  # 2 cm ahead of the front-centre sensor


def test_many_robots_are_read_at_once_as_each_alone_and_noise_comes_from_the_generator_given():
    rng = np.random.default_rng(7)
    obstacles = F.model_obstacles("box")
    xs, ys, yaws = rng.uniform(0.3, 0.7, 40), rng.uniform(0.3, 0.7, 40), rng.uniform(-3, 3, 40)
    together = P.readings(xs, ys, yaws, obstacles)
    alone = np.vstack([P.readings(x, y, a, obstacles) for x, y, a in zip(xs, ys, yaws)])
    assert np.array_equal(together, alone) and (together > 100).sum() > 10
    a = P.readings(xs, ys, yaws, obstacles, np.random.default_rng(3))
    b = P.readings(xs, ys, yaws, obstacles, np.random.default_rng(3))
    assert np.array_equal(a, b) and not np.array_equal(a, together)
