"""A machine document read and merged: ``extends`` followed (bounded, no cycles), a variant merged
onto its base, before anything is built."""
from __future__ import annotations

import os

from ..errors import Location, Problem, did_you_mean
from ..inputs import not_a_file
from .keys import MAX_EXTENDS_DEPTH
from .yamlio import YMap, YScalar, describe, read_yaml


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


__all__ = ["read_document", "extends_chain", "read_text", "merge"]
