"""The README's Python snippets run as written (from the project root)."""
from __future__ import annotations

import re

import pytest

from tests.support import ROOT

BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_snippet_runs(index, monkeypatch):
    monkeypatch.chdir(ROOT)
    code = BLOCKS[index]
    namespace: dict = {}
    exec(compile(code, f"README.md snippet {index}", "exec"), namespace)  # noqa: S102 - our own README
    for name, fn in list(namespace.items()):
        if name.startswith("test_") and callable(fn):
            fn()


def test_readme_starts_with_the_two_setup_commands():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)```", text, re.S)
    assert blocks[0].strip() == "pip install -e '.[dev]' && thymio-fsm run machines/square_track.yaml"
    assert blocks[1].strip() == "python -m pytest -q"
    assert "python -m pytest -q" in (ROOT / ".ci" / "run").read_text()
