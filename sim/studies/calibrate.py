"""``thymio-fsm calibrate``: measure a floor's colours and write the ``colours:`` block a machine needs.

Three sources of readings, each giving {colour name: readings}:
- a track file, read by the simulated robot's own sensor model (footprint and noise);
- a recording: a trace CSV with a ``label`` column naming the colour under the robot, or a trace
  of a simulated run, labelled from the track by what is painted under each sensor;
- a real Thymio through tdmclient (thymio_fsm/adapters/thymio.py): put it on each colour, press Enter.
Then: each colour's mean, spread and range, and the largest tolerance that keeps the colours
apart by the check ``thymio-fsm run`` makes (2 x tolerance + 3 x noise <= the closest gap).
"""
from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

import numpy as np

from thymio_fsm import traces
from thymio_fsm.errors import DefinitionError, Location, Problem
from thymio_fsm.toolkit import READING_HIGH, READING_LOW, not_a_file
from thymio_fsm.toolkit import finite_float

EDGE_CLEARANCE = 0.015  # m: readings closer than this to another colour are blends, not the colour
MAX_TRACE_ROWS = 2_000_000


@dataclass(frozen=True)
class ColourStats:
    name: str
    n: int
    mean: float
    sd: float
    low: int
    high: int

    @property
    def reading(self) -> int:
        return int(round(self.mean))


def statistics(samples: dict) -> dict:
    out = {}
    for name, values in samples.items():
        v = np.asarray(values, dtype=float)
        if len(v) == 0:
            continue
        out[name] = ColourStats(name, len(v), float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0,
                                int(v.min()), int(v.max()))
    return out


def suggest_tolerance(stats: dict) -> tuple[float, str]:
    """(tolerance, why): the largest that keeps every pair apart by 2 x tolerance + 3 x noise."""
    noise = max((s.sd for s in stats.values()), default=0.0)
    readings = sorted(s.reading for s in stats.values())
    gaps = [b - a for a, b in zip(readings, readings[1:])]
    if not gaps:
        return 50.0, "one colour only: the default tolerance"
    gap = min(gaps)
    tol = math.floor((gap - 3 * noise) / 2)
    floor_tol = math.ceil(4 * noise)
    if tol < max(1, floor_tol):
        return float(max(1, tol)), (f"the closest colours are {gap} apart and the noise is {noise:.1f}: too close to "
                                    f"tell apart reliably (4 x noise = {floor_tol} would be needed); repaint one")
    return float(tol), (f"(closest gap {gap} - 3 x noise {noise:.1f}) / 2, at least 4 x noise ({floor_tol}): "
                        "noisy readings stay in their colour")


def interior(track, clearance: float = EDGE_CLEARANCE) -> dict:
    """For each colour name, the raster indices at least ``clearance`` from any other colour."""
    from sim.world.footprints import blurred
    sigma = clearance / 2.5
    soft = blurred(track, sigma, 2 * clearance)
    out = {}
    for name, value in track.colours.items():
        mask = (track.raster == value) & (np.abs(soft - value) < 0.5)
        out[name] = np.flatnonzero(mask.reshape(-1))
    return out


def from_track(track, robot, samples: int, rng: np.random.Generator) -> dict:
    """Readings of the robot's first sensor placed at random points well inside each colour."""
    from sim.body.floor import GroundSensors
    sensors = GroundSensors(track, robot)
    bx, by = robot.sensors[0].x, robot.sensors[0].y
    rows, cols = track.raster.shape
    out = {}
    for name, idx in interior(track).items():
        if len(idx) == 0:
            continue
        picks = idx[rng.integers(0, len(idx), samples)]
        readings = []
        for p in picks:
            i, j = divmod(int(p), cols)
            x = track.origin[0] + (j + 0.5) * track.resolution
            y = track.origin[1] + (i + 0.5) * track.resolution
            readings.append(sensors.read(x - bx, y - by, 0.0, rng.standard_normal(len(robot.sensors)))[0])
        out[name] = readings
    return out


def from_trace(path: str, track=None, robot=None) -> dict:
    """Readings of a trace CSV, labelled by its ``label`` column, or by the track under each sensor."""
    def fail(line, msg):
        raise DefinitionError([Problem(Location(path, line, 1), msg)])
    why = not_a_file(path)
    if why:
        fail(1, f"cannot read trace: it {why}")
    try:
        fh = open(path, newline="", encoding="utf-8")
    except (OSError, ValueError) as exc:
        raise DefinitionError([Problem(Location(path, 1, 1), f"cannot read trace: {getattr(exc, 'strerror', None) or exc}")]) from None
    with fh:
        reader = csv.reader(fh)
        try:
            head = next(reader)
        except (StopIteration, UnicodeDecodeError, csv.Error):
            fail(1, "expected a CSV header with ground_<sensor> columns")
        twice = traces.header_problem(head)
        if twice:
            fail(1, twice)
        ground = [i for i, h in enumerate(head) if h.startswith("ground_")]
        if not ground:
            fail(1, "no ground_<sensor> column: calibrate needs the readings")
        col = {h: i for i, h in enumerate(head)}
        labelled = "label" in col
        if not labelled and (track is None or not {"x", "y", "yaw"} <= set(col)):
            fail(1, "a trace without a 'label' column needs --track and the true pose (x, y, yaw columns, as "
                    "'thymio-fsm run --trace' writes them) to tell which colour each reading is")
        out: dict = {}
        inner = None if labelled else interior(track)
        names = [s.name for s in robot.sensors] if robot is not None else []
        offsets = {}
        if not labelled:
            for i in ground:
                sensor = head[i][len("ground_"):]
                if sensor not in names:
                    fail(1, f"column {head[i]}: robot {robot.name!r} has no sensor {sensor!r}")
                s = robot.sensors[names.index(sensor)]
                offsets[i] = (s.x, s.y)
            masks = {n: np.zeros(track.raster.size, dtype=bool) for n in inner}
            for n, idx in inner.items():
                masks[n][idx] = True
        rows, cols = track.raster.shape if track is not None else (0, 0)
        try:
            for line, row in enumerate(reader, start=2):
                if line > MAX_TRACE_ROWS:  # never a silent cut: the colours of part of a floor are not its colours
                    fail(line, f"the trace has more than {MAX_TRACE_ROWS:,} rows; calibrate from a part of it")
                if len(row) != len(head):
                    fail(line, f"{len(row)} fields, expected {len(head)}")
                values = {i: finite_float(row[i]) for i in ground}
                bad = next((i for i, v in values.items() if v is None or not READING_LOW <= v <= READING_HIGH), None)
                if bad is not None:
                    fail(line, f"column {head[bad]}: a reading is a number 0..1023, got {row[bad][:40]!r}")
                if labelled:
                    out.setdefault(row[col["label"]], []).extend(values.values())
                    continue
                pose = [finite_float(row[col[k]]) for k in ("x", "y", "yaw")]
                if None in pose:
                    k = ("x", "y", "yaw")[pose.index(None)]
                    fail(line, f"column {k}: expected a finite number, got {row[col[k]][:40]!r}")
                x, y, yaw = pose
                c, s = math.cos(yaw), math.sin(yaw)
                for i, v in values.items():
                    bx, by = offsets[i]
                    wx, wy = x + c * bx - s * by, y + s * bx + c * by
                    pi = int(math.floor((wy - track.origin[1]) / track.resolution))
                    pj = int(math.floor((wx - track.origin[0]) / track.resolution))
                    if not (0 <= pi < rows and 0 <= pj < cols):
                        continue
                    for name, m in masks.items():
                        if m[pi * cols + pj]:
                            out.setdefault(name, []).append(v)
                            break
        except (UnicodeDecodeError, csv.Error) as exc:
            fail(reader.line_num, f"not a readable CSV here: {exc}")
    return out


MAX_TOLERANCE = 511  # the language takes a colour_tolerance below 512 (lang/loader.py)


def label_problem(names, sensors=()) -> str | None:
    """Why the colour names measured cannot be a machine's colours, or None. A label becomes a key of
    'colours:', so it must be a name the language takes (not a sensor's, which reads a colour)."""
    from thymio_fsm.toolkit import NAME, RESERVED
    for name in names:
        if not isinstance(name, str) or not NAME.match(name):
            return (f"colour label {name!r} is not a colour name: a colour is named in lower-case letters, digits "
                    "and '_', starting with a letter, like blue or dark_red; relabel it in the trace")
        if name in RESERVED:
            return f"colour label {name!r} is a word of the machine language; relabel it (like {name}_colour)"
        if name in sensors:
            return (f"colour label {name!r} is the name of a sensor, which reads colours; relabel it (like "
                    f"{name}_colour)")
    return None


def _comment(text: str) -> str:
    """``text`` safe inside a one-line YAML comment: no line breaks or control characters."""
    return "".join(c if c.isprintable() else "?" for c in text)


def colours_block(stats: dict, tolerance: float, why: str, source: str) -> str:
    lines = [f"# measured by thymio-fsm calibrate from {_comment(source)}", "colours:"]
    width = max(len(n) for n in stats)
    for s in stats.values():
        lines.append(f"  {s.name}: {s.reading:<5}{' ' * (width - len(s.name))}  # sd {s.sd:.1f}, {s.low}..{s.high}, "
                     f"{s.n} readings")
    lines.append(f"colour_tolerance: {min(tolerance, MAX_TOLERANCE):g}   # {_comment(why)}")
    return "\n".join(lines) + "\n"


def machine_file(machine: str, out_path: str, block: str, overrides: dict) -> str:
    """A machine that extends ``machine`` with the measured colours (and any params to set)."""
    import json
    rel = os.path.relpath(os.path.abspath(machine), os.path.dirname(os.path.abspath(out_path)) or ".")
    # a double-quoted JSON string is a YAML string whatever the folders' names hold (': ', '#', '{')
    text = f"extends: {json.dumps(rel)}\nname: {machine_name(out_path)}\n" + block
    if overrides:
        text += "params:\n" + "".join(f"  {k}: {v}\n" for k, v in overrides.items())
    return text


def machine_name(out_path: str) -> str:
    """A machine name the language takes, from a file name: 'My Floor (v2).yaml' -> 'my_floor_v2'."""
    import re
    stem = os.path.splitext(os.path.basename(out_path))[0].lower()
    name = re.sub(r"[^a-z0-9_]+", "_", stem).strip("_")[:60] or "calibrated"
    return name if name[0].isalpha() else f"m_{name}"


def check_loads(path: str | None, text: str, machine: bool) -> None:
    """Load what calibrate is about to write (the machine file at its temporary ``path``, or the block
    in a machine of one state): a DefinitionError if it would not load, so nothing is written."""
    import thymio_fsm
    if machine:
        thymio_fsm.load_spec(path)
    else:
        thymio_fsm.loads_spec(text + "states:\n  s:\n    drive: {v: 0, w: 0}\n", "<the colours block>")


__all__ = ["EDGE_CLEARANCE", "MAX_TRACE_ROWS", "ColourStats", "statistics", "suggest_tolerance", "interior",
           "from_track", "from_trace", "MAX_TOLERANCE", "label_problem", "colours_block", "machine_file",
           "machine_name", "check_loads"]
