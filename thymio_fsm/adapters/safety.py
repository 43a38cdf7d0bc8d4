"""What keeps a real robot safe whatever its link does: a watchdog on stale data, and wheel
saturation that keeps the curvature the machine asked for. Pure logic, used by every adapter."""
from __future__ import annotations

import math
from ..errors import UsageError

STALE_PERIODS = 3  # control periods without a fresh reading (or odometry) before the motors stop


class Watchdog:
    """Tracks when each input (``ground``, ``odometry``) last arrived fresh.

    ``stale(now)`` names the input that has been silent longer than ``periods`` control periods,
    or returns None. ``on_stale(message)`` is called once when the robot must stop, and
    ``on_fresh(message)`` once when every input is fresh again.
    """

    def __init__(self, period: float, inputs=("ground", "odometry"), periods: int = STALE_PERIODS,
                 on_stale=None, on_fresh=None):
        if not (isinstance(periods, int) and periods >= 1) or not period > 0:
            raise UsageError(f"a watchdog needs a positive period and a whole number of periods >= 1, "
                             f"got {period!r} and {periods!r}")
        self.period, self.periods, self.limit = period, periods, period * periods
        self.last = {name: None for name in inputs}
        self.on_stale, self.on_fresh = on_stale, on_fresh
        self.stopped = False
        self.started_at = None

    def fresh(self, name: str, now: float) -> None:
        self.last[name] = now

    def stale(self, now: float) -> str | None:
        if self.started_at is None:
            self.started_at = now
        worst, age = None, 0.0
        for name, t in self.last.items():
            a = now - (self.started_at if t is None else t)
            if a > self.limit and a >= age:
                worst, age = name, a
        if worst is not None:
            if not self.stopped and self.on_stale is not None:
                self.on_stale(f"no fresh {worst} for {age:.2f} s ({self.periods} periods of {self.period:g} s): "
                              "motors stopped until it comes back")
            self.stopped = True
            return worst
        if self.stopped and self.on_fresh is not None:
            self.on_fresh("fresh data again: driving on")
        self.stopped = False
        return None


def saturate(left: float, right: float, limit: float) -> tuple[float, float]:
    """Scale both wheel speeds by one factor so that neither exceeds ``limit``: the robot keeps the
    curvature (v / w) the machine asked for and only goes slower, where clipping each wheel on
    its own would turn it onto another arc."""
    if not (math.isfinite(left) and math.isfinite(right)):
        raise UsageError(f"wheel speeds must be finite, got {left}, {right}")
    biggest = max(abs(left), abs(right))
    if biggest <= limit or biggest == 0.0:
        return left, right
    k = limit / biggest
    return left * k, right * k


def saturate_twist(v: float, w: float, wheel_base: float, limit: float) -> tuple[float, float]:
    """(v, w) scaled together so that both wheels stay within ``limit``."""
    left, right = saturate(v - 0.5 * wheel_base * w, v + 0.5 * wheel_base * w, limit)
    return 0.5 * (left + right), (right - left) / wheel_base


__all__ = ["STALE_PERIODS", "Watchdog", "saturate", "saturate_twist"]
