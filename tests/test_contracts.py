"""Issue 26's small contracts: a registered backend is not replaced by accident; the version is the
package's; importing the library changes no one's logging; the fuzzed machines use every variable."""
from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version

import pytest
from hypothesis import HealthCheck, given, settings

import thymio_fsm
from thymio_fsm.lang import expr as E
from thymio_fsm.testing import machines


def test_a_registered_backend_is_replaced_only_when_asked():
    with pytest.raises(thymio_fsm.UsageError, match="'transitions' is registered already"):
        thymio_fsm.register_backend("transitions", "my_package.backend:Mine")
    assert thymio_fsm._REGISTRY["transitions"] == "thymio_fsm.backends.transitions:Controller"
    thymio_fsm.register_backend("transitions", "thymio_fsm.backends.transitions:Controller")  # the same: fine
    thymio_fsm.register_backend("spare", "thymio_fsm.backends.compiled:Controller")
    try:
        thymio_fsm.register_backend("spare", "thymio_fsm.backends.transitions:Controller", replace=True)
        assert thymio_fsm._REGISTRY["spare"].endswith("transitions:Controller")
    finally:
        thymio_fsm._REGISTRY.pop("spare")
        thymio_fsm.BACKENDS = tuple(thymio_fsm._REGISTRY)


def test_the_version_is_the_installed_packages():
    assert thymio_fsm.__version__ == version("thymio_fsm")


def test_importing_sets_no_logger_level():
    code = ("import logging, thymio_fsm, thymio_fsm.backends.transitions; "
            "print(logging.getLogger('transitions.core').level)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "0", out.stderr


def test_the_fuzzed_machines_use_every_variable_of_the_language():
    # ticks_in_state was never drawn (Dims.TICKS was not among the drawn dimensions), so a backend
    # without state clocks passed the conformance suite
    seen = set()

    @settings(max_examples=60, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(machines())
    def collect(doc):
        seen.update(v for v in E.VARIABLES if v in doc)
    collect()
    assert seen == set(E.VARIABLES)
