"""Issue 26: the layers of .importlinter hold, and the check can fail: an upward import breaks it."""
from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from tests.support import ROOT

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


def copy_of_the_tree(tmp_path):
    copy = tmp_path / "tree"
    for name in ("thymio_fsm", "sim"):
        shutil.copytree(ROOT / name, copy / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / ".importlinter", copy / ".importlinter")
    return copy


def lint_copy(copy):
    return subprocess.run(["lint-imports", "--config", ".importlinter", "--no-cache"], cwd=copy, capture_output=True,
                          text=True, timeout=300, env={"PYTHONPATH": str(copy), "PATH": sys.prefix + "/bin:/usr/bin:/bin"})


@needs_linter
@pytest.mark.parametrize("module, upward, chain", [
    # the language importing a backend
    ("thymio_fsm/lang/units.py", "from ..backends import plan", "thymio_fsm.lang.units -> thymio_fsm.backends.plan"),
    # the simulator's physics importing its engine, and its world importing a study
    ("sim/physics/kinematics.py", "from sim.engine import run", "sim.physics.kinematics -> sim.engine.run"),
    ("sim/world/robot.py", "from sim.studies import sweep", "sim.world.robot -> sim.studies.sweep"),
])
def test_an_upward_import_breaks_them(tmp_path, module, upward, chain):
    # in a copy of the tree, inside a function (a lazy import is a dependency too): the check must fail
    copy = copy_of_the_tree(tmp_path)
    path = copy / module
    path.write_text(path.read_text() + f"\n\ndef _upward():\n    {upward}  # noqa: F401\n")
    out = lint_copy(copy)
    assert out.returncode != 0 and chain in out.stdout, out.stdout[-2000:]
