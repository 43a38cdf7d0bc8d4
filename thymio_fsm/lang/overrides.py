"""Overrides: a param's value given from outside its file, by ``--set``, the API, a sweep or a batch.

There is one path for every override, single or batch:
- each value goes through :func:`value_of`, which ``load_spec``'s overrides take too. It checks
  the value's kind, its unit against the param's dimension, and the param's documented range;
- a batch's derived params are evaluated robot by robot with the loader's own evaluation
  (``derived.value_of``), so ``b: a * 2`` moves with a per-robot ``a``. A batch robot's params
  are then those of the single controller loaded with the same overrides (tests/lang/test_overrides.py).
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import numpy as np

from . import derived as D
from . import dims as Dims
from . import expr as E
from ..errors import ThymioFSMError, UsageError, did_you_mean
from .spec import MachineSpec, ParamSpec
from .units import UnitError, parse_quantity, short
from ..runtime import READING_HIGH, READING_LOW

MAX_ROBOTS = 1_000_000  # a batch's rows: a robot of square_track holds ~300 bytes of state; 1 M is ~300 MB


class OverrideProblem(ThymioFSMError, ValueError):
    """An override's value is wrong for its param; the message says what would be right."""


def range_text(p: ParamSpec) -> str:
    lo = "-inf" if p.low is None else f"{p.low:g}"
    hi = "inf" if p.high is None else f"{p.high:g}"
    return f"[{lo}, {hi}]"


def in_range(p: ParamSpec, value: float) -> bool:
    return (p.low is None or value >= p.low) and (p.high is None or value <= p.high)


def quantity(name: str, raw):
    """``raw`` (a number or a quantity text) as a Quantity, or OverrideProblem."""
    if isinstance(raw, (bool, np.bool_)):
        raise OverrideProblem(f"override {name}={short(raw)}: a bool is not a number; give a number like 0.02 "
                              "or a quantity like '0.02 m/s'")
    if isinstance(raw, numbers.Integral) and not isinstance(raw, bool):
        raw = int(raw)
    elif isinstance(raw, numbers.Real):
        raw = float(raw)
    if isinstance(raw, str):
        text = raw.strip()
        try:
            raw = float(text)
        except (ValueError, OverflowError):
            raw = text
    try:
        return parse_quantity(raw)
    except UnitError as exc:
        raise OverrideProblem(f"override {name}={short(raw)}: {exc}") from None


def value_of(p: ParamSpec, raw, dimension: str | None = None) -> float:
    """The SI value of an override of param ``p``, checked for kind, unit and range, or OverrideProblem.

    ``dimension``: the param's, where ``p`` does not know it yet (a derived param while loading)."""
    q = quantity(p.name, raw)
    want = p.dimension if dimension is None else dimension
    if q.dimension is not None and q.dimension != want:
        raise OverrideProblem(f"override {p.name}={short(raw)}: {p.name!r} is {Dims.name(want)}, "
                              f"not {Dims.name(q.dimension)}")
    if not in_range(p, q.value):
        hint = ""
        if want == "angle" and p.low is not None and p.high is not None:  # a plain number is radians: say so
            deg = math.degrees(q.value)
            hint = (f"; {q.value:g} rad = {deg:.0f} deg" + (f", write {q.value:g}deg for degrees"
                                                            if q.dimension is None else "")
                    + f"; the range is {math.degrees(p.low):.0f}..{math.degrees(p.high):.0f} deg")
        raise OverrideProblem(f"override {p.name}={short(raw)} is outside {p.name!r}'s documented range "
                              f"{range_text(p)} (SI units){hint}")
    return q.value


def colour_value(name: str, raw) -> int:
    """An override of a colour: a reading, a whole number 0..1023 (a bool is not one), or OverrideProblem."""
    value = math.nan
    if not isinstance(raw, (bool, np.bool_)):
        try:
            value = float(raw.strip()) if isinstance(raw, str) else float(raw)
        except (TypeError, ValueError, OverflowError):
            value = math.nan
    if not (math.isfinite(value) and value.is_integer() and READING_LOW <= value <= READING_HIGH):
        raise OverrideProblem(f"override {name}={short(raw)}: colour {name!r} takes a reading, a whole number 0..1023")
    return int(value)


# ---------------------------------------------------------------- a batch: values per robot
def check_robots(n) -> int:
    """A batch's number of robots: a whole number in 1..MAX_ROBOTS, before anything is allocated."""
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, numbers.Integral) or not 1 <= n <= MAX_ROBOTS:
        raise UsageError(f"a batch takes the number of robots, a whole number from 1 to {MAX_ROBOTS:,}, got {n!r}")
    return int(n)


def _column(spec: MachineSpec, name: str, value, n: int) -> np.ndarray:
    """One override for ``n`` robots: every distinct value checked by :func:`value_of`."""
    p = spec.params[name]
    if isinstance(value, (str, numbers.Real, np.generic)) and np.ndim(value) == 0:
        try:
            return np.full(n, value_of(p, value.item() if isinstance(value, np.generic) else value))
        except OverrideProblem as exc:
            raise UsageError(str(exc)) from None
    if isinstance(value, (Mapping, set, bytes)) or not hasattr(value, "__len__"):
        raise UsageError(f"override {name!r} for a batch must be one value or a sequence of {n} (one per robot), "
                         f"got {type(value).__name__}")
    if len(value) != n:
        raise UsageError(f"override {name!r} for a batch of {n} robot{'s' * (n != 1)} must be one value or "
                         f"{n} values (one per robot), got {len(value)}")
    arr = np.asarray(value, dtype=object) if not isinstance(value, np.ndarray) else value
    if arr.ndim != 1:
        raise UsageError(f"override {name!r} must be one value per robot (a flat sequence), got shape {arr.shape}")
    if arr.dtype.kind == "b":
        raise UsageError(f"override {name!r}: a bool is not a number; give numbers or quantities like '0.02 m/s'")
    if arr.dtype.kind in "iuf":
        uniques, where = np.unique(arr, return_inverse=True)
        raws = [u.item() for u in uniques]
    else:
        raws, where, seen = [], np.empty(n, dtype=np.int64), {}
        for i, raw in enumerate(arr):
            key = (type(raw), raw if not isinstance(raw, float) or raw == raw else "nan")
            try:
                where[i] = seen.setdefault(key, len(seen))
            except TypeError:  # unhashable: a list inside the list
                raise UsageError(f"override {name!r}: robot {i}'s value must be a number or a quantity like "
                                 f"'0.02 m/s', got {short(raw)} ({type(raw).__name__})") from None
            if where[i] == len(raws):
                raws.append(raw)
    values = np.empty(len(raws))
    for k, raw in enumerate(raws):
        try:
            values[k] = value_of(p, raw)
        except OverrideProblem as exc:
            robot = int(np.flatnonzero(where == k)[0])
            raise UsageError(f"robot {robot}: {exc}") from None
    return values[where.reshape(-1)]


def _formulas(spec: MachineSpec) -> dict:
    """{derived param: (tree, the params and colours it uses)} of a loaded spec."""
    placeholders = {**{n: 0.0 for n in spec.params}, **{c: float(v) for c, v in spec.colours.items()}}
    out = {}
    for name, p in spec.params.items():
        if p.formula:
            tree = E.parse(p.formula, E.Scope((), (), placeholders, ()), E.NUM)
            out[name] = (tree, D.dependencies(tree))
    return out


def _moved(formulas: dict, overridden: set) -> list[str]:
    """The derived params whose value depends on an overridden one, in an order to evaluate them."""
    names, _ = D.order(formulas, set())
    moved: set[str] = set()
    for name in names:
        if name not in overridden and any(dep in overridden or dep in moved for dep in formulas[name][1]):
            moved.add(name)
    return [n for n in names if n in moved]


def per_robot(spec: MachineSpec, n: int, overrides) -> dict:
    """{param: scalar or (n,) array of SI values} for a batch of ``n`` robots, or UsageError naming the robot.

    ``overrides``: {param: one value or one per robot}, numbers or quantity texts. Robot i's params
    are those of ``load_spec(path, overrides={k: v[i]})``: the same checks, and the derived params
    evaluated again for its values."""
    base = {k: p.value for k, p in spec.params.items()}
    if overrides is None:
        return base
    if not isinstance(overrides, Mapping):
        raise UsageError(f"overrides must be a mapping of param names to one value or one per robot, like "
                         f"{{'exit_speed': [0.01, 0.02]}}, got {type(overrides).__name__}")
    columns = {}
    for name, value in overrides.items():
        if not isinstance(name, str):
            raise UsageError(f"override names must be param names (str), got {name!r} ({type(name).__name__})")
        if name in spec.colours:
            raise UsageError(f"override {name!r} is a colour: the robots of a batch share their colour table, so "
                             f"give it when loading the machine (load_spec(path, overrides={{{name!r}: ...}}))")
        if name not in spec.params:
            raise UsageError(f"override {name!r}: unknown param; " + did_you_mean(name, spec.params, "params"))
        columns[name] = _column(spec, name, value, n)
    formulas = _formulas(spec)
    moved = _moved(formulas, set(columns))
    out = {**base, **columns}
    if not moved:
        return out
    # each distinct combination of the overridden values is one robot's set of params, evaluated once
    names = list(columns)
    rows, which = np.unique(np.stack([columns[k] for k in names], axis=1), axis=0, return_inverse=True)
    which = which.reshape(-1)
    dims = {**{k: p.dimension for k, p in spec.params.items()}, **{c: Dims.READING for c in spec.colours}}
    results = {name: np.empty(len(rows)) for name in moved}
    for r, row in enumerate(rows):
        values = {**base, **dict(zip(names, row.tolist())), **{c: float(v) for c, v in spec.colours.items()}}
        for name in moved:
            p = spec.params[name]
            value = D.value_of(p.formula, values, dims)
            if not math.isfinite(value) or not in_range(p, value):
                robot = int(np.flatnonzero(which == r)[0])
                given = ", ".join(f"{k}={values[k]:g}" for k in names)
                what = "is not a finite number" if not math.isfinite(value) else \
                    f"is outside its range {range_text(p)} (SI units)"
                raise UsageError(f"robot {robot} ({given}): param {name!r} = {p.formula} = {value:g} {what}")
            values[name] = value
            results[name][r] = value
    return {**out, **{name: results[name][which] for name in moved}}


__all__ = ["MAX_ROBOTS", "OverrideProblem", "range_text", "in_range", "quantity", "value_of", "colour_value",
           "check_robots", "per_robot"]
