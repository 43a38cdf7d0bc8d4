"""Machines and sensor traces to run them on: random ones (thymio_fsm.testing) and the shipped ones."""
from __future__ import annotations

from hypothesis import strategies as st

import thymio_fsm
from thymio_fsm.testing import machines, sensor_traces
from tests.support import MACHINES

SHIPPED = {p.name: thymio_fsm.load_spec(p) for p in sorted(MACHINES.glob("*.yaml"))}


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


__all__ = ["SHIPPED", "random_runs", "shipped_runs"]
