"""A corpus of bad files (tests/bad_inputs/): each is rejected by the command that reads it, with a
clean error whose first line says where and what (the fragment in expected.txt), exit code 2
(1 for validate, whose job is the check), and never a traceback."""
from __future__ import annotations

import shutil

import pytest

from tests.support import MACHINES, ROOT
from thymio_fsm.cli import main

CORPUS = ROOT / "tests" / "bad_inputs"
EXPECTED = dict(line.split(": ", 1) for line in (CORPUS / "expected.txt").read_text().splitlines()
                if line and not line.startswith("#"))


def test_every_file_of_the_corpus_has_an_expectation():
    files = {p.name for p in CORPUS.iterdir() if p.is_file() and p.name != "expected.txt"}  # round2/: its own test
    assert files == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_file_gives_its_error(name, tmp_path, capsys):
    path = CORPUS / name
    if name.startswith("machine_"):
        argv, want = ["validate", str(path)], 1
    elif name.startswith("track_"):
        argv, want = ["track", str(path)], 2
    elif name.startswith("trace_"):
        argv, want = ["replay", str(MACHINES / "square_track.yaml"), str(path)], 2
    else:
        shutil.copy(path, tmp_path / "stress.json")
        argv, want = ["stress", "--replot", "--out", str(tmp_path)], 2
    code = main(argv)
    err = capsys.readouterr().err
    assert code == want, err
    assert "Traceback" not in err and "internal error" not in err
    first = err.splitlines()[0]
    assert EXPECTED[name] in first, first
