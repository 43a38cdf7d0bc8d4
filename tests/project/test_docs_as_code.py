"""Issue 25: the docs tested as code. Every shell and Python block of README.md and docs/*.md runs
here, as a reader would run it, from a folder of their own; a block that cannot run here says so in
the doc itself, in an HTML comment just before it (invisible on GitHub):

    <!-- doc-test: skip: REASON -->                 not run, and why
    <!-- doc-test: replace "OLD" "NEW": REASON -->  run with OLD replaced (a shorter run)
    <!-- doc-test: needs enki|chromium|aseba|playground -->  skipped where that is missing
    <!-- doc-test: exit N -->                       the block's exit status (default 0)
    <!-- doc-test: prints "TEXT" -->                its output contains TEXT
    <!-- doc-test: pytest -->                       a test file: run it with pytest
    <!-- doc-test: conformance: REASON -->          run with -m conformance (CI runs it), not in the default run
    <!-- doc-test: output of `COMMAND` -->          a block of output: COMMAND prints these lines

A YAML block headed ``# PATH (excerpt...)`` must be lines of PATH, in order.
"""
from __future__ import annotations

from tests.support import ROOT as _ROOT

import glob
import os
import re
import shlex
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # a minute of subprocesses: -m "not slow" leaves it out of a quick loop
ROOT = str(_ROOT)  # the repository
DOCS = ["README.md"] + sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "docs", "*.md")))
MARKER = re.compile(r"^<!-- doc-test: (.*) -->$")
RUN_LANGS = {"bash", "sh", "python"}


def blocks():
    """(doc, line, language, text, directives) of every fenced block."""
    out = []
    for doc in DOCS:
        with open(os.path.join(ROOT, doc), encoding="utf-8") as fh:
            lines = fh.read().splitlines()
        i = 0
        while i < len(lines):
            m = re.match(r"^```(\w*)\s*$", lines[i])
            if not m:
                i += 1
                continue
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            directives, k = [], i - 1
            while k >= 0 and MARKER.match(lines[k]):
                directives.insert(0, MARKER.match(lines[k]).group(1))
                k -= 1
            out.append((doc, i + 1, m.group(1), "\n".join(lines[i + 1:j]) + "\n", directives))
            i = j + 1
    return out


BLOCKS = blocks()
RUNNABLE = [b for b in BLOCKS if b[2] in RUN_LANGS or any(d.startswith("output of") for d in b[4])]


def parse(directives):
    got = {"replace": [], "exit": 0, "prints": [], "needs": [], "skip": None, "pytest": False, "output_of": None}
    for d in directives:
        if d.startswith("skip:"):
            got["skip"] = d[len("skip:"):].strip()
        elif d.startswith("replace "):
            m = re.match(r'replace "(.*?)" "(.*?)": \S', d)
            assert m, f"replace takes \"OLD\" \"NEW\": REASON, got {d!r}"
            got["replace"].append((m.group(1), m.group(2)))
        elif d.startswith("exit "):
            got["exit"] = int(d.split()[1])
        elif d.startswith("prints "):
            got["prints"].append(shlex.split(d[len("prints "):])[0])
        elif d.startswith("needs "):
            got["needs"] += d[len("needs "):].split("|")
        elif d == "pytest":
            got["pytest"] = True
        elif d.startswith("output of "):
            got["output_of"] = d[len("output of "):].strip("` ")
        elif d.startswith("conformance:"):  # a marker for the parametrize below: nothing to do here
            assert d[len("conformance:"):].strip(), "conformance: takes a REASON"
        else:
            raise AssertionError(f"unknown doc-test directive {d!r}")
    return got


def missing(need: str) -> str | None:
    if need == "enki":
        try:
            from sim.engine.enki import EnkiMissing, import_pyenki
            import_pyenki()
        except EnkiMissing:
            return "Enki (python3-enki2) is not installed"
        return None
    if need == "aseba":
        from thymio_fsm.aseba.vm import missing as aseba_missing
        return aseba_missing()
    if need == "playground":  # Playground with its true pose over a private D-Bus (--sim playground)
        from sim.engine.playground import missing as playground_missing
        return playground_missing()
    if need == "chromium":
        return None if shutil.which("chromium") or shutil.which("chromium-browser") else "no chromium"
    raise AssertionError(f"unknown need {need!r}")


@pytest.fixture
def reader_dir(tmp_path):
    """A reader's working folder: a clone's machines/ and examples/ beside the files they write."""
    for name in ("machines", "examples"):
        shutil.copytree(os.path.join(ROOT, name), tmp_path / name)
    return tmp_path


def run(argv, cwd, timeout=600):
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("doc, line, lang, text, directives",
                         [pytest.param(*b, marks=pytest.mark.conformance) if any(d.startswith("conformance:") for d in b[4])
                          else b for b in RUNNABLE], ids=[f"{b[0]}:{b[1]}" for b in RUNNABLE])
def test_every_documented_block_runs_as_written(doc, line, lang, text, directives, reader_dir):
    how = parse(directives)
    if how["skip"]:
        pytest.skip(f"{doc}:{line}: {how['skip']} (said in the doc)")
    for need in how["needs"]:
        why = missing(need)
        if why:
            pytest.skip(f"{doc}:{line}: {why}")
    for old, new in how["replace"]:
        assert old in text, f"{doc}:{line}: replace {old!r}: not in the block"
        text = text.replace(old, new)
    if how["output_of"]:
        done = run(["bash", "-c", how["output_of"]], reader_dir)
        said = done.stdout + done.stderr
        for expected in text.splitlines():
            assert expected.strip() in said, f"{doc}:{line}: the doc shows {expected!r}; the command printed:\n{said}"
        return
    if lang == "python" and how["pytest"]:
        (reader_dir / "test_doc_block.py").write_text(text)
        # one hypothesis seed: the doc's test draws at random for a reader, the same draws here every time
        done = run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--hypothesis-seed=0",
                    "test_doc_block.py"], reader_dir)
    elif lang == "python":
        done = run([sys.executable, "-c", text], reader_dir)
    else:
        done = run(["bash", "-e", "-o", "pipefail", "-c", text], reader_dir)
    said = done.stdout + done.stderr
    assert done.returncode == how["exit"], (f"{doc}:{line}: exit {done.returncode}, the doc expects "
                                            f"{how['exit']}:\n{said[-3000:]}")
    assert "Traceback" not in said, f"{doc}:{line}:\n{said[-3000:]}"
    for expected in how["prints"]:
        assert expected in said, f"{doc}:{line}: the doc says it prints {expected!r}; it printed:\n{said[-3000:]}"


def test_every_block_that_is_not_run_is_output_or_a_listing_or_yaml():
    # a shell or Python block written without a language would escape the test above
    for doc, line, lang, text, directives in BLOCKS:
        if lang in RUN_LANGS or any(d.startswith("output of") for d in directives):
            continue
        first = text.lstrip().split("\n", 1)[0]
        assert lang in ("yaml", "text", "") and not first.startswith(("thymio-fsm ", "python ", "pip ", "import ")), \
            f"{doc}:{line}: a block of commands or code needs its language (bash or python) to be tested"


EXCERPTS = [b for b in BLOCKS if b[2] == "yaml" and re.match(r"# (\S+\.yaml) \(excerpt", b[3])]


@pytest.mark.parametrize("doc, line, lang, text, directives", EXCERPTS, ids=[f"{b[0]}:{b[1]}" for b in EXCERPTS])
def test_a_files_excerpt_in_the_docs_is_its_lines_in_order(doc, line, lang, text, directives):
    # the README showed green: 672, 'advance: 0.2 m' and max(abs(x - lane_end.x), ...), none of them in the file
    path = re.match(r"# (\S+\.yaml)", text).group(1)
    with open(os.path.join(ROOT, path), encoding="utf-8") as fh:
        have = fh.read().splitlines()
    at = 0
    for shown in text.splitlines()[1:]:
        if not shown.strip():
            continue
        try:
            at = have.index(shown, at) + 1
        except ValueError:
            pytest.fail(f"{doc}:{line}: the excerpt's line {shown!r} is not in {path} (after line {at})")


def test_the_docs_have_blocks_to_test():
    assert len(RUNNABLE) >= 15 and EXCERPTS
