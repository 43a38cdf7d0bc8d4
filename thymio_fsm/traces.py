"""Recorded runs as CSV: what `thymio-fsm run --trace` writes, what a robot log can be turned into,
and what `thymio-fsm replay` reads.

Columns: t, then optionally x, y, yaw (the true pose, when known), odom_x, odom_y, odom_yaw,
one ground_<sensor> per sensor, one input_<name> per other input of a machine that has them
(a proximity reading, a button or the tap as 0 or 1), then state, fired, v, w (the decisions that
were taken).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

from .errors import DefinitionError, Location, Problem
from .inputs import not_a_file, size_of
from .runtime import READING_HIGH, READING_LOW

REQUIRED = ("t", "odom_x", "odom_y", "odom_yaw", "state", "fired", "v", "w")
MAX_ROWS = 1_000_000  # 28 hours at 10 Hz; a replay holds every row (~0.5 KB each)
MAX_BYTES = 256 * 2**20  # a full-precision row is ~120 bytes: 1 M rows and then some


@dataclass
class RecordedTick:
    t: float
    pose: tuple  # odometry (x, y, yaw)
    ground: dict  # sensor name -> reading
    state: str
    fired: str | None
    v: float
    w: float
    inputs: dict = field(default_factory=dict)  # input name -> value, where the trace has input_* columns


def header_problem(head: list) -> str | None:
    """What is wrong with a CSV header's names (a column given twice), or None."""
    seen = set()
    for name in head:
        if name in seen:
            return f"column {name!r} is in the header twice; a trace names each column once"
        seen.add(name)
    return None


def read_trace(path: str, sensors=None) -> list[RecordedTick]:
    """Read a trace CSV; a malformed file is a DefinitionError naming the row and column.

    Checked: UTF-8 text, the required columns and at least one ground_<sensor>, a number in every
    numeric field (finite), readings in 0..1023, time that never goes backwards, and at least one row.
    """
    def fail(line, col, message):
        raise DefinitionError([Problem(Location(path, line, col), message)])

    out = []
    why = not_a_file(path)
    if why:
        fail(1, 1, f"cannot read trace: it {why}")
    if size_of(path) > MAX_BYTES:
        fail(1, 1, f"the trace is {size_of(path) / 2**20:.0f} MiB, more than {MAX_BYTES // 2**20} MiB (about "
                   f"{MAX_ROWS:,} rows); replay a part of it")
    try:
        fh = open(path, newline="", encoding="utf-8")
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        fail(1, 1, f"cannot read trace: {getattr(exc, 'strerror', None) or exc}")
    with fh:
        reader = csv.reader(fh)
        line = 1
        try:
            try:
                head = next(reader)
            except StopIteration:
                fail(1, 1, "empty trace: expected a header row like t,odom_x,odom_y,odom_yaw,ground_left,...")
            twice = header_problem(head)
            if twice:
                fail(1, 1, twice)
            missing = [c for c in REQUIRED if c not in head]
            ground = [h for h in head if h.startswith("ground_")]
            if missing or not ground:
                what = ", ".join(missing + ([] if ground else ["a ground_<sensor> column"]))
                fail(1, 1, f"trace header lacks {what}; expected columns {', '.join(REQUIRED)} and ground_*")
            col = {h: i for i, h in enumerate(head)}
            names = [h[len("ground_"):] for h in ground]
            given = [h for h in head if h.startswith("input_")]
            last_t = -math.inf
            for line, row in enumerate(reader, start=2):
                if len(out) >= MAX_ROWS:  # never a silent cut: a replay of part of a run is not that run's
                    fail(line, 1, f"the trace has more than {MAX_ROWS:,} rows; replay a part of it")
                if len(row) != len(head):
                    fail(line, 1, f"{len(row)} fields, expected {len(head)} (as the header has)")
                nums = {}
                for key in ("t", "odom_x", "odom_y", "odom_yaw", "v", "w", *ground, *given):
                    cell = row[col[key]]
                    try:
                        nums[key] = float(cell)
                    except ValueError:
                        fail(line, col[key] + 1, f"column {key}: expected a number, got {cell[:40]!r}")
                    if not math.isfinite(nums[key]):
                        fail(line, col[key] + 1, f"column {key}: expected a finite number, got {cell[:40]!r}")
                for key in ground:
                    if not READING_LOW <= nums[key] <= READING_HIGH:
                        fail(line, col[key] + 1, f"column {key}: a reading is 0..1023, got {row[col[key]][:40]!r}")
                if nums["t"] < last_t:
                    fail(line, col["t"] + 1, f"time goes backwards: t={nums['t']:g} after t={last_t:g}; rows must "
                                             "be in time order")
                last_t = nums["t"]
                out.append(RecordedTick(nums["t"], (nums["odom_x"], nums["odom_y"], nums["odom_yaw"]),
                                        {s: nums[f"ground_{s}"] for s in names}, row[col["state"]],
                                        row[col["fired"]] or None, nums["v"], nums["w"],
                                        {h[len("input_"):]: nums[h] for h in given}))
        except UnicodeDecodeError as exc:
            fail(line + 1, 1, f"not UTF-8 text (byte {exc.start} of a line): a trace is a CSV text file")
        except csv.Error as exc:
            fail(reader.line_num, 1, f"not a readable CSV here: {exc}")
    if not out:
        fail(1, 1, "the trace has a header but no rows: there is nothing to replay")
    return out


def write_trace(path: str, sensors, rows, inputs=()) -> None:
    """rows: (t, true pose or None, odometry pose, readings, state, fired, v, w) per tick, and with
    ``inputs`` (the machine's other inputs' names) a ninth field: their values."""
    with open(path, "w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["t", "x", "y", "yaw", "odom_x", "odom_y", "odom_yaw", *(f"ground_{s}" for s in sensors),
                      *(f"input_{n}" for n in inputs), "state", "fired", "v", "w"])
        # full float precision (repr): a replay must see exactly what the controller saw
        for t, true, odom, readings, state, fired, v, w, *given in rows:
            tx = [repr(float(c)) for c in true] if true is not None else ["", "", ""]
            values = [repr(float(c)) for c in given[0]] if inputs else []
            out.writerow([repr(float(t)), *tx, *(repr(float(c)) for c in odom), *(int(r) for r in readings), *values,
                          state, fired or "", repr(float(v)), repr(float(w))])


__all__ = ["REQUIRED", "MAX_ROWS", "MAX_BYTES", "RecordedTick", "header_problem", "read_trace", "write_trace"]
