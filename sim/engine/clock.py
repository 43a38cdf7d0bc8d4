"""The tick arithmetic every engine shares, written once: the single run (run.py), the batch
(batch.py), Enki's world (enki.py) and the run-size check (sim/cli/common.py) all count a run's
ticks, physics sub-steps and sensor samples here, so they cannot drift apart."""
from __future__ import annotations

import math
from dataclasses import dataclass


def physics_steps(control_rate: float, physics_dt: float) -> int:
    """The physics steps of one control tick (at least one)."""
    return max(1, int(round(1.0 / control_rate / physics_dt)))


@dataclass(frozen=True)
class Ticks:
    """A run's clock: ``period`` s a control tick, ``n_sub`` physics steps of ``sub_dt`` s in it,
    the ground sensors sampled every ``sample_every`` ticks (a profile's sensor_rate below the
    control rate), and ``last`` the final tick of a run of ``max_time`` s."""

    period: float
    n_sub: int
    sub_dt: float
    sample_every: int
    last: int

    @classmethod
    def of(cls, config, robot, max_time: float = 0.0) -> Ticks:
        """The clock of ``config`` (its control rate filled in: engine.run.for_robot) for ``robot``."""
        rate = config.control_rate
        period = 1.0 / rate
        n_sub = physics_steps(rate, config.physics_dt)
        sample_every = max(1, int(round(rate / robot.sensor_rate))) if robot.sensor_rate < rate else 1
        return cls(period, n_sub, period / n_sub, sample_every, int(math.ceil(max_time * rate)))


__all__ = ["physics_steps", "Ticks"]
