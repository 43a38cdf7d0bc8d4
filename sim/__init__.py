"""sim: a 2D kinematic simulator of a Thymio on a coloured floor, with lap metrics and plots.

Uses only thymio_fsm's public API. ``sim.run.simulate`` runs one robot, ``sim.batch.simulate_batch``
N robots at once; ``sim.track.load_track`` reads a track; ``sim.strategies`` gives hypothesis
strategies of start poses on any track.
"""
__all__: list[str] = []  # the modules are the API: sim.run, sim.batch, sim.track, sim.strategies, ...
