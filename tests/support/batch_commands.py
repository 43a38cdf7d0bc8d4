"""The numpy batch ticked over many robots' own readings and inputs, each robot's commands as
Commands (with their LEDs): what the firmware-port tests hold to the port, robot by robot."""
from __future__ import annotations

import numpy as np

import thymio_fsm
from thymio_fsm.backends.numpy import BatchController


def batch_commands(spec, ground, inputs, dt: float) -> list[list]:
    """``ground`` (ticks, robots, sensors) and ``inputs`` (ticks, robots, inputs): every robot's
    Command on every tick, from one BatchController of them all."""
    ticks, n = ground.shape[:2]
    batch = BatchController(spec, n)
    out = [[] for _ in range(n)]
    for k in range(ticks):
        v, w = batch.step(k * dt, ground[k].astype(float), np.zeros((n, 3)), inputs[k].astype(float))
        lit = batch.lights()
        for i in range(n):
            out[i].append(thymio_fsm.Command(float(v[i]), float(w[i]), "", None, None,
                                             thymio_fsm.Lights.of_row(lit[:, i].tolist())))
    return out


__all__ = ["batch_commands"]
