"""A robot that follows a track's centre-line exactly, for the lap judge's tests."""
from __future__ import annotations

import numpy as np


def follow(track, laps, offset=0.0, step=0.005, stop_after=None):
    """A robot driving the centre-line (shifted ``offset`` to its left) from the track's start,
    heading along it, one sample per ``step`` metres; still from lap ``stop_after`` on. The point
    on the line is the one the track judges (its ``judged_at``): the axle, or the nose ahead of it."""
    line = track.centreline
    s0 = line.project(track.start[0], track.start[1])[0]
    s = s0 + np.arange(0.0, laps * line.length + 0.3, step)
    if stop_after is not None:
        s = np.minimum(s, s0 + stop_after * line.length - step)
    x, y, h = line.at(s)
    x, y = x - np.sin(h) * offset, y + np.cos(h) * offset
    lead = getattr(track, "judged_lead", 0.0)
    x, y = x - lead * np.cos(h), y - lead * np.sin(h)
    return np.arange(len(s)) * 0.1, x, y, h


__all__ = ["follow"]
