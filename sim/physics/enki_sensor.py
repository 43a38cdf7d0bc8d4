"""Enki's Thymio II ground sensor, exactly: a world-aligned 9 x 9 grid and a sigmoid response.

As issue 14 measured it in Enki (Debian's python3-enki2, the model Aseba Playground runs):
- the floor is read as its grey level g = (r + g + b) / 3 / 255;
- at 81 points 0.25 cm apart, centred on the sensor and aligned with the world's axes (the grid
  does not turn with the robot), weighted by a Gaussian of sigma 0.4 cm, normalised;
- the weighted mean goes through ``884 / (1 + exp(-9 (g - 0.44))) + 60``; N(0, 10) noise follows.

Each grid point reads the texel under it. On a raster whose pixels are not a divisor of 0.25 cm,
which texel a point lands in depends on where the sensor sits inside its own pixel, and only on
that: so the 81-point sum is precomputed once per track for each such "phase" (separably: the
weights are a product), and a reading is one lookup plus the response.
"""
from __future__ import annotations

import math

import numpy as np

SPACING = 0.0025  # m between grid points
HALF = 4  # points each side of the centre: 9 x 9
SIGMA = 0.004  # m
GAIN, OFFSET, SLOPE, MIDDLE = 884.0, 60.0, 9.0, 0.44


def response(g):
    """Reading of a grey level (0 black .. 1 white), floats or arrays."""
    return GAIN / (1.0 + np.exp(-SLOPE * (g - MIDDLE))) + OFFSET


def grey_of(reading):
    """The grey level that reads ``reading`` on a uniform floor; readings outside the response's
    range (60, 944) are clipped to the nearest grey it can give (0 or 1)."""
    r = np.clip(np.asarray(reading, dtype=float), response(0.0) + 1e-9, response(1.0) - 1e-9)
    return np.clip(MIDDLE - np.log(GAIN / (r - OFFSET) - 1.0) / SLOPE, 0.0, 1.0)


def quantised_grey(reading):
    """grey_of as a texture can hold it: (r + g + b) / 765 with whole r, g, b (sim/engine/enki.py's texture)."""
    return np.round(grey_of(reading) * 765.0) / 765.0


def weights() -> np.ndarray:
    """The 1-D factor of the grid's weights (the 2-D weight is their product), normalised."""
    d = np.arange(-HALF, HALF + 1) * SPACING
    w = np.exp(-0.5 * (d / SIGMA) ** 2)
    return w / w.sum()


def phases(resolution: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """(boundaries, pixel offsets per phase) along one axis.

    A grid point at offset o (in pixels) from a sensor whose position inside its pixel is f (in
    [0, 1)) lands floor(f + o) pixels away. That changes only where f crosses 1 - frac(o), so
    the sorted distinct such values split [0, 1) into phases, each with one integer offset per point.
    """
    o = np.arange(-HALF, HALF + 1) * SPACING / resolution
    cuts = np.unique(np.round((1.0 - (o - np.floor(o))) % 1.0, 9))
    bounds = np.concatenate([[0.0], cuts[cuts > 0.0]])
    offsets = [np.floor(b + o + 1e-9).astype(int) for b in bounds]
    return bounds, offsets


def phase_images(grey: np.ndarray, resolution: float, floor_grey: float) -> tuple[np.ndarray, dict]:
    """(boundaries, {(phase_y, phase_x): image of the weighted grid mean at every pixel})."""
    bounds, offsets = phases(resolution)
    w = weights()
    pad = int(max(abs(off).max() for off in offsets)) + 1
    padded = np.pad(grey.astype(np.float64), pad, constant_values=floor_grey)
    rows, cols = grey.shape
    along_x = []
    for off in offsets:
        acc = np.zeros((padded.shape[0], cols))
        for wk, ok in zip(w, off):
            acc += wk * padded[:, pad + ok:pad + ok + cols]
        along_x.append(acc)
    images = {}
    for py, off_y in enumerate(offsets):
        for px, acc in enumerate(along_x):
            out = np.zeros((rows, cols))
            for wk, ok in zip(w, off_y):
                out += wk * acc[pad + ok:pad + ok + rows, :]
            images[(py, px)] = out
    return bounds, images


def exact_reading(grey: np.ndarray, resolution: float, origin, floor_grey: float, x: float, y: float) -> float:
    """The noiseless reading at (x, y) by the definition: 81 texel lookups (for tests and checks)."""
    total = 0.0
    w = weights()
    rows, cols = grey.shape
    for a, wa in zip(range(-HALF, HALF + 1), w):
        for b, wb in zip(range(-HALF, HALF + 1), w):
            i = math.floor((y + a * SPACING - origin[1]) / resolution)
            j = math.floor((x + b * SPACING - origin[0]) / resolution)
            g = grey[i, j] if 0 <= i < rows and 0 <= j < cols else floor_grey
            total += wa * wb * g
    return float(response(total))


__all__ = ["response", "grey_of", "quantised_grey", "weights", "phases", "phase_images", "exact_reading"]
