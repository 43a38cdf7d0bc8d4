"""What the commands say of themselves agrees with the code and with README.md (issue 25's drift)."""
from __future__ import annotations

import subprocess
import sys

from tests.conftest import ROOT


def test_stress_help_names_every_profile_it_runs():
    from sim.stress import PROFILES
    out = subprocess.run([sys.executable, "-m", "thymio_fsm.cli", "stress", "--help"], capture_output=True,
                         text=True, timeout=120).stdout
    text = " ".join(out.split())
    assert f"under {len(PROFILES)} robot profiles" in text  # it said 'two sensor profiles' and ran three
    assert all(f"{name}: {robot}" in text for name, robot in PROFILES.items())


def test_the_tdmclient_install_line_is_the_readme_s():
    from thymio_fsm.adapters.thymio import INSTALL
    command = INSTALL.split(" in ")[0]
    assert command == "pip install -e '.[thymio]'" and command in (ROOT / "README.md").read_text()
