"""Pictures of runs and tracks: the only module that imports matplotlib, and only when called."""
from __future__ import annotations

import math

import numpy as np

from thymio_fsm.toolkit import READING_HIGH

from sim.judge.metrics import judged_points

MAX_LAP_ENTRIES = 12  # laps listed one by one in a run's legend; more get a colour bar
# what a person expects each named colour to look like; other names are drawn as their grey level
PALETTE = {"blue": (0.35, 0.55, 0.95), "red": (0.9, 0.3, 0.3), "green": (0.3, 0.75, 0.4),
           "black": (0.1, 0.1, 0.1), "white": (0.97, 0.97, 0.95), "floor": (0.96, 0.96, 0.94),
           "yellow": (0.95, 0.85, 0.3), "grey": (0.6, 0.6, 0.6), "gray": (0.6, 0.6, 0.6)}


def _floor_rgb(track):
    """The raster in the colours its names say (blue lanes, red corners), not as grey values."""
    r = track.raster
    img = np.empty(r.shape + (3,), dtype=np.float32)
    img[:] = (r / float(READING_HIGH))[..., None] * 0.9
    for name, value in track.colours.items():
        if name in PALETTE:
            img[r == value] = PALETTE[name]
    return img


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _draw_track(ax, track, plt):
    x0, x1, y0, y1 = track.extent
    step = max(1, int(0.004 / track.resolution))  # draw at 4 mm: plenty for a picture, quick to render
    img = _floor_rgb(track)
    ax.set_facecolor(tuple(img[0, 0]))  # beyond the raster the floor goes on
    ax.imshow(img[::step, ::step], origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    obstacles = getattr(track, "obstacles", None)
    if obstacles is not None:  # what the proximity sensors see and what stops the robot (sim/world/obstacles.py)
        for poly in obstacles.polygons:
            ax.add_patch(plt.Polygon(poly, closed=True, facecolor="0.45", edgecolor="0.2", lw=0.8, zorder=3))
        for cx, cy, r in obstacles.cylinders:
            ax.add_patch(plt.Circle((cx, cy), r, facecolor="0.45", edgecolor="0.2", lw=0.8, zorder=3))
    for st in track.stretches:  # the judged band: where the robot's centre must stay on a good lap
        s = np.linspace(st.lo, st.hi, max(2, int((st.hi - st.lo) / 0.01)))
        x, y, h = track.centreline.at(s)
        nx, ny = -np.sin(h), np.cos(h)
        for side in (1, -1):
            ax.plot(x + side * st.tolerance * nx, y + side * st.tolerance * ny, ":", lw=0.8, color="k", alpha=0.6)


def _draw_robot(ax, pose, robot, plt):
    """The robot to scale at ``pose``: its body and its ground sensors (a Thymio II's without a profile)."""
    from sim.world.robot import THYMIO_HULL
    sx, sy, syaw = pose
    outline = robot.outline if robot is not None else THYMIO_HULL
    sensors = [(g.x, g.y) for g in robot.sensors] if robot is not None else [(0.072, 0.0115), (0.072, -0.0115)]
    c, s = math.cos(syaw), math.sin(syaw)
    body = [(sx + c * px - s * py, sy + s * px + c * py) for px, py in outline]
    ax.add_patch(plt.Polygon(body, fc="white", ec="k", lw=1.2, alpha=0.9, zorder=5))
    for gx, gy in sensors:
        ax.plot(sx + c * gx - s * gy, sy + s * gx + c * gy, "o", ms=2.5, color="k", zorder=6)
    ax.annotate("", xy=(sx + 0.12 * c, sy + 0.12 * s), xytext=(sx, sy),
                arrowprops=dict(arrowstyle="->", lw=1.5), zorder=6)


def _figure(track, plt):
    x0, x1, y0, y1 = track.extent
    aspect = (y1 - y0) / (x1 - x0)
    return plt.subplots(figsize=(7.5, max(3.0, min(7.5, 7.5 * aspect + 0.6))), dpi=110)


def plot_track(track, path: str) -> None:
    """A preview of a track: the floor, the judged bands and the default start."""
    plt = _pyplot()
    fig, ax = _figure(track, plt)
    _draw_track(ax, track, plt)
    _draw_robot(ax, track.start, None, plt)
    colours = ", ".join(f"{k} {v}" for k, v in track.colours.items())
    ax.set_title(f"{track.name} ({track.kind}): {colours}", fontsize=10)
    _save(fig, ax, path, plt)


def _save(fig, ax, path, plt):
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")  # the legend sits outside the axes
    plt.close(fig)


def view_limits(track, xs, ys, margin: float = 0.08) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) around the painted track and the path, not the whole raster's empty floor."""
    r = track.raster
    painted = np.argwhere(np.abs(r - track.floor_value) > 0.5) if "floor" in track.roles else np.empty((0, 2))
    x0, x1, y0, y1 = track.extent
    if len(painted):
        (r0, c0), (r1, c1) = painted.min(axis=0), painted.max(axis=0)
        ox, oy = track.origin
        x0, x1 = ox + c0 * track.resolution, ox + (c1 + 1) * track.resolution
        y0, y1 = oy + r0 * track.resolution, oy + (r1 + 1) * track.resolution
    if len(xs):
        x0, x1 = min(x0, float(np.min(xs))), max(x1, float(np.max(xs)))
        y0, y1 = min(y0, float(np.min(ys))), max(y1, float(np.max(ys)))
    return x0 - margin, x1 + margin, y0 - margin, y1 + margin


def _crop(ax, track, xs, ys) -> None:
    x0, x1, y0, y1 = view_limits(track, xs, ys)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def plot_run(run, path: str, title: str | None = None, machine: str = "", overrides: dict | None = None,
             by_state: bool = False) -> None:
    """The run over its track: the path coloured by lap (or by state), the judged bands, a cross
    where each bad lap left a band, the start pose; a legend says which is which."""
    plt = _pyplot()
    fig, ax = run_figure(run, title, machine, overrides, by_state)
    _save(fig, ax, path, plt)


def run_figure(run, title: str | None = None, machine: str = "", overrides: dict | None = None,
               by_state: bool = False):
    """plot_run's (figure, axes), not yet saved."""
    from matplotlib.lines import Line2D
    plt = _pyplot()
    track, trace = run.track, run.trace
    fig, ax = _figure(track, plt)
    _draw_track(ax, track, plt)
    handles = []
    if by_state:
        states = list(dict.fromkeys(trace.state))
        cmap = plt.get_cmap("tab10" if len(states) <= 10 else "tab20")
        colour = {s: cmap(i % cmap.N) for i, s in enumerate(states)}
        from matplotlib import patheffects
        casing = [patheffects.withStroke(linewidth=2.6, foreground="black", alpha=0.55)]  # readable on red too
        a = 0
        for b in range(1, len(trace.t) + 1):
            if b == len(trace.t) or trace.state[b] != trace.state[a]:
                ax.plot(trace.x[a:b + 1], trace.y[a:b + 1], lw=1.2, color=colour[trace.state[a]],
                        path_effects=casing)
                a = b
        handles += [Line2D([], [], color=colour[s], lw=2, label=f"state {s}") for s in states]
    else:
        cmap = plt.get_cmap("viridis")
        bounds = [0] + [lap.tick_end for lap in run.laps] + [len(trace.t) - 1]
        n_laps = max(1, len(run.laps))
        for i in range(len(bounds) - 1):
            a, b = bounds[i], bounds[i + 1] + 1
            colour = cmap(i / n_laps) if i < len(run.laps) else "k"
            ax.plot(trace.x[a:b], trace.y[a:b], lw=0.9, color=colour, alpha=0.9)
        if run.laps and len(run.laps) <= MAX_LAP_ENTRIES:  # every lap named, good or bad
            handles += [Line2D([], [], color=cmap(i / n_laps), lw=2,
                               label=f"lap {i + 1}: {'good' if lap.good else 'BAD'}, {lap.time:.0f} s")
                        for i, lap in enumerate(run.laps)]
        elif run.laps:  # too many to list: a colour bar of the lap number
            from matplotlib.cm import ScalarMappable
            from matplotlib.colors import Normalize
            bar = fig.colorbar(ScalarMappable(Normalize(1, n_laps + 1), cmap), ax=ax, fraction=0.04, pad=0.02)
            bar.set_label(f"lap ({sum(lap.good for lap in run.laps)} of {n_laps} good)")
        if len(bounds) > len(run.laps) + 1 and bounds[-2] < bounds[-1]:
            handles.append(Line2D([], [], color="k", lw=2, label="after the last lap"))
    crosses = 0
    for lap in run.laps:  # bad stretches: a cross where each bad lap left the band furthest
        for _, tick, _ in lap.worst_points(track, trace.x, trace.y, trace.yaw):
            # at the judged point: the nose on a path (docs/tracks.md)
            ax.plot(*judged_points(track, trace.x[tick], trace.y[tick], trace.yaw[tick]), "x", color="crimson",
                    ms=7, mew=2)
            crosses += 1
    if track.stretches:
        handles.append(Line2D([], [], color="k", ls=":", lw=0.8, label="judged band (a good lap stays inside)"))
    if crosses:
        handles.append(Line2D([], [], color="crimson", marker="x", ls="", mew=2, label="where a bad lap's nose left a band" if track.judged_lead else "where a bad lap left a band"))
    handles.append(Line2D([], [], color="k", marker=">", ls="", label="start pose"))
    _draw_robot(ax, run.start, run.robot, plt)
    summ = run.summary
    asked = summ.get("laps_requested")
    setting = ", ".join(f"{k}={v}" for k, v in (overrides or {}).items())
    world = summ.get("simulator", "kinematic")
    head = (f"{machine or 'run'}{f' ({setting})' if setting else ''} on {track.name}, "
            f"{run.robot.name if run.robot else 'robot'}, {'in Enki' if world == 'Enki' else world + ' simulator'}")
    ax.set_title(title or f"{head}\n{summ['good_laps']}/{max(summ['laps'], asked or 0)} good laps "
                 f"({100 * summ['good_fraction']:.0f} %), seed {run.seed}, {summ['sim_time_s']:.0f} s simulated",
                 fontsize=10)
    _crop(ax, track, trace.x, trace.y)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return fig, ax


def plot_scene(runs, path: str, names, title: str | None = None) -> None:
    """A scene's robots over their track, each in its own colour: its path, where it started (its
    body, drawn to scale) and where it ended; the legend gives each one's laps and collisions."""
    from matplotlib.lines import Line2D
    plt = _pyplot()
    track = runs[0].track
    fig, ax = _figure(track, plt)
    _draw_track(ax, track, plt)
    cmap = plt.get_cmap("tab10")
    handles, xs, ys = [], [], []
    for k, (run, name) in enumerate(zip(runs, names)):
        tr, colour = run.trace, cmap(k % 10)
        ax.plot(tr.x, tr.y, lw=0.9, color=colour, alpha=0.85)
        _draw_robot(ax, run.start, run.robot, plt)
        ax.plot(tr.x[-1], tr.y[-1], "o", ms=6, mfc=colour, mec="k", zorder=7)
        s = run.summary
        laps = f"{s['good_laps']}/{max(s['laps'], s.get('laps_requested') or 0)} good laps" if track.can_count_laps \
            else f"{s['sim_time_s']:.0f} s"
        handles.append(Line2D([], [], color=colour, lw=2, marker="o", mec="k",
                              label=f"robot {k + 1}, {name}: {laps}, {s.get('collisions', 0)} collisions"))
        xs.append(tr.x)
        ys.append(tr.y)
    handles.append(Line2D([], [], color="k", marker="o", ls="", mfc="white", label="where each one ended"))
    ax.set_title(title or f"{len(runs)} robots on {track.name}, seed {runs[0].seed}", fontsize=10)
    _crop(ax, track, np.concatenate(xs), np.concatenate(ys))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    _save(fig, ax, path, plt)


__all__ = ["MAX_LAP_ENTRIES", "PALETTE", "plot_track", "view_limits", "plot_run", "run_figure", "plot_scene"]
