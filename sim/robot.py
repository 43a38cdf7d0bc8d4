"""Robot profiles (YAML): geometry, ground-sensor layout and model, wheel limits and noise."""
from __future__ import annotations

import os
from dataclasses import dataclass, replace

from thymio_fsm.errors import DefinitionError, Location, Problem, did_you_mean
from thymio_fsm.lang.units import UnitError, parse_quantity
from thymio_fsm.lang.yamlio import YMap, YScalar, YSeq, describe

ROBOTS_DIR = os.path.join(os.path.dirname(__file__), "robots")


@dataclass(frozen=True)
class GroundSensor:
    name: str
    x: float  # m, forward of the axle centre
    y: float  # m, to the left


@dataclass(frozen=True)
class RobotProfile:
    name: str
    wheel_base: float  # m
    max_wheel_speed: float  # m/s
    sensors: tuple[GroundSensor, ...]
    footprint: str  # "gaussian" (a linear blur), "point" (CoppeliaSim, Webots), "enki" (sim/enki_sensor.py)
    footprint_sigma: float  # m
    footprint_window: float  # m, side of the square window
    sensor_noise: float  # sigma of additive Gaussian noise on readings
    sensor_rate: float  # Hz
    wheel_noise: float  # uniform multiplicative +-fraction per wheel per physics step (Enki: 0.027)
    odometry: str  # "commanded": integrate commanded wheel speeds; "measured": true speeds + noise
    odometry_noise: float  # for "measured": sigma of multiplicative noise on measured speeds
    outline: tuple[tuple[float, float], ...]  # body outline in m, for plots
    path: str = ""
    actuation_delay: int = 0  # physics steps a new wheel command waits before it acts (Enki: 1)
    control_rate: float | None = None  # Hz the controller is ticked at on this robot (None: the sim's 10 Hz)
    odometry_jitter: float = 0.0  # s, sigma of the jitter on the odometry's interval stamps (thymio2_point)

    def with_(self, **changes) -> "RobotProfile":
        return replace(self, **changes)


_KEYS = {"name": None, "wheel_base": "length", "max_wheel_speed": "speed", "ground_sensors": None,
         "footprint": None, "footprint_sigma": "length", "footprint_window": "length", "sensor_noise": None,
         "sensor_rate": None, "wheel_noise": None, "odometry": None, "odometry_noise": None, "outline": None,
         "actuation_delay": None, "control_rate": None, "odometry_jitter": "time"}
_OPTIONAL = ("outline", "odometry_noise", "name", "actuation_delay", "control_rate", "odometry_jitter")


def load_robot(name_or_path: str, **overrides) -> RobotProfile:
    """A profile by name (``thymio2``, ``thymio2_point``) or path; keyword overrides replace fields."""
    from .files import read_builtin
    problems: list[Problem] = []
    path, root = read_builtin(name_or_path, ROBOTS_DIR, "robot profile", problems)
    profile = _build(root, path, problems) if root is not None else None
    errors = [p for p in problems if p.severity == "error"]
    if errors or profile is None:
        raise DefinitionError(errors or [Problem(Location(path, 1, 1), "invalid robot profile")])
    return profile.with_(**overrides) if overrides else profile


def _quantity(node, dim, what, problems, positive=True):
    try:
        q = parse_quantity(node.value if isinstance(node, YScalar) else None)
    except UnitError as exc:
        problems.append(Problem(node.loc, f"{what}: {exc}"))
        return None
    if q.dimension not in (None, dim) or (positive and q.value <= 0):
        problems.append(Problem(node.loc, f"{what} must be a positive {dim or 'number'}, got {describe(node)}"))
        return None
    return q.value


def _steps(value, root, problems) -> int:
    """actuation_delay: a whole number of physics steps, 0 or more."""
    if value is None:
        return 0
    if value != int(value) or value < 0:
        problems.append(Problem(root.get("actuation_delay").loc, "actuation_delay is a whole number of physics "
                                f"steps (0, 1, 2 ...), got {value:g}"))
        return 0
    return int(value)


def _build(root, path, problems) -> RobotProfile | None:
    if not isinstance(root, YMap):
        problems.append(Problem(root.loc, f"a robot profile must be a mapping, got {describe(root)}"))
        return None
    for key in root.items:
        if key not in _KEYS:
            problems.append(Problem(root.key_loc(key), f"unknown key {key!r} in a robot profile; "
                                    + did_you_mean(key, _KEYS, "keys")))
    vals = {}
    for key, dim in _KEYS.items():
        node = root.get(key)
        if node is None:
            if key not in _OPTIONAL:
                problems.append(Problem(root.loc, f"a robot profile needs {key!r}"))
            continue
        if key in ("name", "footprint", "odometry"):
            vals[key] = node.value if isinstance(node, YScalar) else None
        elif key in ("ground_sensors", "outline"):
            vals[key] = node
        else:
            vals[key] = _quantity(node, dim, key, problems, positive=key in (
                "wheel_base", "max_wheel_speed", "sensor_rate", "footprint_sigma", "footprint_window",
                "control_rate"))
            if key == "odometry_jitter" and vals[key] is not None and vals[key] < 0:
                problems.append(Problem(node.loc, f"odometry_jitter must be 0 s or more, got {describe(node)}"))
    if vals.get("footprint") not in ("gaussian", "point", "enki"):
        node = root.get("footprint")
        problems.append(Problem(node.loc if node else root.loc, "footprint must be 'gaussian', 'point' or 'enki'"))
    if vals.get("odometry") not in ("commanded", "measured"):
        node = root.get("odometry")
        problems.append(Problem(node.loc if node else root.loc, "odometry must be 'commanded' or 'measured'"))
    sensors = []
    node = vals.get("ground_sensors")
    if isinstance(node, YSeq) and node.items:
        for item in node.items:
            if not isinstance(item, YMap) or set(item.items) != {"name", "x", "y"}:
                problems.append(Problem(item.loc, "a ground sensor is {name: left, x: 7.2 cm, y: 1.15 cm}"))
                continue
            sx = _quantity(item.get("x"), "length", "sensor x", problems, positive=False)
            sy = _quantity(item.get("y"), "length", "sensor y", problems, positive=False)
            if sx is not None and sy is not None:
                sensors.append(GroundSensor(str(item.get("name").value), sx, sy))
    elif node is not None:
        problems.append(Problem(node.loc, "ground_sensors must be a non-empty list"))
    outline = ()
    node = vals.get("outline")
    if isinstance(node, YSeq):
        pts = []
        for item in node.items:
            if isinstance(item, YSeq) and len(item.items) == 2:
                xs = [_quantity(i, "length", "outline point", problems, positive=False) for i in item.items]
                if None not in xs:
                    pts.append((xs[0], xs[1]))
            else:
                problems.append(Problem(item.loc, "an outline point is [x, y]"))
        outline = tuple(pts)
    if vals.get("odometry_jitter") and vals.get("odometry") == "measured":
        problems.append(Problem(root.get("odometry_jitter").loc, "odometry_jitter times commanded odometry's "
                                "intervals; with 'odometry: measured' use odometry_noise instead"))
    delay = _steps(vals.get("actuation_delay"), root, problems)
    if any(p.severity == "error" for p in problems):
        return None
    return RobotProfile(
        name=str(vals.get("name") or os.path.splitext(os.path.basename(path))[0]),
        wheel_base=vals["wheel_base"], max_wheel_speed=vals["max_wheel_speed"], sensors=tuple(sensors),
        footprint=vals["footprint"], footprint_sigma=vals["footprint_sigma"],
        footprint_window=vals["footprint_window"], sensor_noise=vals["sensor_noise"],
        sensor_rate=vals["sensor_rate"], wheel_noise=vals["wheel_noise"], odometry=vals["odometry"],
        odometry_noise=vals.get("odometry_noise") or 0.0, outline=outline, path=path,
        actuation_delay=delay, control_rate=vals.get("control_rate"),
        odometry_jitter=vals.get("odometry_jitter") or 0.0)
