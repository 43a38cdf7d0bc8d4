"""An observation's fast path, as straight-line Python generated for a machine's sensor count.

Every backend accepts the common, well-formed observation (a tuple or list of int or float
readings in 0..1023, a tuple of three finite floats, a finite time not before the last one) with
these inline checks, and sends anything else to Backend._read's full path, which names the bad
field. The source holds only our names and numbers; the compiled backend inlines the same checks.
"""
from __future__ import annotations

import math

from ..observe import READING_MAX, READING_MIN


def readings_ok(n: int) -> str:
    """The condition that readings r0..r{n-1} are ints or floats in range (NaN is not). An int is
    compared with int bounds: a mixed int-float comparison costs Python about twice as much."""
    lo, hi = math.ceil(READING_MIN), math.floor(READING_MAX)
    return " and ".join(f"(type(r{i}) is int and {lo!r} <= r{i} <= {hi!r} "
                        f"or type(r{i}) is float and {READING_MIN!r} <= r{i} <= {READING_MAX!r})" for i in range(n))


def colour_of(i: int) -> str:
    """Reading r{i}'s colour from TABLE, indexed by the reading rounded half up. An int in range
    is its own index, so it skips the rounding (int(), 0.1 µs a sensor)."""
    return f"(TABLE[r{i}] if type(r{i}) is int else TABLE[int(r{i} + 0.5)])"


def shape_ok(n: int) -> str:
    """The condition that ``g`` holds n readings, ``pose`` three values and ``t`` a finite number."""
    return (f"(type(g) is tuple or type(g) is list) and len(g) == {n} and (type(pose) is tuple or type(pose) is list) "
            f"and len(pose) == 3 and (type(t) is float and t - t == 0.0 or type(t) is int and {-EXACT} <= t <= {EXACT})")


EXACT = 2 ** 53  # an int time beyond this goes the full path, which takes it as a float or refuses it (10**400)
POSE_OK = ("type(x) is float and type(y) is float and type(yaw) is float "
           "and x - x == 0.0 and y - y == 0.0 and yaw - yaw == 0.0")


def source(n: int) -> str:
    """``read(self, obs) -> bool``: store a well-formed observation as Backend._store does (True),
    or touch nothing (False)."""
    rs = ", ".join(f"r{i}" for i in range(n)) + ("," if n == 1 else "")
    colours = ", ".join(colour_of(i) for i in range(n))
    return "\n".join([
        "def read(self, obs):",
        "    try:",
        "        g = obs.ground; pose = obs.pose; t = obs.t",
        "    except AttributeError:  # not an Observation: the full path says so",
        "        return False",
        f"    if {shape_ok(n)}:",
        "        started = self._started; last = self.t",
        "        if t >= last or not started:",
        f"            {rs} = g",
        "            x, y, yaw = pose",
        f"            if {readings_ok(n)} and {POSE_OK}:",
        "                self.dt = t - last if started else 0.0",
        "                self.t = t; self.x = x; self.y = y; self.yaw = yaw; self.raw = g",
        f"                self.colour = [{colours}]",
        "                return True",
        "    return False",
    ]) + "\n"


def reader(n: int, table):
    """The compiled ``read`` for ``n`` sensors, classifying through ``table`` (the plan's colour table)."""
    namespace = {"__builtins__": {}, "TABLE": table, "type": type, "len": len, "int": int, "float": float,
                 "tuple": tuple, "list": list,
                 "AttributeError": AttributeError}
    exec(compile(source(n), f"<thymio_fsm reader {n}>", "exec"), namespace)  # noqa: S102 - generated above
    return namespace["read"]


__all__ = ["colour_of", "reader", "readings_ok", "shape_ok", "source", "POSE_OK"]
