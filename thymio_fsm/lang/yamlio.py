"""Untrusted YAML text -> a small tree of located nodes, with every limit enforced.

No YAML 1.1 boolean coercion (a state may be called ``on``), no duplicate keys, no
alias bombs, no unbounded documents, no Python object tags: just strings, numbers,
booleans spelt ``true``/``false``, null, mappings and sequences, each with its place.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Union

import yaml

from ..errors import Location, Problem

MAX_DOCUMENT_BYTES = 256 * 1024
MAX_NODES = 20_000  # after alias expansion: bounds what a billion-laughs document can cost
MAX_DEPTH = 64

try:  # the C parser is ~10x faster; marks and resolvers behave the same
    _Base = yaml.CSafeLoader
except AttributeError:  # pragma: no cover - PyYAML built without libyaml
    _Base = yaml.SafeLoader


class _StrictLoader(_Base):
    """SafeLoader whose only booleans are true/false (YAML 1.2), so 'on'/'off'/'yes'/'no' stay strings."""


_StrictLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in _Base.yaml_implicit_resolvers.items()
}
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
for _first in "tTfF":
    _StrictLoader.yaml_implicit_resolvers.setdefault(_first, []).insert(
        0, ("tag:yaml.org,2002:bool", _BOOL))

_SCALAR_TAGS = {
    "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null",
}


@dataclass
class YScalar:
    value: object
    loc: Location
    quoted: bool = False  # written in quotes: an expression inside starts one column later

    kind = "scalar"


@dataclass
class YSeq:
    items: list
    loc: Location

    kind = "list"


@dataclass
class YMap:
    # key -> (key location, value node); insertion ordered as in the text
    items: dict = field(default_factory=dict)
    loc: Location = None

    kind = "mapping"

    def get(self, key, default=None):
        entry = self.items.get(key)
        return entry[1] if entry else default

    def key_loc(self, key) -> Location:
        return self.items[key][0]


YNode = Union[YScalar, YSeq, YMap]


def describe(node) -> str:
    """'a list', 'the string "abc"': how a node is named in an error message."""
    if isinstance(node, YMap):
        return "a mapping"
    if isinstance(node, YSeq):
        return "a list"
    v = node.value
    if v is None:
        return "nothing (null)"
    if isinstance(v, bool):
        return f"the boolean {str(v).lower()}"
    if isinstance(v, (int, float)):
        return f"the number {v!r}"
    return f"the string {v!r}"


def _loc(path: str, mark) -> Location:
    return Location(path, mark.line + 1, mark.column + 1)


class _Converter:
    """Converts a composed node graph, counting every node an alias expands to.

    An alias is the same node object reached twice: it is converted once and shared, but
    its size counts each time, so a billion-laughs document is stopped at the list that
    would expand past MAX_NODES, without ever being expanded.
    """

    def __init__(self, path: str, loader, problems: list[Problem]):
        self.path = path
        self.loader = loader
        self.problems = problems
        self.count = 0
        self.done: dict[int, tuple[YNode, int]] = {}
        self.active: set[int] = set()

    def child(self, node, parent_loc: Location, depth: int) -> YNode:
        cached = self.done.get(id(node))
        if cached is not None:
            converted, size = cached
            self.count += size
            if self.count > MAX_NODES:
                raise _Abort(Problem(parent_loc, f"document too large: this expands to more than {MAX_NODES} "
                                                 "nodes through aliases (an alias bomb?); a behaviour needs "
                                                 "far fewer"))
            return converted
        if id(node) in self.active:
            raise _Abort(Problem(parent_loc, "recursive alias: a node contains itself; nesting deeper than "
                                             "any behaviour needs"))
        return self.convert(node, depth)

    def convert(self, node, depth: int = 0) -> YNode:
        loc = _loc(self.path, node.start_mark)
        before = self.count
        self.count += 1
        if self.count > MAX_NODES:
            raise _Abort(Problem(loc, f"document too large: more than {MAX_NODES} nodes; "
                                      "a behaviour needs far fewer"))
        if depth > MAX_DEPTH:
            raise _Abort(Problem(loc, f"nesting deeper than {MAX_DEPTH} levels"))
        self.active.add(id(node))
        try:
            out = self._convert(node, loc, depth)
        finally:
            self.active.discard(id(node))
        self.done[id(node)] = (out, self.count - before)
        return out

    def _convert(self, node, loc: Location, depth: int) -> YNode:
        if isinstance(node, yaml.ScalarNode):
            if node.tag not in _SCALAR_TAGS:
                raise _Abort(Problem(loc, f"tag {node.tag!r} is not allowed; use plain strings, numbers, "
                                          "true/false, lists and mappings"))
            try:
                value = self.loader.construct_object(node, deep=False)
            except (yaml.YAMLError, ValueError, OverflowError) as exc:
                raise _Abort(Problem(loc, f"bad scalar {node.value!r}: {exc}")) from None
            return YScalar(value, loc, node.style in ("'", '"'))
        if isinstance(node, yaml.SequenceNode):
            if node.tag != "tag:yaml.org,2002:seq":
                raise _Abort(Problem(loc, f"tag {node.tag!r} is not allowed on a list"))
            return YSeq([self.child(n, loc, depth + 1) for n in node.value], loc)
        if isinstance(node, yaml.MappingNode):
            if node.tag != "tag:yaml.org,2002:map":
                raise _Abort(Problem(loc, f"tag {node.tag!r} is not allowed on a mapping"))
            out = YMap({}, loc)
            for key_node, value_node in node.value:
                key_loc = _loc(self.path, key_node.start_mark)
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise _Abort(Problem(key_loc, "YAML merge keys ('<<') are not supported; "
                                                  "use 'extends:' to build on another machine"))
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag not in _SCALAR_TAGS:
                    self.problems.append(Problem(key_loc, "a key must be a plain name"))
                    continue
                key = key_node.value  # the text as written: keys are names, never numbers or booleans
                self.count += 1
                if key in out.items:
                    first = out.items[key][0]
                    self.problems.append(Problem(
                        key_loc, f"duplicate key {key!r} (first defined at line {first.line}); "
                                 "remove one of them"))
                    continue
                out.items[key] = (key_loc, self.child(value_node, key_loc, depth + 1))
            return out
        raise _Abort(Problem(loc, "unsupported YAML node"))  # pragma: no cover


class _Abort(Exception):
    def __init__(self, problem: Problem):
        self.problem = problem


def read_yaml(text: str, path: str, problems: list[Problem]) -> YNode | None:
    """Parse one YAML document. Problems are appended to ``problems``; None when nothing usable came out."""
    origin = Location(path, 1, 1)
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            problems.append(Problem(origin, f"not UTF-8 text: {exc}"))
            return None
    if len(text.encode("utf-8", "surrogatepass")) > MAX_DOCUMENT_BYTES:
        problems.append(Problem(origin, f"document larger than {MAX_DOCUMENT_BYTES // 1024} KiB; "
                                        "a behaviour is a few KiB"))
        return None
    loader = _StrictLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            problems.append(Problem(origin, "the document is empty; expected a mapping with 'states:'"))
            return None
        return _Converter(path, loader, problems).convert(root)
    except _Abort as stop:
        problems.append(stop.problem)
        return None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        loc = _loc(path, mark) if mark else origin
        what = exc.problem or exc.context or "invalid YAML"
        if "expected a single document" in str(exc):
            what = "more than one YAML document ('---'); put one machine per file"
        problems.append(Problem(loc, f"invalid YAML: {what}"))
        return None
    except yaml.YAMLError as exc:
        problems.append(Problem(origin, f"invalid YAML: {exc}"))
        return None
    except RecursionError:
        problems.append(Problem(origin, "nesting too deep to parse; a behaviour needs only a few levels"))
        return None
    finally:
        loader.dispose()


def expr_loc(node: YScalar, offset: int) -> Location:
    """Where character ``offset`` of a scalar's text is in its file (the scalar's own place when its
    text spans lines, or the offset is past a line break), for a problem inside an expression."""
    text = node.value if isinstance(node.value, str) else ""
    if "\n" in text[:offset]:
        return node.loc
    return Location(node.loc.path, node.loc.line, node.loc.col + offset + (1 if node.quoted else 0))


__all__ = ["MAX_DOCUMENT_BYTES", "MAX_NODES", "MAX_DEPTH", "YScalar", "YSeq", "YMap", "describe", "read_yaml",
           "expr_loc"]
