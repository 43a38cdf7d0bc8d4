"""Moved to sim.engine.run; this name is an alias until 0.3 (sim/_moved.py)."""
from sim._moved import alias

alias(__name__, "sim.engine.run")
