"""The Thymio's seven horizontal proximity sensors, as Enki's Thymio2 models them.

Sources: enki/robots/thymio2/Thymio2.cpp (where each sensor is, and its response's constants) and
enki/interactions/IRSensor.cpp (how a reading is made). This module shares no code with Enki; a
fidelity test holds it to pyenki at random poses (tests/sim/test_proximity.py).

- **Where.** Each sensor has a place and a heading on the robot, in the robot's frame (x forward,
  from the axle's middle, which is Enki's and this simulator's pose). Five look forward, from
  40 deg left to 40 deg right, and two look back. They see only what is at least 3.4 cm tall.
- **Three rays.** Each sensor casts rays at -15, 0 and +15 deg of its heading, each up to 14 cm.
  A ray's distance is where it first meets an obstacle: a cylinder, a convex polygon, or the
  arena's square walls. Which obstacles a sensor tries is Enki's too (``REACH``), quirks included:
  they decide some readings at the edge of the range.
- **Response.** A ray at distance x (cm) gives F(x) = m (c - x0^2) / (x^2 - 2 x0 x + c), with
  m = 4505, x0 = 0.03 and c = 73: m below x0, and 0 beyond the range or with no hit.
- **The sum.** The reading is F(left) + F(right) + F(centre) - 2 F(centre / cos 15 deg), so that
  a flat wall square ahead at d reads F(d), whatever the side rays see of it. Gaussian noise of
  sigma 2.87 is added, and the reading is held to 0..m.

All lengths here are metres (the simulator's), converted to Enki's centimetres only inside the
response. The obstacles come as arrays, so that one call reads every sensor of every robot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# (x, y, heading) of each sensor on the robot, metres and radians: prox.horizontal[0..6]
SENSORS = np.array([(0.062, 0.0485, 0.69813), (0.075, 0.0255, 0.34906), (0.0795, 0.0, 0.0),
                    (0.075, -0.0255, -0.34906), (0.062, -0.0485, -0.69813),
                    (-0.0295, 0.0295, -math.pi), (-0.0295, -0.0295, -math.pi)])
HEIGHT = 0.034  # m: a sensor sees an obstacle at least this tall
RANGE = 0.14  # m
M, X0, C = 4505.0, 0.03, 73.0  # the response's constants, in Enki's centimetres
NOISE_SD = 2.87
APERTURE = math.radians(15.0)
ALPHA = 1.0 / math.cos(APERTURE)
RAYS = np.array([-APERTURE, 0.0, APERTURE])
SMART = RANGE * math.sqrt(1.25 - math.cos(APERTURE))  # the circle round the rays, from the centre ray's middle
# each sensor's interaction radius: from the robot's centre to its centre ray's end. Enki tries an
# obstacle with a sensor only when the robot's centre is within it (plus the obstacle's radius), and
# the walls only when the robot's centre is within it of one (Robot::doLocalInteractions and
# doLocalWallsInteraction, over the sensors sorted by this radius): so the rear sensors, whose
# radius is 17.2 cm against the front ones' 21.9, miss a wall or a box that only their side rays reach
REACH = np.sqrt((SENSORS[:, 0] + RANGE * np.cos(SENSORS[:, 2])) ** 2 + (SENSORS[:, 1] + RANGE * np.sin(SENSORS[:, 2])) ** 2)


@dataclass(frozen=True)
class Obstacles:
    """What the sensors see: cylinders ``(n, 3)`` of (x, y, radius); convex polygons, each ``(k, 2)``
    counter-clockwise; and the arena's square walls, ``(x0, y0, x1, y1)``, or None. Each with its
    height; an obstacle lower than the sensors is not seen."""

    cylinders: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    cylinder_heights: np.ndarray = field(default_factory=lambda: np.zeros(0))
    polygons: tuple = ()
    polygon_heights: tuple = ()
    walls: tuple | None = None
    # each polygon's (x, y, radius) as Enki bounds it: its position and the farthest corner from it
    # (a box's centre; a robot's axle, not its corners' mean); None: from its corners
    polygon_discs: tuple | None = None


def response(x_cm: np.ndarray) -> np.ndarray:
    """F(x): one ray's value at a distance in cm (inf: no hit)."""
    x = np.asarray(x_cm, dtype=float)
    with np.errstate(invalid="ignore", over="ignore"):
        f = M * (C - X0 * X0) / (x * x - 2 * X0 * x + C)
    return np.where(x < X0, M, np.where(x > RANGE * 100.0, 0.0, f))


def _ray_circle(px, py, dx, dy, cx, cy, r, mx, my):
    """Distance along unit rays (p, d) to a circle (c, r), as Enki's objectStep for a cylinder: inf
    where the ray's line misses it; 0 from inside. Like Enki's, it does not ask which side of the
    sensor the circle is on; only circles near the rays (within SMART of their middle ``m``) count."""
    near = (cx - mx) ** 2 + (cy - my) ** 2 <= (r + SMART) ** 2
    vx, vy = cx - px, cy - py
    along = vx * dx + vy * dy
    v2 = vx * vx + vy * vy
    perp2 = v2 - along * along
    hit = near & (perp2 <= r * r)
    d = np.sqrt(np.maximum(v2 - perp2, 0.0)) - np.sqrt(np.maximum(r * r - perp2, 0.0))
    return np.where(hit, np.maximum(d, 0.0), np.inf)


def _ray_polygon(px, py, dx, dy, poly):
    """Distance along unit rays to a convex counter-clockwise polygon (Cyrus-Beck on the segment
    of the sensor's range, as Enki's distanceToPolygon): inf where the segment misses it, 0 from
    inside it."""
    ex, ey = dx * RANGE, dy * RANGE
    t_in = np.zeros_like(px)
    t_out = np.ones_like(px)
    ok = np.ones(px.shape, dtype=bool)
    k = len(poly)
    for i in range(k):
        ax, ay = poly[i]
        bx, by = poly[(i + 1) % k]
        edx, edy = bx - ax, by - ay
        n = edx * (py - ay) - edy * (px - ax)  # e x (p - a): > 0 inside (ccw)
        den = -(edx * ey - edy * ex)  # -e x d
        with np.errstate(divide="ignore", invalid="ignore"):
            t = n / den
        parallel = np.abs(den) < 1e-12  # Enki's 1e-8 cm^2
        ok &= ~(parallel & (n < 0))
        entering = ~parallel & (den < 0)
        leaving = ~parallel & (den > 0)
        t_in = np.where(entering, np.maximum(t_in, t), t_in)
        t_out = np.where(leaving, np.minimum(t_out, t), t_out)
    ok &= t_in <= t_out
    return np.where(ok, t_in * RANGE, np.inf)


def _ray_walls(px, py, dx, dy, x0, y0, x1, y1):
    """Distance along unit rays to the arena's walls (a ray that leaves it), as Enki's WALLS_SQUARE."""
    endx, endy = px + dx * RANGE, py + dy * RANGE
    with np.errstate(divide="ignore", invalid="ignore"):
        c0 = np.where(endx < x0, (x0 - px) / (endx - px), np.where(endx > x1, (x1 - px) / (endx - px), np.inf))
        c1 = np.where(endy < y0, (y0 - py) / (endy - py), np.where(endy > y1, (y1 - py) / (endy - py), np.inf))
    return np.minimum(c0, c1) * RANGE


def ray_distances(x, y, yaw, obstacles: Obstacles) -> np.ndarray:
    """(robots, 7 sensors, 3 rays) distances in metres to the nearest obstacle, inf where none."""
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    best = np.full((len(x), len(SENSORS), len(RAYS)), np.inf)

    def tried(ox, oy, radius):  # (robots, 7, 1): the sensors Enki tries this obstacle with
        return (((x - ox) ** 2 + (y - oy) ** 2)[:, None] < (REACH[None, :] + radius) ** 2)[:, :, None]
    # the obstacles some sensor tries, with the sensors that try them; the others change no ray
    near = []
    for (cx, cy, r), h in zip(obstacles.cylinders, obstacles.cylinder_heights):
        if h >= HEIGHT:
            mask = tried(cx, cy, r)
            if mask.any():
                near.append((mask, (cx, cy, r)))
    discs = obstacles.polygon_discs or (None,) * len(obstacles.polygons)
    for poly, h, disc in zip(obstacles.polygons, obstacles.polygon_heights, discs):
        if h >= HEIGHT:
            poly = np.asarray(poly, dtype=float)
            ox, oy = poly.mean(axis=0) if disc is None else disc[:2]
            radius = float(np.max(np.hypot(poly[:, 0] - ox, poly[:, 1] - oy))) if disc is None else disc[2]
            mask = tried(ox, oy, radius)
            if mask.any():
                near.append((mask, poly))
    sees = None
    if obstacles.walls is not None:
        x0, y0, x1, y1 = obstacles.walls
        sees = ((x[:, None] - x0 <= REACH) | (y[:, None] - y0 <= REACH) | (x1 - x[:, None] <= REACH)
                | (y1 - y[:, None] <= REACH))[:, :, None]
        if not sees.any():
            sees = None
    if not near and sees is None:  # nothing within any sensor's reach: every ray misses
        return best
    cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    sx = x[:, None] + cos * SENSORS[:, 0] - sin * SENSORS[:, 1]
    sy = y[:, None] + sin * SENSORS[:, 0] + cos * SENSORS[:, 1]
    heading = yaw[:, None, None] + SENSORS[None, :, 2, None] + RAYS[None, None, :]
    px, py = np.broadcast_to(sx[:, :, None], heading.shape), np.broadcast_to(sy[:, :, None], heading.shape)
    dx, dy = np.cos(heading), np.sin(heading)
    centre = yaw[:, None] + SENSORS[:, 2]
    mx = np.broadcast_to((sx + RANGE / 2 * np.cos(centre))[:, :, None], heading.shape)
    my = np.broadcast_to((sy + RANGE / 2 * np.sin(centre))[:, :, None], heading.shape)
    for mask, shape in near:
        if isinstance(shape, tuple):
            d = _ray_circle(px, py, dx, dy, *shape, mx, my)
        else:
            d = _ray_polygon(px, py, dx, dy, shape)
        best = np.minimum(best, np.where(mask, d, np.inf))
    if sees is not None:
        x0, y0, x1, y1 = obstacles.walls
        inside = (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
        walls = _ray_walls(px, py, dx, dy, x0, y0, x1, y1)
        best = np.where(inside & sees, np.minimum(best, walls), best)
    return np.where(best <= RANGE, best, np.inf)


def readings(x, y, yaw, obstacles: Obstacles, rng: np.random.Generator | None = None) -> np.ndarray:
    """(robots, 7) proximity readings, 0..4505, with Enki's noise when ``rng`` is given."""
    value = responses(x, y, yaw, obstacles)
    return with_noise(value, rng) if rng is not None else np.clip(value, 0.0, M)


def responses(x, y, yaw, obstacles: Obstacles) -> np.ndarray:
    """(robots, 7): each sensor's sum of its rays' responses, before the noise and the clip."""
    d = ray_distances(x, y, yaw, obstacles) * 100.0  # cm
    if np.isinf(d).all():  # no ray hits: every reading is 0 before its noise
        return np.zeros(d.shape[:2])
    side = response(d[:, :, 0]) + response(d[:, :, 2])
    centre = response(d[:, :, 1]) - np.where(np.isfinite(d[:, :, 1]), 2 * response(d[:, :, 1] * ALPHA), 0.0)
    return side + centre


def with_noise(value: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Readings from ``responses``: Enki's Gaussian noise added, then held to 0..M."""
    return np.clip(value + rng.normal(0.0, NOISE_SD, value.shape), 0.0, M)


def box(x: float, y: float, length: float, width: float, angle: float = 0.0) -> np.ndarray:
    """A rectangle's corners, counter-clockwise: centred on (x, y), ``length`` along ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    corners = [(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2), (-length / 2, width / 2)]
    return np.array([(x + c * u - s * v, y + s * u + c * v) for u, v in corners])


def thymio_hull(x: float, y: float, yaw: float) -> np.ndarray:
    """A Thymio's outline as Enki's Thymio2 has it, counter-clockwise, metres: an arc of radius 8 cm
    across the front (11 points, +-asin(5.5 / 8)) and the two rear corners at (-3, +-5.5) cm."""
    a1 = math.asin(5.5 / 8.0)
    front = [(0.08 * math.cos(-a1 + k * 2 * a1 / 10), 0.08 * math.sin(-a1 + k * 2 * a1 / 10)) for k in range(11)]
    local = front + [(-0.03, 0.055), (-0.03, -0.055)]
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([(x + c * u - s * v, y + s * u + c * v) for u, v in local])


HULL_HEIGHT = 0.051  # m: Enki's Thymio2 hull
HULL_RADIUS = 0.08  # m: its farthest point from the axle (the front arc)


__all__ = ["SENSORS", "HEIGHT", "RANGE", "M", "X0", "C", "NOISE_SD", "Obstacles", "response", "ray_distances",
           "readings", "responses", "with_noise", "box", "thymio_hull", "HULL_HEIGHT", "HULL_RADIUS"]
