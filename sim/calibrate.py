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

from thymio_fsm.errors import DefinitionError, Location, Problem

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
    from .floor import blurred
    sigma = clearance / 2.5
    soft = blurred(track, sigma, 2 * clearance)
    out = {}
    for name, value in track.colours.items():
        mask = (track.raster == value) & (np.abs(soft - value) < 0.5)
        out[name] = np.flatnonzero(mask.reshape(-1))
    return out


def from_track(track, robot, samples: int, rng: np.random.Generator) -> dict:
    """Readings of the robot's first sensor placed at random points well inside each colour."""
    from .floor import GroundSensors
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
                if line > MAX_TRACE_ROWS:
                    break
                if len(row) != len(head):
                    fail(line, f"{len(row)} fields, expected {len(head)}")
                try:
                    values = {i: float(row[i]) for i in ground}
                except ValueError:
                    fail(line, "a ground reading is not a number")
                if labelled:
                    out.setdefault(row[col["label"]], []).extend(values.values())
                    continue
                x, y, yaw = (float(row[col[k]]) for k in ("x", "y", "yaw"))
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


def colours_block(stats: dict, tolerance: float, why: str, source: str) -> str:
    lines = [f"# measured by thymio-fsm calibrate from {source}", "colours:"]
    width = max(len(n) for n in stats)
    for s in stats.values():
        lines.append(f"  {s.name}: {s.reading:<5}{' ' * (width - len(s.name))}  # sd {s.sd:.1f}, {s.low}..{s.high}, "
                     f"{s.n} readings")
    lines.append(f"colour_tolerance: {tolerance:g}   # {why}")
    return "\n".join(lines) + "\n"


def machine_file(machine: str, out_path: str, block: str, overrides: dict) -> str:
    """A machine that extends ``machine`` with the measured colours (and any params to set)."""
    rel = os.path.relpath(os.path.abspath(machine), os.path.dirname(os.path.abspath(out_path)) or ".")
    name = os.path.splitext(os.path.basename(out_path))[0]
    text = f"extends: {rel}\nname: {name}\n" + block
    if overrides:
        text += "params:\n" + "".join(f"  {k}: {v}\n" for k, v in overrides.items())
    return text
