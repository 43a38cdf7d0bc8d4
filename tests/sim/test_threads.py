"""A batch big enough for numba's threads gives the numbers the serial kernels give, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

import thymio_fsm
from sim._jit import accel
from sim.engine.batch import simulate_batch
from sim.world.robot import load_robot
from sim.world.track import load_track
from tests.support import MACHINES
from thymio_fsm.backends import jit

numba = jit.numba
pytestmark = pytest.mark.skipif(numba is None or not accel.enabled() or numba.config.NUMBA_NUM_THREADS < 2,
                                reason="needs numba with at least two threads")


def _batch(robot: str, track: str, n: int):
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    tr = load_track(track)
    rng = np.random.default_rng(5)  # starts spread along the first lane and across it: every branch of a corner
    starts = [(tr.start[0] + a, tr.start[1] + b, tr.start[2] + c)
              for a, b, c in zip(rng.uniform(0, 0.5, n), rng.uniform(-0.03, 0.03, n), rng.uniform(-0.3, 0.3, n))]
    return simulate_batch(spec, tr, load_robot(robot), seeds=range(n), starts=starts, laps=1, max_time=40.0)


@pytest.mark.parametrize("robot,track", [("thymio2", "square"), ("thymio2_enki", "enki_square")])
def test_threaded_kernels_give_the_serial_kernels_numbers(robot, track):
    n = jit.THREADS_MIN + 37  # above the threshold, and not a multiple of the threads' shares
    assert accel.threads_for(n), "the threaded kernels are in use at this size"
    threaded = _batch(robot, track, n)
    before = numba.get_num_threads()
    numba.set_num_threads(1)  # threads_for is False with one thread: every kernel runs its serial form
    try:
        assert not accel.threads_for(n)
        serial = _batch(robot, track, n)
    finally:
        numba.set_num_threads(before)
    assert threaded.robot_ticks == serial.robot_ticks > 0
    assert threaded.good == serial.good
    assert np.array_equal(threaded.sim_time, serial.sim_time)
    for a, b in ((threaded.overshoot, serial.overshoot), (threaded.overshoot_true, serial.overshoot_true),
                 (threaded.exit_error, serial.exit_error)):
        assert a == b
    assert sum(len(o) for o in threaded.overshoot) > n // 2, "most robots turned a corner: the kernels were exercised"


def test_threads_are_not_used_off_the_main_thread():
    """numba's default thread pools must not be entered from two threads at once (Dask's threads)."""
    import threading
    seen = []
    worker = threading.Thread(target=lambda: seen.append(jit.threads_for(10**6)))
    worker.start()
    worker.join()
    assert seen == [False] and jit.threads_for(10**6)
