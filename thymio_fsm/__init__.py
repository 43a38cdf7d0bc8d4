"""thymio_fsm: ground-sensor robot behaviours written as YAML state machines.

    ctrl = thymio_fsm.load("machines/square_track.yaml", overrides={"exit_speed": 0.02})
    cmd = ctrl.step(Observation(t, ground={"left": 862, "right": 862}, pose=(x, y, yaw)))
"""
from __future__ import annotations

from .controller import Controller
from .errors import DefinitionError, Location, ObservationError, Problem, ThymioFSMError, UsageError
from .loader import load_spec, loads_spec
from .runtime import Command, Observation, TraceEntry
from .spec import MachineSpec

__version__ = "0.1.0"
BACKENDS = ("transitions", "compiled", "numpy")


def _controller(spec: MachineSpec, backend: str, trace: bool):
    if backend == "transitions":
        return Controller(spec, trace=trace)
    if backend == "compiled":
        from .backend_compiled import CompiledController
        return CompiledController(spec, trace=trace)
    if backend == "numpy":
        from .backend_numpy import NumpyController
        return NumpyController(spec, trace=trace)
    raise UsageError(f"unknown backend: got {backend!r}; backends are: {', '.join(BACKENDS)}")


def load(path, overrides: dict | None = None, *, backend: str = "transitions", trace: bool = False):
    """Load a machine file into a ready-to-tick controller; raise DefinitionError if it is invalid."""
    return _controller(load_spec(path, overrides), backend, trace)


def load_batch(path, n: int, overrides: dict | None = None):
    """N controllers of one machine ticked together (numpy backend); overrides may be per-robot arrays."""
    from .backend_numpy import BatchController
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise UsageError(f"load_batch takes the number of robots, a whole number >= 1, got {n!r}")
    return BatchController(load_spec(path), n, overrides)


def loads(text: str, path: str = "<string>", overrides: dict | None = None, *,
          backend: str = "transitions", trace: bool = False):
    """Like :func:`load`, from YAML text."""
    return _controller(loads_spec(text, path, overrides), backend, trace)


__all__ = ["load", "load_batch", "loads", "load_spec", "loads_spec", "Controller", "Observation", "Command",
           "TraceEntry", "MachineSpec", "DefinitionError", "ObservationError", "ThymioFSMError",
           "Problem", "Location", "UsageError", "BACKENDS"]
