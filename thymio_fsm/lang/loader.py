"""YAML text -> MachineSpec: reads, merges ``extends``, applies overrides, checks every field.

Every problem is collected with its place, and all of them are raised together as one
DefinitionError, so a user fixes a document in one pass.
"""
from __future__ import annotations

import math
import numbers
import os
import re
from collections.abc import Mapping
from dataclasses import replace

from . import dims as Dims
from . import expr as E
from . import overrides as O
from ..inputs import not_a_file
from ..errors import DefinitionError, Location, Problem, UsageError, did_you_mean
from .spec import Action, Debounce, MachineSpec, ParamSpec, StateSpec, TransitionSpec
from .overrides import range_text
from .resolve import resolve
from .units import UnitError, parse_quantity, short
from .validate import validate
from .yamlio import YMap, YScalar, YSeq, describe, expr_loc, read_yaml

MAX_EXTENDS_DEPTH = 8
MAX_STATES = 500
MAX_TRANSITIONS = 5000
# '0.2 m', '-3', '1e-3 rad/s' (or a unit mistake like '0.2 metres'): a quantity; anything else is a formula
_LOOKS_LIKE_QUANTITY = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*[A-Za-z/]*\s*$")
NAME = re.compile(r"^[a-z][a-z0-9_]{0,63}$")
RESERVED = set(E.KEYWORDS) | set(E.VARIABLES) | set(E.FUNCTIONS) | {"unknown", "tick", "state", "machine"}

DEFAULT_COLOURS = {"blue": 862, "red": 730, "floor": 1023}  # report §II (its green served one test only)
DEFAULT_TOLERANCE = 50.0
TOP_KEYS = ("name", "description", "extends", "sensors", "colours", "colour_tolerance", "params",
            "snapshots", "initial", "limits", "on_bad_input", "reload_state", "always", "states")
STATE_KEYS = ("description", "drive", "on_enter", "on_exit", "every_tick", "transitions", "terminal", "tags")
TRANSITION_KEYS = ("to", "when", "for", "do", "description")
ALWAYS_KEYS = TRANSITION_KEYS + ("except",)


def read_document(path: str, problems: list[Problem], _chain: tuple = (), _by: Location | None = None,
                  _top: Location | None = None) -> YMap | None:
    """Read ``path`` and everything it ``extends``, merged into one located tree.

    ``_by`` is the ``extends:`` that asked for this file, ``_top`` the one in the file that was
    given: a cycle is reported where it closes, a chain too deep in the given file, the one to
    change, never in a base it names.
    """
    origin = Location(path, 1, 1)
    real = os.path.realpath(path)
    if real in _chain:
        problems.append(Problem(_by or origin, "'extends' forms a cycle: "
                                + " -> ".join(os.path.basename(p) for p in (*_chain, real))))
        return None
    if len(_chain) >= MAX_EXTENDS_DEPTH:
        problems.append(Problem(_top or _by or origin, f"'extends' chains deeper than {MAX_EXTENDS_DEPTH} files ("
                                               + " -> ".join(os.path.basename(p) for p in (*_chain, real))
                                               + "); extend a file nearer the base"))
        return None
    why = not_a_file(path)
    if why:
        problems.append(Problem(origin, f"cannot read machine file: it {why}"))
        return None
    try:
        with open(path, "rb") as fh:
            data = fh.read(300 * 1024)
    except OSError as exc:
        problems.append(Problem(origin, f"cannot read machine file: {exc.strerror or exc}"))
        return None
    return _resolve_extends(read_yaml(data, path, problems), path, problems, (*_chain, real), _top)


def extends_chain(path: str) -> list[str]:
    """The files a machine file extends, nearest first, as far as they can be read: what a command
    writing a file must not overwrite (thymio_fsm/cliargs.check_outputs). Never an error."""
    out, seen = [], {os.path.realpath(path)}
    for _ in range(MAX_EXTENDS_DEPTH):
        if not_a_file(path):
            break
        try:
            with open(path, "rb") as fh:
                root = read_yaml(fh.read(300 * 1024), path, [])
        except OSError:
            break
        ext = root.get("extends") if isinstance(root, YMap) else None
        if not (isinstance(ext, YScalar) and isinstance(ext.value, str)):
            break
        path = os.path.join(os.path.dirname(path), ext.value)
        if os.path.realpath(path) in seen or not os.path.isfile(path):
            break
        seen.add(os.path.realpath(path))
        out.append(path)
    return out


def read_text(text: str, path: str, problems: list[Problem]) -> YMap | None:
    return _resolve_extends(read_yaml(text, path, problems), path, problems, ())


def _resolve_extends(root, path, problems, chain, top=None):
    if root is None:
        return None
    if not isinstance(root, YMap):
        problems.append(Problem(root.loc, f"a machine must be a mapping of keys like 'states:', "
                                          f"but this document is {describe(root)}"))
        return None
    ext = root.get("extends")
    if ext is None:
        return root
    if not (isinstance(ext, YScalar) and isinstance(ext.value, str) and ext.value.endswith((".yaml", ".yml"))):
        problems.append(Problem(ext.loc, f"'extends' takes the path of a .yaml file, got {describe(ext)}"))
        return None
    base_path = os.path.join(os.path.dirname(path), ext.value)
    if not os.path.isfile(base_path):
        near = []
        folder = os.path.dirname(base_path) or "."
        if os.path.isdir(folder):
            near = [f for f in os.listdir(folder) if f.endswith((".yaml", ".yml"))]
        problems.append(Problem(ext.loc, f"'extends' file {ext.value!r} not found (looked for {base_path}); "
                                + did_you_mean(os.path.basename(ext.value), near, "machines there")))
        return None
    before = len(problems)
    base = read_document(base_path, problems, chain, ext.loc, top or ext.loc)
    if base is None or len(problems) > before and any(p.severity == "error" for p in problems[before:]):
        if base is None and len(problems) == before:  # pragma: no cover - defensive
            problems.append(Problem(ext.loc, f"cannot use {ext.value!r} as a base"))
        return None
    items = dict(root.items)
    del items["extends"]
    return merge(base, YMap(items, root.loc), problems)


def merge(base: YMap, child: YMap, problems: list[Problem], where: tuple = ()) -> YMap:
    """Child keys win; mappings merge key by key; ``null`` removes an inherited key; lists are replaced.

    A param the base bounds (``{value: ..., min: ..., max: ...}``) keeps its bounds when the child
    gives only a new value: the bounds document what the behaviour tolerates, and a variant of a
    few lines should not drop them unawares. A child that restates the map replaces them.
    """
    out = dict(base.items)
    for key, (kloc, value) in child.items.items():
        if where == ("params",) and isinstance(value, YScalar) and value.value is not None and key in out \
                and isinstance(out[key][1], YMap) and "value" in out[key][1].items:
            bounded = dict(out[key][1].items)
            bounded["value"] = (kloc, value)
            out[key] = (kloc, YMap(bounded, out[key][1].loc))
            continue
        if isinstance(value, YScalar) and value.value is None:
            if key in out:
                del out[key]
            else:
                problems.append(Problem(kloc, f"'{key}: null' removes an inherited key, but the base has no "
                                              f"{key!r}; " + did_you_mean(key, out, "inherited keys here")))
        elif isinstance(value, YMap) and key in out and isinstance(out[key][1], YMap):
            out[key] = (kloc, merge(out[key][1], value, problems, (*where, key)))
        else:
            out[key] = (kloc, value)
    return YMap(out, child.loc if child.loc else base.loc)


class Builder:
    """Turns a merged tree into a MachineSpec, collecting every problem on the way."""

    def __init__(self, root: YMap, path: str, overrides: dict | None, problems: list[Problem]):
        self.root = root
        self.path = path
        self.overrides = dict(overrides or {})
        self.problems = problems
        self.used_params: set[str] = set()
        self.read_snapshots: set[str] = set()
        self.taken_snapshots: set[str] = set()
        self.label_counts: dict[str, int] = {}
        self.formula_bounds: dict = {}
        self.overridden_formulas: dict = {}

    # -- reporting
    def error(self, loc, message):
        self.problems.append(Problem(loc, message))

    def warn(self, loc, message):
        self.problems.append(Problem(loc, message, "warning"))

    def check_keys(self, node: YMap, allowed, where: str):
        for key in node.items:
            if key not in allowed:
                self.error(node.key_loc(key), f"unknown key {key!r} in {where}; "
                           + did_you_mean(key, allowed, "allowed keys"))

    def name_ok(self, name, loc, what) -> bool:
        if not isinstance(name, str) or not NAME.match(name):
            self.error(loc, f"{what} name {name!r} must be lower-case letters, digits and '_', "
                            "starting with a letter (at most 64 characters)")
            return False
        if name in RESERVED:
            self.error(loc, f"{what} name {name!r} is reserved by the language; choose another")
            return False
        return True

    def scalar(self, node, types, what, loc=None):
        tuple_types = types if isinstance(types, tuple) else (types,)
        if isinstance(node, YScalar) and isinstance(node.value, tuple_types) and (
                bool in tuple_types or not isinstance(node.value, bool)):
            return node.value
        self.error(node.loc if node is not None else loc, f"{what} must be {self._tname(types)}, "
                                                          f"got {describe(node)}")
        return None

    @staticmethod
    def _tname(types):
        types = types if isinstance(types, tuple) else (types,)
        names = {str: "a string", int: "a number", float: "a number", bool: "true or false"}
        return " or ".join(dict.fromkeys(names[t] for t in types))

    def name_list(self, node, what) -> list[tuple[str, Location]]:
        if node is None:
            return []
        if not isinstance(node, YSeq):
            self.error(node.loc, f"{what} must be a list of names, got {describe(node)}")
            return []
        out, seen = [], set()
        for item in node.items:
            if not (isinstance(item, YScalar) and isinstance(item.value, str)):
                self.error(item.loc, f"{what} must be names, got {describe(item)}")
                continue
            if item.value in seen:
                self.error(item.loc, f"{item.value!r} is listed twice in {what}")
                continue
            if self.name_ok(item.value, item.loc, what.rstrip("s")):
                seen.add(item.value)
                out.append((item.value, item.loc))
        return out

    # -- sections
    def build(self) -> MachineSpec | None:
        r = self.root
        self.check_keys(r, TOP_KEYS, "the machine")
        name = r.get("name")
        name = self.scalar(name, str, "'name'") if name is not None else os.path.splitext(
            os.path.basename(self.path))[0]
        description = self._text(r.get("description"), "'description'")

        sensors = [s for s, _ in self.name_list(r.get("sensors"), "sensors")] if r.get("sensors") else []
        if r.get("sensors") is None:
            sensors = ["left", "right"]  # the Thymio's two ground sensors, report §II
        elif not sensors and not any(p.severity == "error" for p in self.problems):
            self.error(r.get("sensors").loc, "'sensors' must name at least one ground sensor")

        colours = self.colours(r.get("colours"))
        tol_node = r.get("colour_tolerance")
        tolerance = DEFAULT_TOLERANCE
        if tol_node is not None:
            tolerance = self.scalar(tol_node, (int, float), "'colour_tolerance'")
            if tolerance is not None and not (0 < tolerance <= 512):
                self.error(tol_node.loc, f"'colour_tolerance' must be between 0 and 512, got {short(tolerance)}")
            tolerance = float(tolerance or DEFAULT_TOLERANCE)

        self.close_colours(colours, tolerance, r.get("colours"))
        params = self.params(r.get("params"))
        snapshots = [s for s, _ in self.name_list(r.get("snapshots"), "snapshots")]
        self.snapshot_locs = {s: loc for s, loc in self.name_list(r.get("snapshots"), "snapshots")} \
            if r.get("snapshots") is not None else {}
        # names must not collide across kinds: 'red' cannot be both a colour and a param
        seen: dict[str, str] = {}
        for kind, names in (("sensor", sensors), ("colour", list(colours)), ("param", list(params)),
                            ("snapshot", snapshots)):
            for n in names:
                if n in seen:
                    self.error(r.loc, f"{n!r} is both a {seen[n]} and a {kind}; names must be unique")
                seen.setdefault(n, kind)
        self.scope = E.Scope(tuple(sensors), tuple(colours), {k: p.value for k, p in params.items()},
                             tuple(snapshots), {k: p.dimension for k, p in params.items()})

        on_bad = r.get("on_bad_input")
        on_bad_input = "raise"
        if on_bad is not None:
            val = self.scalar(on_bad, str, "'on_bad_input'")
            if val is not None and val not in ("raise", "stop"):
                self.error(on_bad.loc, f"'on_bad_input' must be 'raise' or 'stop', got {val!r}")
            elif val:
                on_bad_input = val
        limits = self.limits(r.get("limits"))

        states_node = r.get("states")
        if states_node is None:
            self.error(r.loc, "a machine needs 'states:', a mapping of state names to states")
            return None
        if not isinstance(states_node, YMap) or not states_node.items:
            self.error(states_node.loc, f"'states' must be a non-empty mapping of state names, "
                                        f"got {describe(states_node)}")
            return None
        if len(states_node.items) > MAX_STATES:
            self.error(states_node.loc, f"more than {MAX_STATES} states")
            return None
        self.state_names = [n for n in states_node.items]
        for n in self.state_names:
            self.name_ok(n, states_node.key_loc(n), "state")

        always = self.transitions(r.get("always"), None, ALWAYS_KEYS)
        states = {}
        for n, (kloc, node) in states_node.items.items():
            st = self.state(n, kloc, node)
            if st is not None:
                states[n] = st
        initial = self.state_ref(r.get("initial"), "'initial'") if r.get("initial") is not None \
            else self.state_names[0]
        reload_state = self.state_ref(r.get("reload_state"), "'reload_state'") \
            if r.get("reload_state") is not None else None

        for pname, p in params.items():
            if pname not in self.used_params:
                self.warn(p.loc, f"param {pname!r} is never used")
        for s in snapshots:
            loc = self.snapshot_locs.get(s, r.loc)
            if s not in self.taken_snapshots:
                self.warn(loc, f"snapshot {s!r} is never taken (no 'snapshot {s}' action); "
                               "it keeps the pose of the first tick")
            elif s not in self.read_snapshots:
                self.warn(loc, f"snapshot {s!r} is taken but never read")
        if any(p.severity == "error" for p in self.problems):
            return None
        return MachineSpec(
            name=name or "machine", path=self.path, sensors=tuple(sensors), colours=colours,
            colour_tolerance=tolerance, params=params, snapshots=tuple(snapshots), initial=initial,
            states=states, always=tuple(always), on_bad_input=on_bad_input, limits=limits,
            reload_state=reload_state, description=description)

    def _text(self, node, what) -> str:
        if node is None:
            return ""
        val = self.scalar(node, str, what)
        return val or ""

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
            if not 0 <= raw <= 1023:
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

    def param(self, name: str, node) -> ParamSpec | None:
        """``0.01 m/s``, or ``{value: 0.01 m/s, min: 0.001 m/s, max: 0.15 m/s, description: ...}``."""
        fields = {"value": node}
        if isinstance(node, YMap):
            self.check_keys(node, ("value", "min", "max", "description"), f"param {name!r}")
            fields = {k: node.get(k) for k in ("value", "min", "max") if node.get(k) is not None}
            if "value" not in fields:
                self.error(node.loc, f"param {name!r} needs 'value:'")
                return None
        qs = {}
        value_node = fields["value"]
        if isinstance(value_node, YScalar) and isinstance(value_node.value, str) \
                and not _LOOKS_LIKE_QUANTITY.match(value_node.value):
            return self.formula_param(name, node, fields)
        for key, v in fields.items():
            what = f"param {name!r}" + ("" if key == "value" else f" {key}")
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
                self.error(fields[key].loc, f"param {name!r} {key} is {qs[key].dimension}, but its value is "
                                            f"{q.dimension or 'a plain number'}")
                return None
        low = qs["min"].value if "min" in qs else None
        high = qs["max"].value if "max" in qs else None
        desc = self._text(node.get("description"), "'description'") if isinstance(node, YMap) else ""
        p = ParamSpec(name, q.value, q.dimension, str(fields["value"].value), fields["value"].loc, low, high, desc)
        if low is not None and high is not None and low > high:
            self.error(fields["min"].loc, f"param {name!r}: min {low:g} is above max {high:g}")
            return None
        if not self.in_range(p, q.value):
            self.error(fields["value"].loc, f"param {name!r} = {q.value:g} is outside its range {range_text(p)}")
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

    def state_ref(self, node, what) -> str | None:
        name = self.scalar(node, str, what)
        if name is None:
            return None
        if name not in self.state_names:
            self.error(node.loc, f"{what}: unknown state {name!r}; " + did_you_mean(name, self.state_names, "states"))
            return None
        return name

    def expression(self, node, want, what, place=None):
        """The checked tree of an expression; ``place`` is the dimension a drive must have."""
        if node is None:
            return None
        if not isinstance(node, YScalar) or node.value is None:
            self.error(node.loc, f"{what} must be an expression, got {describe(node)}")
            return None
        try:
            tree, dim = E.parse_typed(node.value, self.scope, want)
        except E.ExprError as exc:
            self.error(expr_loc(node, exc.offset), f"{what}: {exc.message}")
            return None
        if place is not None and not Dims.accepts(place, dim):
            other = "v" if place == Dims.ANGULAR else "w"
            self.error(expr_loc(node, 0), f"{what}: {E.to_text(tree)} is {Dims.name(dim)}, but {what} takes "
                       f"{Dims.name(place)}; is it meant for '{other}', or should its param be in "
                       f"{'rad/s or deg/s' if place == Dims.ANGULAR else 'm/s'}?")
            return None
        for sub in E.walk(tree):
            if isinstance(sub, E.Param):
                self.used_params.add(sub.name)
            elif isinstance(sub, (E.Field, E.SnapshotFn)):
                self.read_snapshots.add(sub.snapshot)
        return tree

    def actions(self, node, what) -> tuple[Action, ...]:
        if node is None:
            return ()
        items = node.items if isinstance(node, YSeq) else [node]
        out = []
        for item in items:
            text = item.value if isinstance(item, YScalar) else None
            if not isinstance(text, str):
                self.error(item.loc, f"{what} must be actions like 'snapshot lane_end', got {describe(item)}")
                continue
            parts = text.split()
            if len(parts) != 2 or parts[0] != "snapshot":
                self.error(item.loc, f"unknown action {text!r}; the action is 'snapshot NAME' "
                                     "(copy the odometry pose into a snapshot)")
                continue
            target = parts[1]
            if target not in self.scope.snapshots:
                self.error(expr_loc(item, text.index(target)), f"unknown snapshot {target!r}; "
                           + did_you_mean(target, self.scope.snapshots, "snapshots")
                           + (" (declare it under 'snapshots:')" if not self.scope.snapshots else ""))
                continue
            self.taken_snapshots.add(target)
            out.append(Action("snapshot", target, self.scope.snapshots.index(target), item.loc))
        return tuple(out)

    def debounce(self, node) -> Debounce | None:
        if node is None:
            return None
        try:
            q = parse_quantity(node.value if isinstance(node, YScalar) else None)
        except UnitError as exc:
            self.error(node.loc, f"'for': {exc}; write it as '0.3 s' or '3 ticks'")
            return None
        if q.dimension not in ("time", "ticks") or q.value <= 0:
            self.error(node.loc, f"'for' must be a positive time or tick count like '0.3 s' or '3 ticks', "
                                 f"got {node.value!r}")
            return None
        if q.dimension == "ticks" and not float(q.value).is_integer():
            self.error(node.loc, f"'for' in ticks must be a whole number, got {node.value!r}")
            return None
        return Debounce(q.value, "s" if q.dimension == "time" else "ticks")

    def transitions(self, node, source, allowed) -> list[TransitionSpec]:
        if node is None:
            return []
        where = "'always'" if source is None else f"state {source!r}"
        if not isinstance(node, YSeq):
            self.error(node.loc, f"the transitions of {where} must be a list of "
                                 f"{{to: STATE, when: CONDITION}}, got {describe(node)}")
            return []
        if len(node.items) > MAX_TRANSITIONS:
            self.error(node.loc, f"more than {MAX_TRANSITIONS} transitions")
            return []
        out = []
        for k, item in enumerate(node.items):
            if not isinstance(item, YMap):
                self.error(item.loc, f"a transition of {where} must be a mapping like "
                                     f"{{to: STATE, when: CONDITION}}, got {describe(item)}")
                continue
            self.check_keys(item, allowed, f"a transition of {where}")
            to = item.get("to")
            if to is None:
                self.error(item.loc, f"a transition of {where} needs 'to: STATE'")
                continue
            dest = self.state_ref(to, "'to'")
            when = item.get("when")
            guard = self.expression(when, E.BOOL, "'when'") if when is not None else E.Bool(True)
            debounce = self.debounce(item.get("for"))
            actions = self.actions(item.get("do"), "'do'")
            excepted = ()
            if source is None and item.get("except") is not None:
                excepted = tuple(n for n, loc in self.name_list(item.get("except"), "'except' states")
                                 if self._known_state(n, loc))
            description = self._text(item.get("description"), "'description'")
            if dest is None or guard is None:
                continue
            base = f"{source or 'always'}->{dest}"
            n = self.label_counts.get(base, 0)
            self.label_counts[base] = n + 1
            label = base if n == 0 else f"{base}#{n + 1}"
            out.append(TransitionSpec(source, dest, guard, debounce, actions, item.loc, label,
                                      excepted, description))
        return out

    def _known_state(self, name, loc) -> bool:
        if name in self.state_names:
            return True
        self.error(loc, f"unknown state {name!r}; " + did_you_mean(name, self.state_names, "states"))
        return False

    def state(self, name, kloc, node) -> StateSpec | None:
        if isinstance(node, YScalar) and node.value is None:
            node = YMap({}, kloc)
        if not isinstance(node, YMap):
            self.error(node.loc, f"state {name!r} must be a mapping (drive, transitions, ...), got {describe(node)}")
            return None
        self.check_keys(node, STATE_KEYS, f"state {name!r}")
        drive = node.get("drive")
        v = w = E.Num(0.0)
        if drive is not None:
            if not isinstance(drive, YMap):
                self.error(drive.loc, f"'drive' of state {name!r} must be a mapping {{v: m/s, w: rad/s}}, "
                                      f"got {describe(drive)}")
            else:
                self.check_keys(drive, ("v", "w"), f"the drive of state {name!r}")
                v = self.expression(drive.get("v"), E.NUM, "drive 'v'", Dims.SPEED) if drive.get("v") is not None else v
                w = self.expression(drive.get("w"), E.NUM, "drive 'w'", Dims.ANGULAR) if drive.get("w") is not None else w
        terminal = False
        if node.get("terminal") is not None:
            terminal = bool(self.scalar(node.get("terminal"), bool, "'terminal'"))
        st = StateSpec(
            name=name, v=v, w=w,
            on_enter=self.actions(node.get("on_enter"), "'on_enter'"),
            on_exit=self.actions(node.get("on_exit"), "'on_exit'"),
            every_tick=self.actions(node.get("every_tick"), "'every_tick'"),
            transitions=tuple(self.transitions(node.get("transitions"), name, TRANSITION_KEYS)),
            terminal=terminal, loc=kloc,
            description=self._text(node.get("description"), "'description'"),
            tags=tuple(n for n, _ in self.name_list(node.get("tags"), "tags")))
        if v is None or w is None:
            return None
        return st


def build_spec(root, path: str, overrides: dict | None, problems: list[Problem]) -> MachineSpec | None:
    if root is None:
        return None
    return Builder(root, path, overrides, problems).build()


def _finish(root, path, overrides, problems) -> MachineSpec:
    spec = build_spec(root, path, overrides, problems)
    if spec is not None:
        problems.extend(validate(spec))
    errors = [p for p in problems if p.severity == "error"]
    if errors or spec is None:
        if not errors:  # pragma: no cover - build returns None only with an error recorded
            errors = [Problem(Location(path, 1, 1), "invalid machine")]
        raise DefinitionError(sorted(errors, key=lambda p: (p.loc.path != path, p.loc.path, p.loc.line, p.loc.col)))
    warnings = tuple(p for p in problems if p.severity == "warning")
    return _with_warnings(spec, warnings)


def _with_warnings(spec: MachineSpec, warnings) -> MachineSpec:
    return replace(spec, warnings=tuple(sorted(warnings, key=lambda p: (p.loc.line, p.loc.col))))


def check_path(path, what: str = "path") -> str:
    """A file path as a str, or UsageError saying what was given."""
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise UsageError(f"{what} must be a file path (str or os.PathLike), got {path!r} ({type(path).__name__})")
    text = os.fspath(path)
    if not isinstance(text, str) or not text:
        raise UsageError(f"{what} must be a non-empty file path, got {path!r}")
    if "\x00" in text:
        raise UsageError(f"{what} holds a NUL character, which no file name can: got {text!r}")
    return text


def check_overrides(overrides) -> dict | None:
    """``{name: value}`` with str names and number or str values, or UsageError with the way out."""
    if overrides is None:
        return None
    if not isinstance(overrides, Mapping):
        hint = " (parse 'name=value' text with thymio_fsm.cli.parse_sets)" if isinstance(overrides, str) else ""
        raise UsageError(f"overrides must be a mapping of param names to values, like {{'exit_speed': 0.02}}, "
                         f"got {overrides!r} ({type(overrides).__name__}){hint}")
    for name, value in overrides.items():
        if not isinstance(name, str):
            raise UsageError(f"override names must be param names (str), got {name!r} ({type(name).__name__})")
        if not isinstance(value, (numbers.Real, str)):  # a bool is reported at the param, by the loader
            raise UsageError(f"override {name!r} must be a number or a quantity like '0.02 m/s', got {value!r} "
                             f"({type(value).__name__})")
    return dict(overrides)


def load_spec(path, overrides: dict | None = None) -> MachineSpec:
    """Read a machine file (and what it extends) into a checked MachineSpec, or raise DefinitionError."""
    path = check_path(path, "the machine path")
    overrides = check_overrides(overrides)
    problems: list[Problem] = []
    return _finish(read_document(path, problems), path, overrides, problems)


def loads_spec(text: str, path: str = "<string>", overrides: dict | None = None) -> MachineSpec:
    """Like load_spec, from text; ``extends`` paths are relative to the current directory."""
    if not isinstance(text, (str, bytes)):
        raise UsageError(f"loads_spec takes the YAML text (str), got {type(text).__name__}; to read a file, use "
                         "load_spec(path)")
    if not isinstance(path, str):
        raise UsageError(f"path (the name used in messages) must be a str, got {path!r}")
    overrides = check_overrides(overrides)
    problems: list[Problem] = []
    return _finish(read_text(text, path, problems), path, overrides, problems)
