"""The loader is total: any text loads or raises DefinitionError with a place, fast; dump round-trips."""
from __future__ import annotations

import pytest

import time

from hypothesis import example, given

import thymio_fsm
from thymio_fsm import DefinitionError
from thymio_fsm.lang.dump import dump
from thymio_fsm.testing import documents, machines
from tests.support.budget import budget
from tests.support import MACHINES

# the shipped machines without 'extends' (a mutated child would look for its base in the cwd)
BASES = tuple(p.read_text() for p in sorted(MACHINES.glob("*.yaml")) if "extends:" not in p.read_text())


@pytest.mark.fuzz  # 20 to 30 s of documents: -m fuzz, which CI runs
@budget(ci=300, dev=2000, soak=20000)
@given(documents(BASES))
@example("states:\n  a: {transitions: [{to: a, when: 'x' }]}\n")
@example("states: {a: {drive: {v: 1e999}}}\n")
@example("params: {p: .nan}\nstates: {a: {drive: {v: p}, terminal: true}}\n")
@example("\ufeffstates: {a: {terminal: true}}\n")
@example("states: {a: {terminal: true}}\n\x00")
@example("states:\n  a:\n    transitions:\n      - to: a\n        when: \"left == red\"\n        for: 0 ticks\n")
def test_any_text_loads_or_is_a_located_definition_error(text):
    start = time.perf_counter()
    try:
        thymio_fsm.loads(text, "doc.yaml")
    except DefinitionError as exc:
        assert exc.problems
        for p in exc.problems:
            assert p.loc.line >= 1 and p.loc.col >= 1
            assert str(p).startswith(f"{p.loc.path}:{p.loc.line}:{p.loc.col}: ")
    assert time.perf_counter() - start < 1.0


@budget(ci=100, dev=500)
@given(machines())
def test_load_dump_load_gives_an_equal_machine(text):
    spec = thymio_fsm.loads_spec(text)
    assert thymio_fsm.loads_spec(dump(spec)) == spec


def test_shipped_machines_round_trip():
    for path in sorted(MACHINES.glob("*.yaml")):
        spec = thymio_fsm.load_spec(path)
        assert thymio_fsm.loads_spec(dump(spec)) == spec, path.name
