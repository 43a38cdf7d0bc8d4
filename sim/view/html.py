"""``--html``: one self-contained page that plays a run back: no network, no files beside it.

The page is this module's template, the run's data as one JSON object, and the floor as a PNG
data URL; sim/view/viewer.js draws and plays it. Its Content-Security-Policy forbids every request, so a
page that tried to fetch anything would fail loudly in the browser (tests/sim/test_viewer.py drives it
in headless Chromium).
"""
from __future__ import annotations

import base64
import json
import math
import os
import re
import struct
import zlib

import numpy as np

from thymio_fsm.errors import UsageError

from sim.judge.metrics import judged_points
from sim.view.plot import _floor_rgb, view_limits
from sim.world.robot import THYMIO_HULL

# a state's colour on the trail, the timeline and the legend: tab10, then its lighter half
STATE_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                 "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94")
PIXEL = 0.004  # m: the floor picture's pixel (the raster is finer; 4 mm is plenty to look at)


def png_data_url(rgb: np.ndarray) -> str:
    """A PNG of an (h, w, 3) array in 0..1, row 0 at the top, as a data: URL (zlib only)."""
    img = np.clip(np.round(rgb * 255), 0, 255).astype(np.uint8)
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[r].tobytes() for r in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _r(values, digits: int) -> list:
    return [round(float(v), digits) for v in values]


def run_data(run, machine: str = "", overrides: dict | None = None, differences=None, colours=None,
             other=None) -> dict:
    """What the page shows, as plain JSON types: the floor, the trace, the laps, the legend."""
    track, trace = run.track, run.trace
    step = max(1, int(round(PIXEL / track.resolution)))
    floor = _floor_rgb(track)[::step, ::step][::-1]  # the PNG's first row is the top
    states = list(dict.fromkeys(trace.state))
    index = {s: i for i, s in enumerate(states)}
    laps = []
    # the cross goes where the lap is judged: the nose on a path
    jx, jy = judged_points(track, trace.x, trace.y, trace.yaw)
    for lap in run.laps:
        bad = [{"stretch": lap.stretches[k] if k < len(lap.stretches) else str(k), "tick": tick,
                "offset_cm": round(100 * off, 1), "tolerance_cm": round(100 * track.stretches[k].tolerance, 1),
                "x": round(float(jx[tick]), 4), "y": round(float(jy[tick]), 4)}
               for k, tick, off in lap.worst_points(track, trace.x, trace.y, trace.yaw)]
        laps.append({"index": lap.index, "start": lap.tick_start, "end": lap.tick_end, "good": bool(lap.good),
                     "time": round(lap.time, 2), "bad": bad})
    x0, x1, y0, y1 = track.extent
    return {
        "title": f"{machine or 'run'} on {track.name}" + (
            " (" + ", ".join(f"{k}={v}" for k, v in (overrides or {}).items()) + ")" if overrides else "")
        + (f", {run.robot.name}" if run.robot else "") + (
            ", in Enki" if run.summary.get("simulator") == "Enki" else
            ", kinematic simulator" if run.summary.get("simulator") else ""),
        "seed": run.seed, "summary": {k: v for k, v in run.summary.items() if isinstance(v, (int, float, str))},
        "extent": [x0, x1, y0, y1], "view": list(view_limits(track, trace.x, trace.y)),
        "floor": png_data_url(floor),
        # the chart's dashed lines: the colours the machine classes readings by, where it is known
        "colours": {k: float(v) for k, v in (colours if colours is not None else track.colours).items()},
        "colours_from": f"machine {machine}'s colours" if colours is not None else f"track {track.name}'s colours",
        "outline": [list(p) for p in (run.robot.outline if run.robot else THYMIO_HULL)],
        "sensor_xy": [[g.x, g.y] for g in run.robot.sensors] if run.robot else [[0.072, 0.0115], [0.072, -0.0115]],
        "sensors": list(trace.sensors) or [f"s{i}" for i in range(trace.readings.shape[1])],
        "states": [{"name": s, "colour": STATE_COLOURS[i % len(STATE_COLOURS)]} for i, s in enumerate(states)],
        "t": _r(trace.t, 3), "x": _r(trace.x, 4), "y": _r(trace.y, 4), "yaw": _r(trace.yaw, 4),
        "ox": _r(trace.odom[:, 0], 4), "oy": _r(trace.odom[:, 1], 4), "oyaw": _r(trace.odom[:, 2], 4),
        "readings": [list(map(int, col)) for col in np.asarray(trace.readings).T],
        "state": [index[s] for s in trace.state], "fired": [f or "" for f in trace.fired],
        "v": _r(trace.v, 4), "w": _r(trace.w, 4), "laps": laps, "differences": differences or [],
        "other": other,  # thymio-fsm compare: B's path and pose beside this run's (sim/studies/compare.py)
        # a machine's LEDs, as [tick, row of 17] where they change (thymio_fsm.Lights.row), and its sounds
        "leds": _changes(trace.leds) if getattr(trace, "leds", None) is not None else None,
        "sounds": [[k, _sound_text(s)] for k, s in enumerate(trace.sounds or ()) if s is not None] or None,
        "obstacles": _obstacles(track),
        # where each collision began (a tick), and how many, where the world counts them
        "contacts": [int(k) for k in getattr(run, "contacts", ()) if k < len(trace.t)],
        "collisions": run.summary.get("collisions"),
        "prox": _proximity(trace),
        "robots": None,  # a scene's other robots (scene_data)
    }


def _obstacles(track) -> dict | None:
    """The track's boxes (corners) and cylinders (x, y, radius), as the page draws them."""
    ob = getattr(track, "obstacles", None)
    if ob is None:
        return None
    return {"polygons": [[_r(p, 4) for p in np.asarray(poly)] for poly in ob.polygons],
            "cylinders": [_r(c, 4) for c in ob.cylinders]}


def _proximity(trace) -> dict | None:
    """The proximity sensors the machine reads: each one's place and heading on the robot, and its
    reading at every tick; the page draws each as a ray to the distance its reading means."""
    from thymio_fsm.toolkit import PROXIMITY

    from sim.physics.proximity import C, M, RANGE, SENSORS, X0
    names = [n for n in getattr(trace, "inputs", ()) if n in PROXIMITY]
    if not names or trace.input_values is None:
        return None
    cols = [list(trace.inputs).index(n) for n in names]
    return {"names": names, "sensors": [_r(SENSORS[PROXIMITY.index(n)], 4) for n in names],
            "values": [[int(round(v)) for v in trace.input_values[:, c]] for c in cols],
            "response": [M, X0, C], "range": RANGE}


def scene_data(runs, names, scene_name: str) -> dict:
    """The page of a scene: robot 1's run, with every other robot's path, pose and LEDs beside it."""
    data = run_data(runs[0], machine=names[0])
    data["title"] = f"{scene_name}: {len(runs)} robots on {runs[0].track.name}"
    data["robots"] = [{"name": f"robot {k + 2}, {name}", "x": _r(r.trace.x, 4), "y": _r(r.trace.y, 4),
                       "yaw": _r(r.trace.yaw, 4),
                       "leds": _changes(r.trace.leds) if r.trace.leds is not None else None,
                       "colour": STATE_COLOURS[(k + 1) % len(STATE_COLOURS)]}
                      for k, (r, name) in enumerate(zip(runs[1:], names[1:]))]
    return data


def _changes(leds) -> list:
    """[tick, row] at the first tick and wherever the LED row changes: a run's LEDs change seldom."""
    out, last = [], None
    for k, row in enumerate(np.asarray(leds).tolist()):
        if row != last:
            out.append([k, row])
            last = row
    return out


def _sound_text(sound) -> str:
    return f"system {int(sound.value)}" if sound.kind == "system" else f"{sound.value:g} Hz, {sound.duration:g} s"


def render(data: dict) -> str:
    """The page: the template with the data and the script in it."""
    here = os.path.dirname(__file__)
    with open(os.path.join(here, "viewer.html"), encoding="utf-8") as fh:
        page = fh.read()
    with open(os.path.join(here, "viewer.js"), encoding="utf-8") as fh:
        script = fh.read()
    # no '<', '>' or '&' in the JSON at all ('</script>' would end its element, '<!--' change how the
    # browser reads it): JSON spells them \u003c, \u003e and \u0026, which JSON.parse turns back
    blob = (json.dumps(data, separators=(",", ":"), allow_nan=False)
            .replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026"))
    parts = {"/*TITLE*/": _escape(data["title"]), "/*DATA*/": blob, "/*SCRIPT*/": script}
    # one pass over the template: what is put in is never searched for placeholders again, so a
    # machine named '/*SCRIPT*/' or '*/' stays a name
    return re.sub(r"/\*(?:TITLE|DATA|SCRIPT)\*/", lambda m: parts[m.group(0)], page)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


def write_html(run, path: str, machine: str = "", overrides: dict | None = None, differences=None,
               colours=None, other=None, data: dict | None = None) -> None:
    """Write the page for ``run`` to ``path``; ``colours``: the machine's, drawn on the chart; ``other``:
    a second run drawn beside it (sim/studies/compare.py's other_path); ``data``: the page's data
    made already (scene_data)."""
    data = data or run_data(run, machine, overrides, differences, colours, other)
    for key in ("x", "y", "yaw", "ox", "oy", "oyaw", "v", "w"):
        if any(not math.isfinite(v) for v in data[key]):
            raise UsageError(f"the run's {key} has a value that is not finite; it cannot be drawn")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(render(data))


def replay_page(trace_path: str, out: str, track_name: str, machine: str, differences: list) -> None:
    """``thymio-fsm replay ... --html``: the recorded trace played back on its track, with the
    recorded and the replayed decision side by side at every tick where they differ."""
    from thymio_fsm.toolkit import write_via_temp

    from sim.engine.run import Run
    from sim.engine.traceio import read_trace
    from sim.world.track import load_track
    trace = read_trace(trace_path)
    track = load_track(track_name)
    start = (float(trace.x[0]), float(trace.y[0]), float(trace.yaw[0])) if len(trace.t) else track.start
    run = Run(trace, [], {"ticks": len(trace.t), "differences": len(differences)}, 0, start, None, track, None)
    write_via_temp(out, lambda tmp: write_html(run, tmp, machine=f"replay of {machine}", differences=differences))


__all__ = ["write_html", "run_data", "scene_data", "render", "png_data_url", "replay_page"]
