"""``thymio-fsm compare A B``: two runs side by side, and where they first part.

A and B are each a trace (a CSV from ``run --trace``) or a machine. Two machines run on the same
track, robot, seed and start; a trace and a machine, the machine under the conditions the trace
was recorded with (its sidecar, thymio_fsm/trace_meta.py): a machine against its edit on the same
seed. Laps are judged on the track again, as a run judges them (sim/judge/metrics.py).

Where they first part is two ticks: the first at which their decisions differ (state, transition
or command), and the first at which their true paths are more than ``APART`` apart.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.judge.metrics import LapJudge, summarize

APART = 0.01  # m: two paths closer than this are the same path


@dataclass
class Side:
    label: str  # what the user gave: the file, and for a machine its name
    run: object  # sim.engine.run.Run, its laps judged on the track


@dataclass
class Parting:
    decision: int | None  # first tick whose state, transition or command differs
    path: int | None  # first tick whose true positions are more than APART apart
    ticks: int  # ticks compared (the shorter run's)
    same_clock: bool  # both ticked at the same instants (else nothing tick by tick)


def judged(track, trace, robot, seed=0, start=None, config=None):
    """A Run of a recorded trace, its laps judged on ``track`` as a run's are."""
    from sim.engine.run import Run
    laps = []
    period = float(np.median(np.diff(trace.t))) if len(trace.t) > 1 else 0.1
    if track.can_count_laps and len(trace.t):
        judge = LapJudge(track, 1, period)
        judge.feed(trace.x, trace.y, trace.yaw)
        laps = judge.laps[0]
    start = start or ((float(trace.x[0]), float(trace.y[0]), float(trace.yaw[0])) if len(trace.t) else track.start)
    return Run(trace, laps, summarize(track, trace, laps), seed, tuple(start), config, track, robot)


def parting(a, b) -> Parting:
    """Where two traces first differ: in their decisions, and in their paths."""
    n = min(len(a.t), len(b.t))
    same_clock = n > 0 and bool(np.allclose(a.t[:n], b.t[:n], rtol=0, atol=1e-9))
    if not same_clock:
        return Parting(None, None, n, False)
    decision = next((k for k in range(n) if (a.state[k], a.fired[k]) != (b.state[k], b.fired[k])
                     or a.v[k] != b.v[k] or a.w[k] != b.w[k]), None)
    far = np.flatnonzero(np.hypot(a.x[:n] - b.x[:n], a.y[:n] - b.y[:n]) > APART)
    return Parting(decision, int(far[0]) if len(far) else None, n, True)


def describe(p: Parting, a: Side, b: Side) -> list[str]:
    """The parting, in words, with what each side did there."""
    if not p.same_clock:
        return ["the two runs do not tick at the same instants (another control rate): no tick-by-tick comparison"]
    ta, tb = a.run.trace, b.run.trace
    out = []
    if p.decision is None:
        out.append(f"the same decisions on all {p.ticks} ticks both have")
    else:
        k = p.decision
        out.append(f"first different decision at tick {k} (t = {ta.t[k]:.2f} s):")
        for side, tr in ((a, ta), (b, tb)):
            out.append(f"  {side.label}: state {tr.state[k]}, fired {tr.fired[k] or '-'}, v={tr.v[k]:.4g} m/s "
                       f"w={tr.w[k]:.4g} rad/s")
    if p.path is None:
        out.append(f"the paths stay within {100 * APART:g} cm of each other")
    else:
        k = p.path
        out.append(f"the paths part (more than {100 * APART:g} cm) at tick {k} (t = {ta.t[k]:.2f} s)")
    if len(ta.t) != len(tb.t):
        out.append(f"{a.label} has {len(ta.t)} ticks, {b.label} {len(tb.t)}")
    return out


def lap_table(a: Side, b: Side) -> list[str]:
    """Both runs' laps side by side."""
    head = f"{'lap':>4}  {'A time s':>9} {'A good':>6}  {'B time s':>9} {'B good':>6}"
    lines = [head]
    for i in range(max(len(a.run.laps), len(b.run.laps))):
        cells = []
        for side in (a, b):
            if i < len(side.run.laps):
                lap = side.run.laps[i]
                cells.append(f"{lap.time:>9.1f} {'yes' if lap.good else 'NO':>6}")
            else:
                cells.append(f"{'-':>9} {'-':>6}")
        lines.append(f"{i + 1:>4}  {cells[0]}  {cells[1]}")
    for name, side in (("A", a), ("B", b)):
        s = side.run.summary
        lines.append(f"{name}: {side.label}: {s['good_laps']}/{s['laps']} good laps, {s['sim_time_s']:.0f} s")
    return lines


def plot(a: Side, b: Side, p: Parting, path: str) -> None:
    """Both paths over the track, and a mark where they first part."""
    from matplotlib.lines import Line2D

    from sim.view.plot import _crop, _draw_robot, _draw_track, _figure, _pyplot, _save
    plt = _pyplot()
    run = a.run
    fig, ax = _figure(run.track, plt)
    _draw_track(ax, run.track, plt)
    styles = ((a, "#1b4f9c", "-"), (b, "#d2691e", "--"))
    handles = []
    for side, colour, ls in styles:
        tr = side.run.trace
        ax.plot(tr.x, tr.y, ls, color=colour, lw=1.1)
        s = side.run.summary
        handles.append(Line2D([], [], color=colour, ls=ls, lw=2,
                              label=f"{side.label}: {s['good_laps']}/{s['laps']} good laps"))
    for k, marker, what in ((p.decision, "o", "first different decision"), (p.path, "s", "paths part")):
        if k is not None:
            ax.plot(run.trace.x[k], run.trace.y[k], marker, ms=9, mfc="none", mec="crimson", mew=2)
            handles.append(Line2D([], [], color="crimson", marker=marker, ls="", mfc="none", mew=2,
                                  label=f"{what}, t = {run.trace.t[k]:.1f} s"))
    _draw_robot(ax, run.start, run.robot, plt)
    world = run.summary.get("simulator", "kinematic")
    ax.set_title(f"A: {a.label}  vs  B: {b.label}\non {run.track.name}, "
                 f"{run.robot.name if run.robot else 'robot'}, {world} simulator", fontsize=9)
    xs = np.concatenate([a.run.trace.x, b.run.trace.x])
    ys = np.concatenate([a.run.trace.y, b.run.trace.y])
    _crop(ax, run.track, xs, ys)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    _save(fig, ax, path, plt)


def other_path(b: Side, p: Parting) -> dict:
    """What the viewer page draws of B beside A: its path and pose, its name, the parting ticks."""
    tr = b.run.trace
    return {"label": b.label, "x": [round(float(v), 4) for v in tr.x], "y": [round(float(v), 4) for v in tr.y],
            "yaw": [round(float(v), 4) for v in tr.yaw], "decision": p.decision, "path": p.path,
            "state": list(tr.state)}


__all__ = ["Side", "Parting", "judged", "parting", "describe", "lap_table", "plot", "other_path", "APART"]
