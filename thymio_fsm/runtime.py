"""The values a controller exchanges with a robot: observations in, commands out."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, NamedTuple, Sequence

# a Thymio ground sensor's range (THYMIO.md): every reading the language, a trace or a simulator holds
READING_LOW, READING_HIGH = 0, 1023


@dataclass(frozen=True, slots=True)  # slots: made every tick, and a frozen one with slots costs 0.4 µs less
class Observation:
    """What the robot knows at one control tick.

    ``ground`` maps sensor names to raw readings (0..1023), or lists them in the
    machine's sensor order; ``pose`` is the odometry estimate (x m, y m, yaw rad);
    ``inputs`` the machine's other inputs (``spec.inputs``: proximity readings, buttons and tap
    as 0 or 1), by name or in that order; a machine that declares none ignores them.
    """

    t: float
    ground: Mapping[str, float] | Sequence[float]
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inputs: Mapping[str, float] | Sequence[float] = ()


class Command(NamedTuple):
    """What to do until the next tick: forward speed v (m/s), turn rate w (rad/s, counter-clockwise)."""

    v: float
    w: float
    state: str
    fired: str | None = None  # label of the transition taken this tick, if any
    fault: str | None = None  # set when the machine stopped the robot instead of driving it

    def wheel_speeds(self, wheel_base: float) -> tuple[float, float]:
        """(left, right) wheel speeds in m/s for a differential drive with this axle track."""
        half = 0.5 * wheel_base * self.w
        return self.v - half, self.v + half


class TraceEntry(NamedTuple):
    t: float
    state: str
    fired: str | None
    v: float
    w: float


__all__ = ["Observation", "Command", "TraceEntry"]
