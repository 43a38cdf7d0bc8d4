"""Traces as CSV, in the format of thymio_fsm.traces: written by ``thymio-fsm run --trace``."""
from __future__ import annotations

import numpy as np

from thymio_fsm import traces

from sim.engine.run import Trace


def write_trace(trace: Trace, path: str) -> None:
    values = trace.input_values if trace.inputs else None
    traces.write_trace(path, trace.sensors, (
        (float(trace.t[i]), (trace.x[i], trace.y[i], trace.yaw[i]), trace.odom[i], trace.readings[i],
         trace.state[i], trace.fired[i], trace.v[i], trace.w[i], *(() if values is None else (values[i],)))
        for i in range(len(trace.t))), trace.inputs)


def read_trace(path: str) -> Trace:
    """A sim Trace from a CSV the simulator wrote (true pose included)."""
    import csv
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    sensors = tuple(h[len("ground_"):] for h in head if h.startswith("ground_"))
    col = {h: i for i, h in enumerate(head)}

    def num(name):
        return np.array([float(r[col[name]]) for r in body])
    readings = np.array([[int(r[col[f"ground_{s}"]]) for s in sensors] for r in body], dtype=np.int16)
    odom = np.stack([num("odom_x"), num("odom_y"), num("odom_yaw")], axis=1) if body else np.zeros((0, 3))
    return Trace(num("t"), num("x"), num("y"), num("yaw"), odom, readings.reshape(len(body), len(sensors)),
                 [r[col["state"]] for r in body], [r[col["fired"]] or None for r in body], num("v"), num("w"),
                 sensors)


__all__ = ["write_trace", "read_trace"]
