"""Finding and reading the simulator's own YAML files: tracks and robot profiles."""
from __future__ import annotations

import os

from thymio_fsm.errors import DefinitionError, Location, Problem, did_you_mean
from thymio_fsm.toolkit import not_a_file
from thymio_fsm.toolkit import read_yaml

# the sim package's folder, which holds the built-in tracks/ and robots/ beside its sub-packages
SIM_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAX_BYTES = 256 * 1024  # a track or robot file is a page of YAML; an image track's pixels are in its PNG


def builtin_names(folder: str) -> list[str]:
    """The names of the YAML files in ``folder`` (a built-in track, robot or machine), sorted."""
    return sorted(f[:-5] for f in os.listdir(folder) if f.endswith(".yaml"))


def read_builtin(name_or_path: str, folder: str, what: str, problems: list[Problem]):
    """(path, located YAML tree) of a file given by path or by the name of a built-in in ``folder``."""
    path = name_or_path
    if not isinstance(path, str) or "\x00" in path:
        raise DefinitionError([Problem(Location(repr(name_or_path), 1, 1), f"not a {what} name or path")])
    if not os.path.exists(path):
        candidate = os.path.join(folder, f"{name_or_path}.yaml")
        if not os.path.exists(candidate):
            raise DefinitionError([Problem(Location(name_or_path, 1, 1), f"no such {what}; "
                                           + did_you_mean(name_or_path, builtin_names(folder), f"built-in {what}s"))])
        path = candidate
    why = not_a_file(path)
    if why:
        raise DefinitionError([Problem(Location(path, 1, 1), f"cannot read {what}: it {why}")])
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise DefinitionError([Problem(Location(path, 1, 1), f"cannot read {what}: {exc.strerror or exc}")]) from None
    if len(data) > MAX_BYTES:
        raise DefinitionError([Problem(Location(path, 1, 1), f"a {what} file is at most {MAX_BYTES // 1024} KiB; "
                                                             "this one is larger")])
    return path, read_yaml(data, path, problems)


def load_builtin(name_or_path: str, folder: str, what: str, build):
    """``build(root, path, problems)`` of a file read as read_builtin reads it; a DefinitionError with
    every problem's place where the file, or what it builds, is wrong."""
    problems: list[Problem] = []
    path, root = read_builtin(name_or_path, folder, what, problems)
    built = build(root, path, problems) if root is not None else None
    errors = [p for p in problems if p.severity == "error"]
    if errors or built is None:
        raise DefinitionError(errors or [Problem(Location(path, 1, 1), f"invalid {what}")])
    return built


__all__ = ["SIM_DIR", "MAX_BYTES", "builtin_names", "read_builtin", "load_builtin"]
