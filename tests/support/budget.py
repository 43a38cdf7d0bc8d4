"""Per-test example budgets under the named hypothesis profiles (ci, dev, soak).

A cheap property may run 200 examples in CI where a simulated one can afford 15; each test says
what it costs, and the profile chosen with HYPOTHESIS_PROFILE scales all of them together.
"""
from __future__ import annotations

import os

from hypothesis import settings

PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")


def budget(ci: int, dev: int | None = None, soak: int | None = None):
    n = {"ci": ci, "triage": ci, "dev": dev or 4 * ci, "soak": soak or 25 * ci}.get(PROFILE, ci)
    return settings(max_examples=n)
