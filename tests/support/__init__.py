"""What the tests share: the repository's paths, example budgets (budget.py), the language's
independent references (references.py), fake robots and simulators (fakes.py) and a centre-line
follower (laps.py). Tests import these, never each other."""
from __future__ import annotations

import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
MACHINES = ROOT / "machines"

__all__ = ["ROOT", "MACHINES"]
