"""sim: a 2D kinematic simulator of a Thymio on a coloured floor, with lap metrics and plots.

Uses only thymio_fsm's public API. In layers, each importing only those below it (.importlinter):
``cli`` > ``studies`` > ``view`` > ``engine`` > ``judge`` > ``body`` > ``world`` > ``_jit`` > ``physics``.

The names most users want are here too, imported when first used::

    from sim import load_track, load_robot, simulate, simulate_batch, start_poses

``sim.engine.run.simulate`` runs one robot, ``sim.engine.batch.simulate_batch`` N robots at once;
``sim.world.track.load_track`` reads a track; ``sim.judge.strategies`` gives hypothesis strategies
of start poses on any track. The flat names of 0.1 (``sim.run``, ``sim.track``, ...) still work
until 0.3, with a DeprecationWarning (sim/_moved.py).
"""
from __future__ import annotations

import importlib

_HOME = {
    "simulate": "sim.engine.run", "SimConfig": "sim.engine.run", "for_robot": "sim.engine.run",
    "simulate_batch": "sim.engine.batch", "pool_map": "sim.engine.workers",
    "load_track": "sim.world.track", "load_robot": "sim.world.robot",
    "start_poses": "sim.judge.strategies", "describe_start": "sim.judge.strategies",
    "sample_starts": "sim.judge.places",
}


def __getattr__(name: str):
    # lazy, so that ``import sim`` (or one sub-package) does not load numpy's and numba's worlds
    if name in _HOME:
        return getattr(importlib.import_module(_HOME[name]), name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")


__all__ = sorted(_HOME)
