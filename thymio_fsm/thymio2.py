"""The Thymio II's own figures, which the tethered adapter and the Aseba compiler both use (each
line names its source)."""
from __future__ import annotations

SPEED_PER_UNIT = 0.000332  # m/s per motor unit: 500 -> 16.6 cm/s (Enki's Thymio2; Playground: measured, docs/aseba.md)
WHEEL_BASE = 0.094  # m (Enki's Thymio2)
TARGET_LIMIT = 500  # the documented motor target range

__all__ = ["SPEED_PER_UNIT", "WHEEL_BASE", "TARGET_LIMIT"]
