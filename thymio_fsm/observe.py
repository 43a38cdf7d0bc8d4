"""The rules an observation must meet, and their messages: defined once, for every backend.

The single-robot backends check one observation (``check_time``, ``check_ground``, ``check_pose``);
the batch checks arrays of them with the same predicates (``readings_ok``, ``finite``), which work
on floats and on numpy arrays alike. The fast paths of the backends test the same bounds inline
(READING_MIN, READING_MAX) and fall back to these functions, which name the bad field.
"""
from __future__ import annotations

import math

from .errors import ObservationError
from .lang.units import short
from .lang.sensors import PROXIMITY_MAX
from .runtime import READING_HIGH, READING_LOW

READING_MIN, READING_MAX = float(READING_LOW), float(READING_HIGH)  # as floats, for the checks


def readings_ok(v):
    """True where a reading is in range (NaN is not); floats or arrays."""
    return (v >= READING_MIN) & (v <= READING_MAX)


def finite(v):
    """True where a value is finite; floats or arrays."""
    return v - v == 0.0


def check_time(t, last: float, started: bool) -> float:
    if isinstance(t, bool):
        raise ObservationError("t", f"expected a time in seconds, got {t!r}")
    try:
        t = float(t)
    except OverflowError:
        raise ObservationError("t", f"must be finite, got an integer of {len(str(abs(int(t))))} digits, too large "
                                    "for a number") from None
    except (TypeError, ValueError, AttributeError):
        raise ObservationError("t", f"expected a time in seconds, got {short(t)}") from None
    if not math.isfinite(t):
        raise ObservationError("t", f"must be finite, got {t}")
    if started and t < last:
        raise ObservationError("t", f"went backwards from {last} to {t}")
    return t


def check_ground(ground, sensors) -> list[float]:
    """The readings of ``sensors`` (a sequence in their order, or a mapping by name), as floats."""
    by_name = hasattr(ground, "keys")
    if not by_name and (isinstance(ground, (str, bytes)) or not hasattr(ground, "__len__")
                        or not hasattr(ground, "__getitem__")):
        raise ObservationError("ground", f"expected the readings of {', '.join(sensors)} as a sequence or "
                                         f"a mapping by sensor name, got {ground!r}")
    if not by_name and len(ground) != len(sensors):
        raise ObservationError("ground", f"expected {len(sensors)} readings ({', '.join(sensors)}), got {len(ground)}")
    raw = []
    for i, name in enumerate(sensors):
        field = f"ground.{name}"
        try:
            value = ground[name] if by_name else ground[i]
        except (KeyError, IndexError, TypeError):
            raise ObservationError(field, f"missing; the machine reads sensors {', '.join(sensors)}") from None
        if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
            raise ObservationError(field, f"expected a reading 0..1023, got {short(value)}")
        try:
            value = float(value)
        except (TypeError, ValueError, OverflowError):  # an array where a number was meant; a 400-digit int
            raise ObservationError(field, f"expected a reading 0..1023, got {short(value)}") from None
        if not readings_ok(value):
            raise ObservationError(field, f"expected a reading 0..1023, got {value}")
        raw.append(value)
    return raw


def check_inputs(inputs, declared) -> list[float]:
    """The machine's other inputs (``declared``: (name, kind) pairs, thymio_fsm/lang/sensors.py), by
    name or in order, as floats: a proximity reading 0..32767, a button or a tap 0 or 1 (or a bool)."""
    if not declared:
        return []
    names = [n for n, _ in declared]
    by_name = hasattr(inputs, "keys")
    if not by_name and (isinstance(inputs, (str, bytes)) or not hasattr(inputs, "__len__")
                        or len(inputs) != len(declared)):
        raise ObservationError("inputs", f"expected {len(declared)} inputs ({', '.join(names)}) as a sequence or a "
                                         f"mapping by name, got {short(inputs)}")
    out = []
    for i, (name, kind) in enumerate(declared):
        field = f"inputs.{name}"
        try:
            value = inputs[name] if by_name else inputs[i]
        except (KeyError, IndexError, TypeError):
            raise ObservationError(field, f"missing; the machine reads {', '.join(names)}") from None
        if kind == "proximity":
            ok = not isinstance(value, bool) and isinstance(value, (int, float)) and 0 <= value <= PROXIMITY_MAX
            if not ok:
                raise ObservationError(field, f"expected a proximity reading 0..{PROXIMITY_MAX}, got {short(value)}")
        elif value not in (0, 1) or isinstance(value, float) and value != value:
            raise ObservationError(field, f"expected {'a button' if kind == 'button' else 'a tap'} as 0 or 1 "
                                          f"(or a bool), got {short(value)}")
        out.append(float(value))
    return out


def check_pose(pose) -> tuple[float, float, float]:
    try:
        if isinstance(pose, (str, bytes)):
            raise TypeError
        x, y, yaw = (float(v) for v in pose)
    except (TypeError, ValueError, OverflowError):
        raise ObservationError("pose", f"expected (x, y, yaw) in metres and radians, got {short(pose)}") from None
    for name, v in (("pose.x", x), ("pose.y", y), ("pose.yaw", yaw)):
        if not finite(v):
            raise ObservationError(name, f"must be finite, got {v}")
    return x, y, yaw


def check_batch(t, ground, pose, n: int, sensors, last: float, started: bool, stop: bool, all_ok=None):
    """(t, ground, pose, bad robots) of a batch observation; bad rows are zeroed when ``stop``,
    an ObservationError naming the field and the robots otherwise. ``bad robots`` is None when
    every robot's observation is good (the common case: no array to make or to scan).
    ``all_ok(ground, pose)``, when given, answers whether every reading is in range and every pose
    finite in one call (the numpy backend's compiled check, thymio_fsm/backends/kernel.py); the
    predicates below decide otherwise."""
    import numpy as np
    t = check_time(t, last, started)
    try:
        ground = np.asarray(ground, dtype=float)
        pose = np.asarray(pose, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ObservationError("ground", "expected arrays of numbers: ground (robots, sensors), pose (robots, 3)") \
            from None
    if ground.shape != (n, len(sensors)):
        raise ObservationError("ground", f"expected shape ({n}, {len(sensors)}) for {', '.join(sensors)}, "
                                         f"got {ground.shape}")
    if pose.shape != (n, 3):
        raise ObservationError("pose", f"expected shape ({n}, 3) for x, y, yaw, got {pose.shape}")
    if all_ok is None or not all_ok(ground, pose):  # all_ok: the common case, in one compiled pass
        with np.errstate(invalid="ignore"):  # inf - inf is NaN, which is the answer, not a warning to the user
            ground_ok, pose_ok = readings_ok(ground), finite(pose)
        if not (ground_ok.all() and pose_ok.all()):  # else the common case: one pass each, no per-robot reductions
            return _bad_rows(t, ground, pose, ground_ok, pose_ok, stop)
    return t, np.array(ground, dtype=float, order="C"), np.array(pose, dtype=float, order="C"), None


def _bad_rows(t, ground, pose, ground_ok, pose_ok, stop: bool):
    """check_batch where some robot's observation is bad: the error naming them, or the rows zeroed."""
    import numpy as np
    bad_ground = ~ground_ok.all(axis=1)
    bad_pose = ~pose_ok.all(axis=1)
    bad = bad_ground | bad_pose
    if bad.any() and not stop:
        field = "ground" if bad_ground.any() else "pose"
        which = np.flatnonzero(bad_ground if bad_ground.any() else bad_pose)
        raise ObservationError(field, f"robots {which.tolist()[:10]}: "
                                      + ("a reading outside 0..1023 or NaN" if field == "ground" else "a non-finite pose"))
    return t, np.where(bad[:, None], 0.0, ground), np.where(bad[:, None], 0.0, pose), bad


__all__ = ["readings_ok", "finite", "check_time", "check_ground", "check_inputs", "check_pose", "check_batch"]
