"""Old module names of the flat sim/ of 0.1, kept as aliases for one release (until 0.3).

``import sim.run`` still works: it warns (DeprecationWarning) and gives the module itself,
sim.engine.run, so its names, its state and monkeypatching are the same object's.
"""
from __future__ import annotations

import importlib
import sys
import warnings

REMOVED_IN = "0.3"


def alias(old: str, new: str) -> None:
    """Make the module ``old`` (which is being imported) the module ``new``, with a warning."""
    warnings.warn(f"{old} moved to {new} in 0.2; the old name goes in {REMOVED_IN}: import {new}",
                  DeprecationWarning, stacklevel=3)
    sys.modules[old] = importlib.import_module(new)


__all__ = ["REMOVED_IN", "alias"]
