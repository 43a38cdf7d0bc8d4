"""Traces as CSV: written by ``thymio-fsm run --trace``, read back by replay tools."""
from __future__ import annotations

import csv

import numpy as np

from .run import Trace

FIXED = ("t", "x", "y", "yaw", "odom_x", "odom_y", "odom_yaw")
TAIL = ("state", "fired", "v", "w")


def write_trace(trace: Trace, path: str) -> None:
    with open(path, "w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow([*FIXED, *(f"ground_{s}" for s in trace.sensors), *TAIL])
        for i in range(len(trace.t)):
            o = trace.odom[i]
            out.writerow([f"{trace.t[i]:.4f}", f"{trace.x[i]:.6f}", f"{trace.y[i]:.6f}", f"{trace.yaw[i]:.6f}",
                          f"{o[0]:.6f}", f"{o[1]:.6f}", f"{o[2]:.6f}", *map(int, trace.readings[i]),
                          trace.state[i], trace.fired[i] or "", repr(float(trace.v[i])), repr(float(trace.w[i]))])


def read_trace(path: str) -> Trace:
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
