"""Issue 25: the first run in a new environment took 57 s with numba compiling and no word said.
A compile that takes more than a second is announced, once, on a terminal only."""
from __future__ import annotations

import io
import time

import pytest

from thymio_fsm.backends import jit


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def fresh(monkeypatch):
    monkeypatch.setattr(jit, "_announced", [])
    monkeypatch.setattr(jit, "ANNOUNCE_AFTER", 0.05)


def test_a_slow_compile_is_announced_once_on_a_terminal(fresh, monkeypatch):
    err = Terminal()
    monkeypatch.setattr("sys.stderr", err)
    with jit.announce("the simulator's kernels"):
        time.sleep(0.3)
    with jit.announce("another"):
        time.sleep(0.3)
    assert err.getvalue() == ("thymio-fsm: compiling the simulator's kernels (once: numba keeps them for later "
                              "runs) ...\n")


def test_a_quick_load_from_the_cache_says_nothing(fresh, monkeypatch):
    err = Terminal()
    monkeypatch.setattr("sys.stderr", err)
    with jit.announce("the simulator's kernels"):
        pass
    time.sleep(0.15)
    assert err.getvalue() == ""


def test_nothing_is_said_off_a_terminal(fresh, monkeypatch):
    err = io.StringIO()  # a pipe, --json, a log file
    monkeypatch.setattr("sys.stderr", err)
    with jit.announce("the simulator's kernels"):
        time.sleep(0.3)
    assert err.getvalue() == ""


def test_the_stress_bar_moves_as_each_batch_finishes(monkeypatch):
    import tqdm

    from sim.studies import stress
    updates = []

    class Bar:
        def __init__(self, total, **kw):
            self.total = total

        def update(self, n):
            updates.append(n)

        def close(self):
            pass
    monkeypatch.setattr(tqdm, "tqdm", Bar)
    cases = [stress.CASES["baseline"], stress.CASES["exit_0.1"], stress.CASES["line_oval"]]
    out = stress.run_all(1, 1, jobs=2, cases=cases, profiles=("report",), progress=True)
    assert len(updates) == 3 and set(out["report"]) == {"baseline", "exit_0.1", "line_oval"}
