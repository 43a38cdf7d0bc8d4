"""Machines and sensor traces to run them on: random ones (thymio_fsm.testing) and the shipped ones."""
from __future__ import annotations

from hypothesis import strategies as st

import thymio_fsm
from thymio_fsm.testing import machines, sensor_traces
from tests.support import MACHINES

SHIPPED = {p.name: thymio_fsm.load_spec(p) for p in sorted(MACHINES.glob("*.yaml"))}
# the shipped machines the simulator can run: it gives no proximity readings yet (issue 29), so
# explorer.yaml is held to the firmware's port tick by tick (tests/reference/test_explorer.py) instead
SIMULATED = {name: spec for name, spec in SHIPPED.items() if all(kind != "proximity" for _, kind in spec.inputs)}


@st.composite
def random_runs(draw, length: int = 80):
    """(spec, trace): a random machine and a random sensor trace of ``length`` ticks."""
    spec = thymio_fsm.loads_spec(draw(machines()))
    return spec, draw(sensor_traces(spec, length=length))


@st.composite
def shipped_runs(draw, length: int = 200):
    """(spec, trace): a shipped machine (machines/*.yaml) and a random sensor trace."""
    spec = SHIPPED[draw(st.sampled_from(sorted(SHIPPED)))]
    return spec, draw(sensor_traces(spec, length=length))


__all__ = ["SHIPPED", "SIMULATED", "random_runs", "shipped_runs"]
