"""Robot profiles (YAML): geometry, ground-sensor layout and model, wheel limits and noise."""
from __future__ import annotations

import os
from dataclasses import dataclass, replace

from thymio_fsm.errors import Problem, did_you_mean
from thymio_fsm.toolkit import NAME  # a sensor is named as a machine's 'sensors:' name it
from thymio_fsm.toolkit import UnitError, parse_quantity
from thymio_fsm.toolkit import YMap, YScalar, YSeq, describe

from sim.world.files import SIM_DIR
from sim.world.footprints import Footprint

ROBOTS_DIR = os.path.join(SIM_DIR, "robots")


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
    footprint: str  # a name of sim/world/footprints.py: "gaussian", "point", "enki", or a plugin's
    footprint_sigma: float  # m
    footprint_window: float  # m, side of the square window
    sensor_noise: float  # sigma of additive Gaussian noise on readings
    sensor_rate: float  # Hz
    wheel_noise: float  # uniform multiplicative +-fraction per wheel per physics step (Enki: 0.027)
    odometry: str  # "commanded": integrate commanded wheel speeds; "measured": true speeds + noise
    odometry_noise: float  # for "measured": sigma of multiplicative noise on measured speeds
    outline: tuple[tuple[float, float], ...]  # body outline in m, for plots (THYMIO_HULL when a file has none)
    path: str = ""
    actuation_delay: int = 0  # physics steps a new wheel command waits before it acts (Enki: 1)
    control_rate: float | None = None  # Hz the controller is ticked at on this robot (None: the sim's 10 Hz)
    odometry_jitter: float = 0.0  # s, sigma of the jitter on the odometry's interval stamps (thymio2_point)

    def with_(self, **changes) -> "RobotProfile":
        """This profile with fields replaced, each number held to the range a profile file's is."""
        import math
        import numbers

        from thymio_fsm.errors import UsageError
        for key, value in changes.items():
            number = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
            bad = _range_problem(key, value) if number else _range_problem(key, math.nan)
            if bad:
                raise UsageError(f"robot {self.name!r}: {bad}, got {value!r}")
        return replace(self, **changes)


_KEYS = {"name": None, "wheel_base": "length", "max_wheel_speed": "speed", "ground_sensors": None,
         "footprint": None, "footprint_sigma": "length", "footprint_window": "length", "sensor_noise": None,
         "sensor_rate": None, "wheel_noise": None, "odometry": None, "odometry_noise": None, "outline": None,
         "actuation_delay": None, "control_rate": None, "odometry_jitter": "time"}
_OPTIONAL = ("outline", "odometry_noise", "name", "actuation_delay", "control_rate", "odometry_jitter")
# what each number may be, in SI units: (low, high, low excluded, what the unit was likely meant to be).
# A Thymio is 11 cm across and sees a 2 cm spot; these bounds are wide for any ground robot and
# keep a profile written in metres where centimetres were meant from costing gigabytes of raster.
_RANGES = {"wheel_base": (0.0, 1.0, True, "m"), "max_wheel_speed": (0.0, 2.0, True, "m/s"),
           "footprint_sigma": (0.0, 0.05, True, "m"), "footprint_window": (0.0, 0.1, True, "m"),
           "sensor_noise": (0.0, 1023.0, False, ""), "sensor_rate": (0.0, 1000.0, True, "Hz"),
           "wheel_noise": (0.0, 0.5, False, ""), "odometry_noise": (0.0, 0.5, False, ""),
           "control_rate": (0.5, 1000.0, False, "Hz"), "odometry_jitter": (0.0, 1.0, False, "s"),
           "actuation_delay": (0.0, 100.0, False, "physics steps")}
def _range_problem(key: str, value: float) -> str | None:
    """'KEY must be above LOW and at most HIGH UNIT' where ``value`` is outside key's range (NaN is), else None."""
    if key not in _RANGES:
        return None
    low, high, open_low, unit = _RANGES[key]
    if (value > low if open_low else value >= low) and value <= high:
        return None
    return f"{key} must be {'above' if open_low else 'at least'} {low:g} and at most {high:g}{' ' + unit if unit else ''}"


# The Thymio II's body seen from above (Enki's hull, as thymio2_enki.yaml lists it): a front arc of
# radius 8 cm spanning y = +-5.5 cm, and a flat back 3 cm behind the axle. Plots and the viewer
# draw a profile without an outline as this.
THYMIO_HULL = ((-0.03, -0.055), (0.0581, -0.055), (0.07, -0.039), (0.077, -0.02), (0.08, 0.0),
               (0.077, 0.02), (0.07, 0.039), (0.0581, 0.055), (-0.03, 0.055))
MAX_SENSOR_OFFSET = 0.5  # m from the axle centre, for a ground sensor and an outline point


def load_robot(name_or_path: str, **overrides) -> RobotProfile:
    """A profile by name (``thymio2``, ``thymio2_point``) or path; keyword overrides replace fields."""
    from sim.world.files import load_builtin
    profile = load_builtin(name_or_path, ROBOTS_DIR, "robot profile", _build)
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
    bad = _range_problem(what, q.value)
    if bad:
        hint = " (a length in metres: write the unit, like '2 cm')" if dim == "length" and q.dimension is None else ""
        problems.append(Problem(node.loc, f"{bad}, got {describe(node)}{hint}"))
        return None
    if what in ("sensor x", "sensor y", "outline point") and abs(q.value) > MAX_SENSOR_OFFSET:
        problems.append(Problem(node.loc, f"{what} must be within {MAX_SENSOR_OFFSET:g} m of the axle centre, got "
                                          f"{describe(node)} (write the unit, like '7.2 cm')"))
        return None
    return q.value


def _steps(value, root, problems) -> int:
    """actuation_delay: a whole number of physics steps, 0 or more (its range is checked with the others)."""
    if value is None:
        return 0
    if value != int(value) or value < 0:
        problems.append(Problem(root.get("actuation_delay").loc, "actuation_delay is a whole number of physics "
                                f"steps (0, 1, 2 ...), got {value:g}"))
        return 0
    return int(value)


def _ground_sensors(node, problems) -> list[GroundSensor]:
    """The profile's ``ground_sensors:``: a non-empty list of {name, x, y}, each name once."""
    sensors: list[GroundSensor] = []
    if node is None:
        return sensors
    if not (isinstance(node, YSeq) and node.items):
        problems.append(Problem(node.loc, "ground_sensors must be a non-empty list"))
        return sensors
    for item in node.items:
        if not isinstance(item, YMap) or set(item.items) != {"name", "x", "y"}:
            problems.append(Problem(item.loc, "a ground sensor is {name: left, x: 7.2 cm, y: 1.15 cm}"))
            continue
        sx = _quantity(item.get("x"), "length", "sensor x", problems, positive=False)
        sy = _quantity(item.get("y"), "length", "sensor y", problems, positive=False)
        name_node = item.get("name")
        name = name_node.value if isinstance(name_node, YScalar) else None
        if not isinstance(name, str) or not NAME.match(name):
            problems.append(Problem(name_node.loc, f"a ground sensor's name is a machine's sensor name, lower-case "
                                                   f"letters, digits and '_', like left; got {describe(name_node)}"))
            continue
        if any(s.name == name for s in sensors):
            problems.append(Problem(name_node.loc, f"ground sensor {name!r} is named twice; give each sensor "
                                                   "its own name"))
            continue
        if sx is not None and sy is not None:
            sensors.append(GroundSensor(name, sx, sy))
    return sensors


def _outline(node, problems) -> tuple:
    """The profile's ``outline:``, a list of [x, y] points (none: empty)."""
    if not isinstance(node, YSeq):
        return ()
    pts = []
    for item in node.items:
        if isinstance(item, YSeq) and len(item.items) == 2:
            xs = [_quantity(i, "length", "outline point", problems, positive=False) for i in item.items]
            if None not in xs:
                pts.append((xs[0], xs[1]))
        else:
            problems.append(Problem(item.loc, "an outline point is [x, y]"))
    return tuple(pts)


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
            vals[key] = _quantity(node, dim, key, problems, positive=False)
    if vals.get("footprint") not in Footprint.KINDS:
        node = root.get("footprint")
        got = vals.get("footprint")
        problems.append(Problem(node.loc if node else root.loc, (
            f"unknown footprint {got!r}; " if got is not None else "footprint must be a name; ")
            + did_you_mean(str(got), sorted(Footprint.KINDS), "footprints")))
    if vals.get("odometry") not in ("commanded", "measured"):
        node = root.get("odometry")
        problems.append(Problem(node.loc if node else root.loc, "odometry must be 'commanded' or 'measured'"))
    sensors = _ground_sensors(vals.get("ground_sensors"), problems)
    outline = _outline(vals.get("outline"), problems)
    outline = outline or THYMIO_HULL  # drawn to scale: a profile without one is a Thymio II
    if vals.get("odometry_jitter") and vals.get("odometry") == "measured":
        problems.append(Problem(root.get("odometry_jitter").loc, "odometry_jitter times commanded odometry's "
                                "intervals; with 'odometry: measured' use odometry_noise instead"))
    delay = _steps(vals.get("actuation_delay"), root, problems)
    if delay and vals.get("odometry") == "measured":
        problems.append(Problem(root.get("actuation_delay").loc, "an actuation delay is modelled with commanded "
                                "odometry only; with 'odometry: measured' leave actuation_delay out"))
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


__all__ = ["ROBOTS_DIR", "GroundSensor", "RobotProfile", "THYMIO_HULL", "MAX_SENSOR_OFFSET", "load_robot"]
