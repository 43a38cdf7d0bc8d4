"""A ground sensor's footprint: what it sees of the floor, one class per kind, registered by name.

A robot profile's ``footprint:`` names one (sim/world/robot.py checks the name against
``Footprint.KINDS``). The simulators read every footprint through sim/body/floor.py's
GroundSensors, for one robot and for a batch, compiled or not:
- a raster footprint (``phased = False``) gives ``image(track)``, the value the sensor reads at
  each pixel before noise, computed once per track; the sensor then reads the pixel under it;
- Enki's (``phased = True``) samples its grid where the robot is in the grid's phase, through a
  response curve (sim/physics/enki_sensor.py); GroundSensors reads it its own way.

A new raster footprint is one subclass, in this file or in a module of the user's own, defined
before the robot file that names it is read: tests/project/test_plugins.py adds one from outside.
"""
from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from thymio_fsm.errors import ThymioFSMError, UsageError

from sim.physics import enki_sensor as E

MAX_TAPS = 201  # a footprint's pixels across: bounds the blur's cost (raster x taps x 2) before it starts


class Footprint:
    """One sensor kind's view of the floor; a subclass with a ``name`` registers itself."""

    name: ClassVar[str] = ""
    phased: ClassVar[bool] = False
    # its image is smooth, so the sensor reads it between pixel centres (bilinearly: sim/body/floor.py);
    # a point footprint reads the pixel it is over, which a painted floor is exactly
    interpolated: ClassVar[bool] = True
    description: ClassVar[str] = ""
    KINDS: ClassVar[dict[str, type[Footprint]]] = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if not cls.name:
            return
        old = Footprint.KINDS.get(cls.name)
        if old is not None and (old.__module__, old.__qualname__) != (cls.__module__, cls.__qualname__):
            raise ThymioFSMError(f"footprint {cls.name!r} is {old.__module__}.{old.__qualname__} already; "
                                 f"give {cls.__qualname__} another name")
        Footprint.KINDS[cls.name] = cls

    def __init__(self, robot):
        self.robot = robot

    def image(self, track) -> np.ndarray:
        """The value the sensor reads at each pixel of ``track``'s raster, before noise."""
        raise NotImplementedError(f"footprint {self.name!r} gives no image")

    def reads(self, painted: float) -> float:
        """What the sensor reads on a uniform patch painted ``painted`` (the floor check)."""
        return float(painted)


class Point(Footprint):
    name = "point"
    interpolated = False
    description = "the pixel under the sensor (CoppeliaSim's and Webots' sensors)"

    def image(self, track) -> np.ndarray:
        return track.raster


class Gaussian(Footprint):
    name = "gaussian"
    description = "a linear sensor: a Gaussian average (footprint_sigma) over a square (footprint_window)"

    def image(self, track) -> np.ndarray:
        return blurred(track, self.robot.footprint_sigma, self.robot.footprint_window)


class Enki(Footprint):
    name = "enki"
    phased = True
    description = "Enki's world-aligned grid and sigmoid response (sim/physics/enki_sensor.py)"

    def phase_images(self, track):
        return enki_images(track)

    def reads(self, painted: float) -> float:
        # it reads 60..944 only: a floor painted 1023 reads about 938
        return float(E.response(E.quantised_grey(painted)))


def footprint_of(robot) -> Footprint:
    """The footprint of a robot profile (its name checked when the profile was read)."""
    return Footprint.KINDS[robot.footprint](robot)


MAX_TAPS = 201  # a footprint's pixels across: bounds the blur's cost (raster x taps x 2) before it starts


def gaussian_kernel(sigma: float, window: float, resolution: float) -> np.ndarray:
    """1-D normalised Gaussian weights at raster resolution, truncated to the window (Enki: 2 cm, 0.4 cm).

    Each weight is the Gaussian integrated over its pixel, not sampled at the pixel's centre: a
    painted floor is constant over each pixel, so the blurred value at a pixel centre is then the
    footprint's exact average there, at any resolution (issue 30)."""
    half = int(round(window / 2 / resolution))
    if 2 * half + 1 > MAX_TAPS:
        raise UsageError(f"the sensor's footprint window ({window * 100:g} cm) spans {2 * half + 1} pixels of the "
                         f"track's {resolution * 1000:g} mm raster, more than {MAX_TAPS}; give the track a coarser "
                         "resolution or the robot a smaller footprint_window")
    edges = (np.arange(-half, half + 2) - 0.5) * resolution / (sigma * math.sqrt(2.0))
    cdf = np.array([math.erf(e) for e in edges])
    k = np.diff(cdf)
    return k / k.sum()


def blurred(track, sigma: float, window: float) -> np.ndarray:
    """The raster as a footprint sensor sees it: a separable Gaussian average over a square window.

    Averaging a linear sensor over its footprint is a convolution, so it is done once per track
    here rather than 81 samples per reading (Enki samples 9 x 9 points; this is the same weight
    function sampled at the raster's resolution). Outside the raster is floor.
    """
    key = ("blur", sigma, window)
    if key not in track._cache:
        k = gaussian_kernel(sigma, window, track.resolution)
        h = len(k) // 2
        padded = np.pad(track.raster.astype(np.float64), h, constant_values=track.floor_value)
        rows = np.zeros((padded.shape[0], track.raster.shape[1]))
        for i, wgt in enumerate(k):  # along x
            rows += wgt * padded[:, i:i + track.raster.shape[1]]
        out = np.zeros(track.raster.shape)
        for i, wgt in enumerate(k):  # along y
            out += wgt * rows[i:i + track.raster.shape[0], :]
        track._cache[key] = out.astype(np.float32)
    return track._cache[key]


def enki_images(track):
    """Enki's grid mean of the track's grey levels, per phase (sim/physics/enki_sensor.py), once per track."""
    key = ("enki",)
    if key not in track._cache:
        grey = E.quantised_grey(track.raster)  # the grey levels Enki's texture holds (sim/engine/enki.py)
        track._cache[key] = E.phase_images(grey, track.resolution, float(E.quantised_grey(track.floor_value)))
    return track._cache[key]


__all__ = ["MAX_TAPS", "Footprint", "Point", "Gaussian", "Enki", "footprint_of", "gaussian_kernel", "blurred",
           "enki_images"]
