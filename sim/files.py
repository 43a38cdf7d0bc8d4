"""Finding and reading the simulator's own YAML files: tracks and robot profiles."""
from __future__ import annotations

import os

from thymio_fsm.errors import DefinitionError, Location, Problem, did_you_mean
from thymio_fsm.yamlio import read_yaml


def read_builtin(name_or_path: str, folder: str, what: str, problems: list[Problem]):
    """(path, located YAML tree) of a file given by path or by the name of a built-in in ``folder``."""
    path = name_or_path
    if not os.path.exists(path):
        candidate = os.path.join(folder, f"{name_or_path}.yaml")
        if not os.path.exists(candidate):
            names = [f[:-5] for f in os.listdir(folder) if f.endswith(".yaml")]
            raise DefinitionError([Problem(Location(name_or_path, 1, 1), f"no such {what}; "
                                           + did_you_mean(name_or_path, names, f"built-in {what}s"))])
        path = candidate
    with open(path, "rb") as fh:
        return path, read_yaml(fh.read(), path, problems)
