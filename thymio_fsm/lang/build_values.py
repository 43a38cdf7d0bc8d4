"""The loader's Builder, its colours, params and limits: each value read with its place."""
from __future__ import annotations

import math

from . import overrides as O
from ..errors import did_you_mean
from .keys import _LOOKS_LIKE_QUANTITY, DEFAULT_COLOURS
from .overrides import range_text
from .resolve import resolve
from .spec import ParamSpec
from .units import UnitError, parse_quantity, short
from .yamlio import YMap, YScalar, describe
from ..runtime import READING_HIGH, READING_LOW


class ValuesSection:
    """Builder methods for the colours, params (and derived params) and limits."""

    def colours(self, node) -> dict:
        if node is None:
            return dict(DEFAULT_COLOURS)
        if not isinstance(node, YMap) or not node.items:
            self.error(node.loc, f"'colours' must map colour names to raw readings (0..1023), "
                                 f"got {describe(node)}")
            return dict(DEFAULT_COLOURS)
        out = {}
        for name, (kloc, value) in node.items.items():
            if not self.name_ok(name, kloc, "colour"):
                continue
            raw = self.scalar(value, int, f"colour {name!r}")
            if raw is None:
                continue
            if not READING_LOW <= raw <= READING_HIGH:
                self.error(value.loc, f"colour {name!r} must be a reading in 0..1023, got {short(raw)}")
                continue
            out[name] = int(raw)
        overridden = {}
        for name in [k for k in self.overrides if k in out]:
            raw = self.overrides.pop(name)
            try:
                out[name] = O.colour_value(name, raw)
                overridden[name] = raw
            except O.OverrideProblem as exc:
                self.error(node.items[name][1].loc, str(exc))
        # distinct after the overrides: '--set red=862' where blue is 862 is the same mistake as in the file
        seen: dict = {}
        for name, raw in out.items():
            other = seen.setdefault(raw, name)
            if other != name:
                how = "".join(f" (overridden by {k}={overridden[k]!r})" for k in (other, name) if k in overridden)
                self.error(node.items[name][1].loc, f"colours {other!r} and {name!r} have the same reading "
                                                    f"{raw}{how}; a sensor could not tell them apart")
        self.colour_values = dict(out)
        return out

    def close_colours(self, colours, tolerance, node):
        """Warn where two colours' classes overlap: a reading between them goes to the nearer one."""
        names = list(colours)
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                gap = abs(colours[a] - colours[b])
                if gap < 2 * tolerance:
                    loc = node.items[b][1].loc if isinstance(node, YMap) and b in node.items else self.root.loc
                    self.warn(loc, f"colours {a!r} ({colours[a]}) and {b!r} ({colours[b]}) are {gap} apart, less "
                                   f"than 2 x colour_tolerance ({2 * tolerance:g}): readings between them are "
                                   f"classed by whichever is nearer; drop a colour the machine does not use, or "
                                   f"lower colour_tolerance")

    def params(self, node) -> dict:
        out = {}
        self.formula_nodes: dict = {}
        if node is not None and not isinstance(node, YMap):
            self.error(node.loc, f"'params' must map names to numbers like 0.01 or '0.01 m/s', "
                                 f"got {describe(node)}")
            node = None
        items = node.items if node is not None else {}
        for name, (kloc, value) in items.items():
            if not self.name_ok(name, kloc, "param"):
                continue
            p = self.param(name, value)
            if p is not None:
                out[name] = p
        for name, raw in self.overrides.items():
            if name not in out:
                where = node.loc if node is not None else self.root.loc
                self.error(where, f"override {name}={raw!r}: unknown param {name!r}; "
                           + did_you_mean(name, out, "params"))
                continue
            p = out[name]
            if p.formula:  # a derived param overridden: a constant, checked once its formula's dimension is known
                self.overridden_formulas[name] = raw
                continue
            try:
                value = O.value_of(p, raw)
            except O.OverrideProblem as exc:
                self.error(p.loc, str(exc))
                continue
            out[name] = ParamSpec(name, value, p.dimension, str(raw), p.loc, p.low, p.high, p.description)
        return self.derive(out)

    def derive(self, out: dict) -> dict:
        """Evaluate the derived params in dependency order (thymio_fsm/lang/derived.py)."""
        return resolve(self, out, getattr(self, "colour_values", {}))

    in_range = staticmethod(O.in_range)

    def param(self, name: str, node, kind: str = "param") -> ParamSpec | None:
        """``0.01 m/s``, or ``{value: 0.01 m/s, min: 0.001 m/s, max: 0.15 m/s, description: ...}``."""
        fields = {"value": node}
        if isinstance(node, YMap):
            self.check_keys(node, ("value", "min", "max", "description"), f"{kind} {name!r}")
            fields = {k: node.get(k) for k in ("value", "min", "max") if node.get(k) is not None}
            if "value" not in fields:
                self.error(node.loc, f"{kind} {name!r} needs 'value:'")
                return None
        qs = {}
        value_node = fields["value"]
        if isinstance(value_node, YScalar) and isinstance(value_node.value, str) \
                and not _LOOKS_LIKE_QUANTITY.match(value_node.value):
            return self.formula_param(name, node, fields)
        for key, v in fields.items():
            what = f"{kind} {name!r}" + ("" if key == "value" else f" {key}")
            if not isinstance(v, YScalar) or isinstance(v.value, bool) or v.value is None:
                self.error(v.loc, f"{what} must be a number, optionally with a unit ('0.01 m/s', '20 deg'), "
                                  f"got {describe(v)}")
                return None
            try:
                qs[key] = parse_quantity(v.value)
            except UnitError as exc:
                self.error(v.loc, f"{what}: {exc}")
                return None
        q = qs["value"]
        for key in ("min", "max"):
            if key in qs and qs[key].dimension not in (None, q.dimension):
                self.error(fields[key].loc, f"{kind} {name!r} {key} is {qs[key].dimension}, but its value is "
                                            f"{q.dimension or 'a plain number'}")
                return None
        low = qs["min"].value if "min" in qs else None
        high = qs["max"].value if "max" in qs else None
        desc = self._text(node.get("description"), "'description'") if isinstance(node, YMap) else ""
        p = ParamSpec(name, q.value, q.dimension, str(fields["value"].value), fields["value"].loc, low, high, desc)
        if low is not None and high is not None and low > high:
            self.error(fields["min"].loc, f"{kind} {name!r}: min {low:g} is above max {high:g}")
            return None
        if not self.in_range(p, q.value):
            self.error(fields["value"].loc, f"{kind} {name!r} = {q.value:g} is outside its range {range_text(p)}")
            return None
        return p

    def formula_param(self, name, node, fields) -> ParamSpec | None:
        """A derived param: its formula is parsed and evaluated once every param is read."""
        bounds = {}
        for key in ("min", "max"):
            if key in fields:
                try:
                    bounds[key] = parse_quantity(fields[key].value if isinstance(fields[key], YScalar) else None)
                except UnitError as exc:
                    self.error(fields[key].loc, f"param {name!r} {key}: {exc}")
                    return None
        self.formula_nodes[name] = fields["value"]
        self.formula_bounds[name] = bounds
        desc = self._text(node.get("description"), "'description'") if isinstance(node, YMap) else ""
        text = fields["value"].value.strip()
        return ParamSpec(name, math.nan, None, text, fields["value"].loc,
                         bounds["min"].value if "min" in bounds else None,
                         bounds["max"].value if "max" in bounds else None, desc, formula=text)

    def limits(self, node) -> dict:
        out = {"v": math.inf, "w": math.inf}
        if node is None:
            return out
        if not isinstance(node, YMap):
            self.error(node.loc, f"'limits' must be a mapping with v and w, got {describe(node)}")
            return out
        self.check_keys(node, ("v", "w"), "'limits'")
        for key, dim in (("v", "speed"), ("w", "angular_speed")):
            val = node.get(key)
            if val is None:
                continue
            try:
                q = parse_quantity(val.value if isinstance(val, YScalar) else None)
            except UnitError as exc:
                self.error(val.loc, f"limits.{key}: {exc}")
                continue
            if q.dimension not in (None, dim) or q.value <= 0:
                self.error(val.loc, f"limits.{key} must be a positive {dim.replace('_', ' ')}, got {val.value!r}")
                continue
            out[key] = q.value
        return out


__all__ = ["ValuesSection"]
