"""The one check that a document is refused at its place, saying what was wrong."""
from __future__ import annotations

import pytest

import thymio_fsm
from thymio_fsm import DefinitionError


def refused_at(text: str, line: int, col: int, fragment: str) -> None:
    """Loading ``text`` raises DefinitionError with a problem containing ``fragment`` at line:col."""
    with pytest.raises(DefinitionError) as err:
        thymio_fsm.loads_spec(text, "m.yaml")
    problems = [p for p in err.value.problems if fragment in p.message]
    assert problems, [str(p) for p in err.value.problems]
    assert (problems[0].loc.line, problems[0].loc.col) == (line, col), str(problems[0])


__all__ = ["refused_at"]
