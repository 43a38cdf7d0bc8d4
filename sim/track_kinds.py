"""Moved to sim.world.track_kinds; this name is an alias until 0.3 (sim/_moved.py)."""
from sim._moved import alias

alias(__name__, "sim.world.track_kinds")
