"""Recorded runs as CSV: what `thymio-fsm run --trace` writes, what a robot log can be turned into,
and what `thymio-fsm replay` reads.

Columns: t, then optionally x, y, yaw (the true pose, when known), odom_x, odom_y, odom_yaw,
one ground_<sensor> per sensor, then state, fired, v, w (the decisions that were taken).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass

from .errors import DefinitionError, Location, Problem

REQUIRED = ("t", "odom_x", "odom_y", "odom_yaw", "state", "fired", "v", "w")
MAX_ROWS = 5_000_000


@dataclass
class RecordedTick:
    t: float
    pose: tuple  # odometry (x, y, yaw)
    ground: dict  # sensor name -> reading
    state: str
    fired: str | None
    v: float
    w: float


def read_trace(path: str) -> list[RecordedTick]:
    """Read a trace CSV; a malformed file is a DefinitionError naming the row and column."""
    out = []
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        try:
            head = next(reader)
        except StopIteration:
            raise DefinitionError([Problem(Location(path, 1, 1), "empty trace: expected a header row")]) from None
        missing = [c for c in REQUIRED if c not in head]
        if missing:
            raise DefinitionError([Problem(Location(path, 1, 1), f"trace header lacks {', '.join(missing)}; "
                                                                 f"expected columns {', '.join(REQUIRED)} and ground_*")])
        col = {h: i for i, h in enumerate(head)}
        sensors = [h[len("ground_"):] for h in head if h.startswith("ground_")]
        for line, row in enumerate(reader, start=2):
            if len(out) >= MAX_ROWS:
                break
            if len(row) != len(head):
                raise DefinitionError([Problem(Location(path, line, 1), f"{len(row)} fields, expected {len(head)}")])
            try:
                nums = {k: float(row[col[k]]) for k in ("t", "odom_x", "odom_y", "odom_yaw", "v", "w")}
                ground = {s: float(row[col[f"ground_{s}"]]) for s in sensors}
            except ValueError as exc:
                raise DefinitionError([Problem(Location(path, line, 1), f"not a number: {exc}")]) from None
            if not all(math.isfinite(v) for v in nums.values()):
                raise DefinitionError([Problem(Location(path, line, 1), "non-finite value")])
            out.append(RecordedTick(nums["t"], (nums["odom_x"], nums["odom_y"], nums["odom_yaw"]), ground,
                                    row[col["state"]], row[col["fired"]] or None, nums["v"], nums["w"]))
    return out


def write_trace(path: str, sensors, rows) -> None:
    """rows: (t, true pose or None, odometry pose, readings, state, fired, v, w) per tick."""
    with open(path, "w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["t", "x", "y", "yaw", "odom_x", "odom_y", "odom_yaw", *(f"ground_{s}" for s in sensors),
                      "state", "fired", "v", "w"])
        # full float precision (repr): a replay must see exactly what the controller saw
        for t, true, odom, readings, state, fired, v, w in rows:
            tx = [repr(float(c)) for c in true] if true is not None else ["", "", ""]
            out.writerow([repr(float(t)), *tx, *(repr(float(c)) for c in odom), *(int(r) for r in readings), state,
                          fired or "", repr(float(v)), repr(float(w))])
