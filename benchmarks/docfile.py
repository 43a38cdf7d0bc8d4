"""Writing a measured doc page (docs/fidelity.md, docs/recovery.md) without losing what a person wrote below it."""
from __future__ import annotations

from pathlib import Path


def hand_written_marker(script: str) -> str:
    """The line after which a page is a person's: ``script`` keeps it as it is."""
    return f"<!-- written by hand from here on; benchmarks/{script} keeps it as it is -->"


def write_keeping_hand_written(path, text: str, script: str) -> str:
    """Write ``text`` to ``path``, followed by whatever the page there already has after its marker
    line (sections measured by their own tests, or explanations of a table's changes). Returns what
    was written."""
    out = Path(path)
    marker = hand_written_marker(script)
    kept = out.read_text(encoding="utf-8").partition(marker) if out.exists() else ("", "", "")
    if kept[1]:
        text = text.rstrip("\n") + "\n\n" + marker + kept[2]
    out.write_text(text, encoding="utf-8")
    return text


__all__ = ["hand_written_marker", "write_keeping_hand_written"]
