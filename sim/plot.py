"""Pictures of runs: the only module that imports matplotlib, and only when called."""
from __future__ import annotations

import math

import numpy as np


def _floor_rgb(track):
    """The raster in the colours a person expects (blue lanes, red corners), not as grey values."""
    palette = {862: (0.35, 0.55, 0.95), 730: (0.9, 0.3, 0.3), 672: (0.3, 0.75, 0.4), 1023: (0.96, 0.96, 0.94)}
    r = track.raster
    img = np.empty(r.shape + (3,), dtype=np.float32)
    grey = (r / 1023.0)[..., None]
    img[:] = grey * 0.9
    for value, rgb in palette.items():
        img[r == value] = rgb
    return img


def plot_run(run, path: str, title: str | None = None) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .metrics import MIDDLE

    track, trace = run.track, run.trace
    fig, ax = plt.subplots(figsize=(7.5, 7.5), dpi=110)
    x0, x1, y0, y1 = track.extent
    step = max(1, int(0.004 / track.resolution))  # draw at 4 mm: plenty for a picture, quick to render
    ax.set_facecolor(_floor_rgb(track)[0, 0])  # beyond the raster the floor goes on
    ax.imshow(_floor_rgb(track)[::step, ::step], origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    for lane in track.lanes:  # the judged band: middle third of the lane over its central 60 %
        ax_, ay = lane.start
        dx, dy = lane.direction
        nx, ny = -dy, dx
        blue = lane.length - lane.width
        a = lane.width / 2 + 0.2 * blue
        b = lane.width / 2 + 0.8 * blue
        h = lane.width * MIDDLE
        poly = [(ax_ + dx * a + nx * h, ay + dy * a + ny * h), (ax_ + dx * b + nx * h, ay + dy * b + ny * h),
                (ax_ + dx * b - nx * h, ay + dy * b - ny * h), (ax_ + dx * a - nx * h, ay + dy * a - ny * h)]
        ax.add_patch(plt.Polygon(poly, fill=False, ls=":", lw=0.8, ec="k", alpha=0.6))
    cmap = plt.get_cmap("viridis")
    bounds = [0] + [int(np.searchsorted(trace.t, lap.t_end)) for lap in run.laps] + [len(trace.t) - 1]
    n_laps = max(1, len(run.laps))
    for i in range(len(bounds) - 1):
        a, b = bounds[i], bounds[i + 1] + 1
        colour = cmap(i / n_laps) if i < len(run.laps) + 1 else "k"
        ax.plot(trace.x[a:b], trace.y[a:b], lw=0.9, color=colour, alpha=0.9)
    # bad lanes: a cross where each bad lap left the band furthest
    for lap in run.laps:
        if lap.good:
            continue
        a = int(np.searchsorted(trace.t, lap.t_start))
        b = int(np.searchsorted(trace.t, lap.t_end)) + 1
        for lane_i in lap.bad_lanes(track.lane_width):
            lane = track.lanes[lane_i]
            along, lat = lane.frame(trace.x[a:b], trace.y[a:b])
            blue = lane.length - lane.width
            inside = (along >= lane.width / 2 + 0.2 * blue) & (along <= lane.width / 2 + 0.8 * blue) \
                & (np.abs(lat) < lane.length / 2)
            if inside.any():
                j = np.flatnonzero(inside)[np.argmax(np.abs(lat[inside]))]
                ax.plot(trace.x[a + j], trace.y[a + j], "x", color="crimson", ms=7, mew=2)
    sx, sy, syaw = run.start
    outline = run.robot.outline if run.robot and run.robot.outline else ((0.08, 0), (-0.03, 0.05), (-0.03, -0.05))
    c, s = math.cos(syaw), math.sin(syaw)
    body = [(sx + c * px - s * py, sy + s * px + c * py) for px, py in outline]
    ax.add_patch(plt.Polygon(body, fc="white", ec="k", lw=1.2, alpha=0.9, zorder=5))
    ax.annotate("", xy=(sx + 0.12 * c, sy + 0.12 * s), xytext=(sx, sy),
                arrowprops=dict(arrowstyle="->", lw=1.5), zorder=6)
    summ = run.summary
    ax.set_title(title or f"{summ['good_laps']}/{summ['laps']} good laps "
                 f"({100 * summ['good_fraction']:.0f} %), seed {run.seed}, {summ['sim_time_s']:.0f} s simulated",
                 fontsize=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
