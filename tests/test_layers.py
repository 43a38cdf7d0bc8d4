"""Issue 26: the layers of .importlinter hold, and the check can fail: an upward import breaks it."""
from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT

needs_linter = pytest.mark.skipif(shutil.which("lint-imports") is None,
                                  reason="import-linter is not installed (pip install -e '.[dev]')")


def lint(cwd, config=".importlinter"):
    return subprocess.run(["lint-imports", "--config", config, "--no-cache"], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


@needs_linter
def test_the_layers_hold():
    out = lint(ROOT)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "0 broken" in out.stdout


@needs_linter
def test_an_upward_import_breaks_them(tmp_path):
    # the language importing a backend, in a copy of the tree: the check must fail
    copy = tmp_path / "tree"
    for name in ("thymio_fsm", "sim"):
        shutil.copytree(ROOT / name, copy / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / ".importlinter", copy / ".importlinter")
    units = copy / "thymio_fsm" / "lang" / "units.py"
    units.write_text(units.read_text() + "\n\ndef _upward():\n    from ..backends import plan  # noqa: F401\n")
    out = subprocess.run(["lint-imports", "--config", ".importlinter", "--no-cache"], cwd=copy, capture_output=True,
                         text=True, timeout=300, env={"PYTHONPATH": str(copy), "PATH": sys.prefix + "/bin:/usr/bin:/bin"})
    assert out.returncode != 0 and "thymio_fsm.lang.units -> thymio_fsm.backends.plan" in out.stdout, out.stdout[-2000:]
