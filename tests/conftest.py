"""Shared fixtures and the named hypothesis profiles (ci, dev, soak)."""
from __future__ import annotations

import os
import pathlib

import pytest
from hypothesis import HealthCheck, Phase, settings

from tests.support import MACHINES, ROOT  # noqa: F401 - the paths, for fixtures and old imports

# the numpy backend's compiled loops (thymio_fsm/backends/kernel.py) are kept on disk; the random
# machines the tests compile go to a folder of this run's, not to the user's cache
if "THYMIO_FSM_CACHE" not in os.environ:
    import tempfile
    os.environ["THYMIO_FSM_CACHE"] = tempfile.mkdtemp(prefix="thymio_fsm_tests_")

# ci: the same examples on every run, whatever ran before: derandomized and with no example
# database (a database replays examples saved by earlier runs, and targeted examples saved by one
# test's inner strategies would steer another's)
settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
# triage: the ci examples without shrinking, to see at once which properties fail and where
settings.register_profile("triage", parent=settings.get_profile("ci"),
                          phases=[Phase.explicit, Phase.reuse, Phase.generate])
settings.register_profile("dev", max_examples=200, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("soak", max_examples=2500, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def machine_file(tmp_path):
    """Write YAML text to a file and return its path."""
    def write(text: str, name: str = "m.yaml") -> pathlib.Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return write
