"""What the commands say of themselves agrees with the code and with README.md (issue 25's drift)."""
from __future__ import annotations

import subprocess
import sys

from tests.support import ROOT


def test_stress_help_names_every_profile_it_runs():
    from sim.studies.stress import PROFILES
    out = subprocess.run([sys.executable, "-m", "thymio_fsm.cli", "stress", "--help"], capture_output=True,
                         text=True, timeout=120).stdout
    text = " ".join(out.split())
    assert f"under {len(PROFILES)} robot profiles" in text  # it said 'two sensor profiles' and ran three
    assert all(f"{name}: {robot}" in text for name, robot in PROFILES.items())


def test_the_tdmclient_install_line_is_the_readme_s():
    from thymio_fsm.adapters.thymio import INSTALL
    command = INSTALL.split(" in ")[0]
    assert command == "pip install -e '.[thymio]'" and command in (ROOT / "README.md").read_text()


def test_no_doc_or_shipped_file_points_outside_a_clone():
    # the README pointed at ../shared/seed and ../shared/ANCHORS.md, which a clone does not have
    shipped = [p for p in ROOT.rglob("*") if p.is_file() and p.suffix in (".md", ".yaml", ".py")
               and not any(part.startswith(".") for part in p.relative_to(ROOT).parts)]
    assert shipped
    offenders = [str(p.relative_to(ROOT)) for p in shipped
                 if "../shared" in p.read_text(encoding="utf-8", errors="replace")
                 and p.name != "test_docs_drift.py"]
    assert offenders == []


def test_replay_help_says_what_replay_prints():
    out = subprocess.run([sys.executable, "-m", "thymio_fsm.cli", "replay", "--help"], capture_output=True,
                         text=True, timeout=120).stdout
    text = " ".join(out.split())
    # it said it prints 'every later tick' that differs, and that --all prints every one
    assert "every later tick" not in text and "and the first of them" in text and "(--all: every one)" in text


def test_the_benchmark_stress_row_says_it_is_copied_not_measured():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import bench
    finally:
        sys.path.pop(0)
    rows = bench.stress_row()
    assert rows and "not measured by this run" in rows[0] and "copied from it" in rows[0]
    assert "not measured by this run" in (ROOT / "docs" / "benchmarks.md").read_text()



def test_a_regenerated_measured_page_keeps_what_was_written_by_hand_below_its_marker(tmp_path):
    # docs/fidelity.md's explorer and resolution sections and docs/recovery.md's account of a changed
    # start were lost once when their scripts wrote a new table over the whole file
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from docfile import hand_written_marker, write_keeping_hand_written
    finally:
        sys.path.pop(0)
    page = tmp_path / "page.md"
    write_keeping_hand_written(page, "# Table\n\n| a |\n", "x.py")
    assert page.read_text() == "# Table\n\n| a |\n"  # no marker yet: the table alone
    page.write_text(page.read_text() + "\n" + hand_written_marker("x.py") + "\n\nWhy row a moved.\n")
    write_keeping_hand_written(page, "# Table\n\n| b |\n", "x.py")
    assert page.read_text() == "# Table\n\n| b |\n\n" + hand_written_marker("x.py") + "\n\nWhy row a moved.\n"
    for doc, script in (("fidelity.md", "enki_fidelity.py"), ("recovery.md", "recovery_envelope.py")):
        assert hand_written_marker(script) in (ROOT / "docs" / doc).read_text(), doc
