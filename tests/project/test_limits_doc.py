"""docs/limits.md says what the code does: every limit in its tables is the constant named beside
it, and the exit codes are those the command returns (thymio_fsm.cliargs)."""
from __future__ import annotations

import importlib
import re

import pytest

from tests.support import ROOT

DOC = (ROOT / "docs" / "limits.md").read_text()
ROWS = re.findall(r"^\| ([^|]+) \| ([^|]+) \| `([\w.]+)` \|$", DOC, re.M)


def test_the_doc_has_its_tables():
    assert len(ROWS) >= 20


@pytest.mark.parametrize("what, limit, constant", ROWS, ids=[r[2] for r in ROWS])
def test_each_limit_is_its_constant(what, limit, constant):
    module, name = constant.rsplit(".", 1)
    value = getattr(importlib.import_module(module), name)
    number = float(re.search(r"\d+(?:\.\d+)?", limit).group())
    assert number == value, f"docs/limits.md says {what}: {limit}; {constant} is {value}"


def test_the_exit_codes_are_the_commands():
    from thymio_fsm.cliargs import EXIT_CHECK_FAILED, EXIT_INTERNAL, EXIT_OK, EXIT_USAGE
    codes = dict(re.findall(r"^\| (\d+) \| ([^|]+) \|$", DOC, re.M))
    assert set(codes) == {str(EXIT_OK), str(EXIT_CHECK_FAILED), str(EXIT_USAGE), str(EXIT_INTERNAL), "130"}
    assert "internal error" in codes[str(EXIT_INTERNAL)]
    assert codes[str(EXIT_OK)] == "ok" and "check failed" in codes[str(EXIT_CHECK_FAILED)]


def test_the_robot_ranges_are_the_profile_loader_s():
    from sim.world.robot import _RANGES
    said = {name: (lo_bracket, float(lo), float(hi)) for name, lo_bracket, lo, hi in
            re.findall(r"`(\w+)` ([(\[])(\d+(?:\.\d+)?), (\d+(?:\.\d+)?)\]", DOC)}
    said["actuation_delay"] = ("[", 0.0, float(re.search(r"`actuation_delay` from 0 to (\d+)", DOC).group(1)))
    assert set(said) == set(_RANGES)
    for name, (low, high, open_low, _) in _RANGES.items():
        assert said[name] == ("(" if open_low else "[", low, high), name
