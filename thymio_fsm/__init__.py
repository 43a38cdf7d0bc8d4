"""thymio_fsm: ground-sensor robot behaviours written as YAML state machines.

    ctrl = thymio_fsm.load("machines/square_track.yaml", overrides={"exit_speed": 0.02})
    cmd = ctrl.step(Observation(t, ground={"left": 862, "right": 862}, pose=(x, y, yaw)))
"""
from __future__ import annotations

from .controller import Controller
from .errors import DefinitionError, Location, ObservationError, Problem, ThymioFSMError
from .loader import load_spec, loads_spec
from .runtime import Command, Observation, TraceEntry
from .spec import MachineSpec

__version__ = "0.1.0"
BACKENDS = ("transitions",)


def _controller(spec: MachineSpec, backend: str, trace: bool):
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; backends are: {', '.join(BACKENDS)}")
    return Controller(spec, trace=trace)


def load(path, overrides: dict | None = None, *, backend: str = "transitions", trace: bool = False):
    """Load a machine file into a ready-to-tick controller; raise DefinitionError if it is invalid."""
    return _controller(load_spec(path, overrides), backend, trace)


def loads(text: str, path: str = "<string>", overrides: dict | None = None, *,
          backend: str = "transitions", trace: bool = False):
    """Like :func:`load`, from YAML text."""
    return _controller(loads_spec(text, path, overrides), backend, trace)


__all__ = ["load", "loads", "load_spec", "loads_spec", "Controller", "Observation", "Command",
           "TraceEntry", "MachineSpec", "DefinitionError", "ObservationError", "ThymioFSMError",
           "Problem", "Location", "BACKENDS"]
