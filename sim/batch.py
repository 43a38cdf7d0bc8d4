"""Moved to sim.engine.batch; this name is an alias until 0.3 (sim/_moved.py)."""
from sim._moved import alias

alias(__name__, "sim.engine.batch")
