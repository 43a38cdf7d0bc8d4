"""How a ground sensor reads the floor: its footprint's image of the raster (sim/world/footprints.py),
plus noise, rounded and clipped as the robot reports it."""
from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from thymio_fsm.toolkit import READING_HIGH, READING_LOW

from sim._jit import accel
from sim.physics import enki_sensor as E
from sim.world.footprints import footprint_of
from sim.world.robot import RobotProfile
from sim.world.track import Track


class GroundSensors:
    """Reads every ground sensor of a robot at a pose: footprint, Gaussian noise, rounding, clipping."""

    def __init__(self, track: Track, robot: RobotProfile, noise_scale: float = 1.0):
        self.track = track
        self.robot = robot
        self.footprint = footprint_of(robot)
        self.enki = self.footprint.phased
        if self.enki:  # grey levels, averaged over Enki's grid per phase; the response comes at the read
            self._bounds, images = self.footprint.phase_images(track)
            self._phases = len(self._bounds)
            stack = np.stack([images[(py, px)].reshape(-1) for py in range(self._phases)
                              for px in range(self._phases)])
            self._stack = stack
            self._flats = [memoryview(np.ascontiguousarray(row)) for row in stack]
            image = images[(0, 0)]
            self._floor_grey = float(E.quantised_grey(track.floor_value))
        else:
            image = self.footprint.image(track)
        self.image = image
        # a smooth footprint is read between pixel centres, so that a reading does not step with the
        # raster's pixels (issue 30): bilinear between the four nearest, the floor beyond the raster
        self.interpolated = self.footprint.interpolated and not self.enki
        self._rows, self._cols = image.shape
        self._flat = memoryview(np.ascontiguousarray(image).reshape(-1))  # fast scalar reads
        self._x0, self._y0 = track.origin
        self._inv_res = 1.0 / track.resolution
        self._floor = track.floor_value
        self.noise = robot.sensor_noise * noise_scale
        self.offsets = [(s.x, s.y) for s in robot.sensors]
        # the compiled read (sim/_jit/accel.py) where numba is installed: one robot's for raster footprints,
        # a batch's for every footprint
        self.compiled = accel.enabled() and not self.enki
        self._enki_compiled = accel.enabled() and self.enki
        self._offsets = np.array(self.offsets, dtype=float).reshape(-1, 2)
        if self._enki_compiled:
            self._bounds_arr = np.asarray(self._bounds, dtype=float)
            self._enki_consts = np.array([self._x0, self._y0, self._inv_res, self._floor_grey, self.noise, self._rows,
                                          self._cols, self._phases, E.GAIN, E.OFFSET, E.SLOPE, E.MIDDLE], dtype=float)
        if self.compiled:
            self._image = np.ascontiguousarray(image).reshape(-1)
            self._consts = np.array([self._x0, self._y0, self._inv_res, self._floor, self.noise, self._rows,
                                     self._cols, float(self.interpolated)], dtype=float)
            self._out = np.zeros(len(self.offsets), dtype=np.int64)

    def clean(self, x: float, y: float, yaw: float) -> list[float]:
        """Noise-free footprint values of every sensor at the pose."""
        if self.enki:
            return self._clean_enki(x, y, yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        out = []
        rows, cols, flat = self._rows, self._cols, self._flat
        for bx, by in self.offsets:
            wx = x + c * bx - s * by
            wy = y + s * bx + c * by
            fj = (wx - self._x0) * self._inv_res
            fi = (wy - self._y0) * self._inv_res
            if self.interpolated:
                out.append(bilinear(flat, rows, cols, self._floor, fi, fj))
            elif 0.0 <= fi < rows and 0.0 <= fj < cols:
                out.append(flat[int(fi) * cols + int(fj)])
            else:
                out.append(self._floor)
        return out

    def _clean_enki(self, x: float, y: float, yaw: float) -> list[float]:
        c, s = math.cos(yaw), math.sin(yaw)
        out = []
        rows, cols, bounds, n = self._rows, self._cols, self._bounds, self._phases
        for bx, by in self.offsets:
            fj = (x + c * bx - s * by - self._x0) * self._inv_res
            fi = (y + s * bx + c * by - self._y0) * self._inv_res
            if 0.0 <= fi < rows and 0.0 <= fj < cols:
                i, j = int(fi), int(fj)
                py = bisect_right(bounds, fi - i) - 1
                px = bisect_right(bounds, fj - j) - 1
                g = self._flats[py * n + px][i * cols + j]
            else:
                g = self._floor_grey
            out.append(E.GAIN / (1.0 + math.exp(-E.SLOPE * (g - E.MIDDLE))) + E.OFFSET)
        return out

    def read_batch(self, x, y, yaw, gauss) -> list:
        """``read`` over arrays of robots: one (robots,) array of readings per sensor, in the robot's
        order. ``gauss[i]`` is sensor i's draws, one per robot. The same numbers as ``read``."""
        c, s = np.cos(yaw), np.sin(yaw)
        flat = np.asarray(self._flat)
        rows, cols = self._rows, self._cols
        out = []
        for i, (bx, by) in enumerate(self.offsets):
            fj = (x + c * bx - s * by - self._x0) * self._inv_res
            fi = (y + s * bx + c * by - self._y0) * self._inv_res
            inside = (fi >= 0.0) & (fi < rows) & (fj >= 0.0) & (fj < cols)
            ii, jj = np.where(inside, fi, 0).astype(np.int64), np.where(inside, fj, 0).astype(np.int64)
            idx = ii * cols + jj
            if self.enki:
                bounds = np.asarray(self._bounds)
                py = np.searchsorted(bounds, fi - ii, side="right") - 1
                px = np.searchsorted(bounds, fj - jj, side="right") - 1
                g = np.where(inside, self._stack[np.where(inside, py * self._phases + px, 0), idx], self._floor_grey)
                v = E.response(g)
            elif self.interpolated:
                v = bilinear_batch(flat, rows, cols, self._floor, fi, fj)
            else:
                v = np.where(inside, flat[idx], self._floor).astype(float)
            if self.noise:
                v = v + self.noise * gauss[i]
            out.append(np.clip(np.floor(v + 0.5), READING_LOW, READING_HIGH))
        return out

    def read_into(self, x, y, yaw, gauss, order, out) -> None:
        """``read_batch`` into ``out`` (robots, len(order)), sensor ``order[k]`` in column k: the
        batch's reading in the machine's sensor order. Compiled where ``self.compiled``."""
        if self.compiled:
            accel.read_many(x, y, yaw, gauss, order, self._offsets, self._image, self._consts, out)
            return
        if self._enki_compiled:
            accel.read_enki_many(x, y, yaw, gauss, order, self._offsets, self._stack, self._bounds_arr,
                                 self._enki_consts, out)
            return
        vals = self.read_batch(x, y, yaw, gauss)
        for k, i in enumerate(order):
            out[:, k] = vals[i]

    def read_row(self, x: float, y: float, yaw: float, gauss: np.ndarray) -> tuple[int, ...]:
        """``read`` compiled (``self.compiled``), with the draws as an array row: the same readings."""
        accel.read_one(x, y, yaw, gauss, self._offsets, self._image, self._consts, self._out)
        return tuple(self._out.tolist())

    def read(self, x: float, y: float, yaw: float, gauss) -> tuple[int, ...]:
        """Readings as the robot reports them: ints in 0..1023. ``gauss[i]`` is sensor i's N(0, 1) draw."""
        noise = self.noise
        out = []
        for i, v in enumerate(self.clean(x, y, yaw)):
            if noise:
                v += noise * gauss[i]
            r = int(math.floor(v + 0.5))
            out.append(READING_LOW if r < READING_LOW else READING_HIGH if r > READING_HIGH else r)
        return tuple(out)


def bilinear(flat, rows: int, cols: int, floor: float, fi: float, fj: float) -> float:
    """The image ``flat`` (rows x cols, row-major) between its pixel centres at pixel coordinates
    (fi, fj), each pixel's value at its centre, the floor beyond the raster. sim/_jit/accel.py's
    compiled read computes the same, in the same order."""
    u, v = fi - 0.5, fj - 0.5
    i0, j0 = math.floor(u), math.floor(v)
    a, b = u - i0, v - j0

    def at(i, j):
        return float(flat[i * cols + j]) if 0 <= i < rows and 0 <= j < cols else floor
    return (1.0 - a) * ((1.0 - b) * at(i0, j0) + b * at(i0, j0 + 1)) + a * ((1.0 - b) * at(i0 + 1, j0) + b * at(i0 + 1, j0 + 1))


def bilinear_batch(flat, rows: int, cols: int, floor: float, fi, fj) -> np.ndarray:
    """``bilinear`` over arrays of points: the same numbers."""
    u, v = fi - 0.5, fj - 0.5
    i0, j0 = np.floor(u), np.floor(v)
    a, b = u - i0, v - j0
    i0, j0 = i0.astype(np.int64), j0.astype(np.int64)

    def at(i, j):
        inside = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
        return np.where(inside, flat[np.where(inside, i * cols + j, 0)], floor).astype(float)
    return (1.0 - a) * ((1.0 - b) * at(i0, j0) + b * at(i0, j0 + 1)) + a * ((1.0 - b) * at(i0 + 1, j0) + b * at(i0 + 1, j0 + 1))


__all__ = ["GroundSensors", "bilinear", "bilinear_batch"]
