"""Every broken document is rejected with a DefinitionError at the right line:col, fast, with no side effect."""
from __future__ import annotations

import os
import sys
import textwrap
import time

import pytest

import thymio_fsm
from thymio_fsm import DefinitionError

GOOD = """\
sensors: [left, right]
params:
  speed: 0.1 m/s
snapshots: [mark]
states:
  drive:
    drive: {v: speed, w: 0}
    every_tick: [snapshot mark]
    transitions:
      - to: stop
        when: left == red and dist(mark) >= 0.2
  stop:
    transitions:
      - to: drive
        when: left == blue
"""


def with_line(n: int, new: str) -> str:
    """GOOD with line n (1-based) replaced."""
    lines = GOOD.splitlines()
    lines[n - 1] = new
    return "\n".join(lines) + "\n"


def guard(text: str) -> str:
    """GOOD with the first guard replaced; the expression starts at line 11, column 15."""
    return with_line(11, f"        when: {text}")


G = 15  # column where a guard's text starts on line 11

# (case id, document, line, col, a fragment the message must contain)
CASES = [
    ("yaml-unclosed-flow", "states: [a, b\n", 2, 1, "invalid YAML"),
    ("yaml-bad-indent", "states:\n  a:\n    drive: {v: 1}\n   transitions: []\n", 4, 4, "invalid YAML"),
    ("yaml-tab", "states:\n\ta: {}\n", 2, 1, "invalid YAML"),
    ("yaml-two-documents", GOOD + "---\nstates: {}\n", 16, 1, "more than one YAML document"),
    ("yaml-python-tag", "states: !!python/object:os.system {}\n", 1, 9, "not allowed"),
    ("yaml-merge-key", "base: &b {v: 1}\nstates:\n  a:\n    <<: *b\n", 4, 5, "merge keys"),
    ("empty-document", "", 1, 1, "empty"),
    ("not-a-mapping", "- a\n- b\n", 1, 1, "must be a mapping"),
    ("no-states", "params: {a: 1}\n", 1, 1, "needs 'states:'"),
    ("states-not-mapping", "states: [a, b]\n", 1, 9, "non-empty mapping"),
    ("unknown-top-key", "stats: {}\n" + GOOD, 1, 1, "did you mean 'states'"),
    ("duplicate-key", GOOD.replace("  stop:\n", "  drive:\n    drive: {v: 0}\n  stop:\n"), 12, 3, "duplicate key 'drive'"),
    ("unknown-target", with_line(10, "      - to: stpo"), 10, 13, "did you mean 'stop'"),
    ("unknown-initial", "initial: nowhere\n" + GOOD, 1, 10, "unknown state 'nowhere'"),
    ("misspelt-param", guard("left == red and dist(mark) >= sped"), 11, G + 30, "did you mean 'speed'"),
    ("misspelt-colour", guard("left == rde"), 11, G + 8, "did you mean 'red'"),
    ("misspelt-sensor", guard("lefft == red"), 11, G, "did you mean 'left'"),
    ("misspelt-function", guard("dsit(mark) > 1"), 11, G, "did you mean 'dist'"),
    ("misspelt-state-key", with_line(7, "    drvie: {v: speed, w: 0}"), 7, 5, "did you mean 'drive'"),
    ("misspelt-transition-key", with_line(11, "        wen: left == red"), 11, 9, "did you mean 'when'"),
    ("colour-vs-number", guard("left == 862"), 11, G + 5, "cannot compare a colour with a number"),
    ("colour-ordered", guard("left > red"), 11, G, "needs numbers"),
    ("number-as-guard", guard("dist(mark) + 1"), 11, G, "must be a condition"),
    ("and-on-numbers", guard("1 and left == red"), 11, G, "needs conditions"),
    ("not-on-number", guard("not 3"), 11, G + 4, "'not' needs a condition"),
    ("bad-param-value", with_line(3, "  speed: fast"), 3, 10, "expected a number"),
    ("bad-param-unit", with_line(3, "  speed: 0.1 furlongs"), 3, 10, "unknown unit"),
    ("bool-param", with_line(3, "  speed: true"), 3, 10, "must be a number"),
    ("colour-out-of-range", "colours: {blue: 2000, red: 730}\n" + GOOD, 1, 17, "0..1023"),
    ("colour-same-value", "colours: {blue: 730, red: 730}\n" + GOOD, 1, 27, "same reading"),
    ("unknown-snapshot-action", with_line(8, "    every_tick: [snapshot mrak]"), 8, 27, "did you mean 'mark'"),
    ("unknown-action", with_line(8, "    every_tick: [beep]"), 8, 18, "unknown action"),
    ("bad-debounce", with_line(11, "        when: left == red\n        for: soon"), 12, 14, "'for'"),
    ("unreachable-state", GOOD + "  island:\n    transitions: [{to: drive, when: true}]\n", 16, 3, "unreachable"),
    ("bad-state-name", GOOD.replace("  stop:", "  Stop:").replace("to: stop", "to: Stop"), 12, 3, "lower-case"),
    ("reserved-state-name", GOOD.replace("  stop:", "  and:").replace("to: stop", "to: and"), 12, 3, "reserved"),
    ("wrong-extends", "extends: nothere.yaml\n", 1, 10, "not found"),
    ("extends-not-yaml", "extends: /etc/passwd\n", 1, 10, "path of a .yaml file"),
    ("bad-on-bad-input", "on_bad_input: ignore\n" + GOOD, 1, 15, "'raise' or 'stop'"),
    ("transition-not-mapping", GOOD.replace("      - to: stop\n        when: left == red and dist(mark) >= 0.2\n",
                                           "      - stop\n"), 10, 9, "must be a mapping"),
    ("transition-no-to", with_line(10, "      - tow: stop"), 10, 9, "unknown key 'tow'"),
    # forbidden constructs: escapes must die at load time, never run
    ("import", guard("__import__('os').system('touch pwned')"), 11, G + 11, "strings are not part"),
    ("import-call", guard("__import__(os)"), 11, G, "cannot be called"),
    ("dunder-chain", guard("().__class__.__bases__"), 11, G, "empty parentheses"),
    ("dunder-name", guard("__builtins__ == red"), 11, G, "not part of the language"),
    ("lambda", guard('"lambda: 1"'), 11, G + 7, "':' has no meaning"),
    ("lambda-name", guard("lambda x"), 11, G, "'lambda' is not part of the language"),
    ("comprehension", guard('"[x for x in y]"'), 11, G + 1, "subscripts and lists"),
    ("generator", guard("any(x for x in y)"), 11, G, "unknown function 'any'"),
    ("attribute-on-variable", guard("x.real > 0"), 11, G + 1, "only allowed on a snapshot"),
    ("attribute-on-call", guard("cos(yaw).real > 0"), 11, G + 8, "only allowed on a snapshot"),
    ("bad-snapshot-field", guard("mark.z > 0"), 11, G + 5, "fields x, y, yaw, t"),
    ("subscript", guard("mark[0] > 0"), 11, G + 4, "subscripts"),
    ("unknown-call", guard("open(mark) > 0"), 11, G, "cannot be called"),
    ("method-call", guard("left.startswith(red)"), 11, G + 4, "only allowed on a snapshot"),
    ("power-bomb", guard("9**9**9 > 1"), 11, G + 1, "'**' is not allowed"),
    ("walrus", guard("(a := 1) > 0"), 11, G + 3, "':' has no meaning"),
    ("conditional", guard("1 if left == red else 0"), 11, G + 2, "'if' is Python"),
    ("string-literal", guard('left == "red"'), 11, G + 8, "strings are not part"),
    ("wrong-arity", guard("cos(1, 2) > 0"), 11, G, "takes 1 argument"),
    ("deep-nesting-10000", guard("(" * 10_000 + "1" + ")" * 10_000 + " > 0"), 11, G, "longer than"),
    ("deep-nesting", guard("(" * 900 + "1" + ")" * 900 + " > 0"), 11, G + 40, "nested deeper"),
    ("deep-not", guard("not " * 450 + "true"), 11, G + 160, "nested deeper"),
    ("yaml-deep-nesting-10000", "states: " + "[" * 10_000 + "]" * 10_000 + "\n", 1, 1008, "nesting"),
    ("long-expression", guard(" + ".join(["1"] * 1200) + " > 0"), 11, G, "longer than"),
    ("alias-bomb", textwrap.dedent("""\
        a: &a [x, x, x, x, x, x, x, x, x, x]
        b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]
        c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]
        d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]
        e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]
        f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e]
        states: {}
        """), 5, 4, "alias bomb"),
    ("recursive-alias", "states: &s\n  a: *s\n", 2, 3, "recursive alias"),
    ("huge-document", "states:\n" + "#" * (300 * 1024) + "\n", 1, 1, "larger than"),
]


@pytest.mark.parametrize("case_id, text, line, col, fragment", CASES, ids=[c[0] for c in CASES])
def test_broken_document_is_rejected_with_its_place(case_id, text, line, col, fragment, machine_file, tmp_path):
    path = machine_file(text)
    before_files = set(os.listdir(tmp_path))
    before_modules = set(sys.modules)
    start = time.perf_counter()
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.load(path)
    elapsed = time.perf_counter() - start
    problems = info.value.problems
    match = [p for p in problems if fragment in p.message]
    assert match, f"no problem mentions {fragment!r}: {info.value}"
    first = match[0]
    assert (first.loc.line, first.loc.col) == (line, col), str(info.value)
    assert str(info.value).startswith(f"{path}:"), "every message starts with path:line:col"
    assert elapsed < 1.0, f"rejecting took {elapsed:.2f} s"
    assert set(os.listdir(tmp_path)) == before_files, "loading must not create files"
    assert set(sys.modules) - before_modules == set(), "loading must not import anything"
    assert isinstance(info.value, ValueError)


def test_table_is_large_enough():
    assert len(CASES) >= 40


def test_all_problems_of_a_document_are_reported_together(machine_file):
    text = with_line(10, "      - to: stpo").replace("left == blue", "left == bleu")
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.load(machine_file(text))
    messages = [p.message for p in info.value.problems]
    assert any("stpo" in m for m in messages) and any("bleu" in m for m in messages), messages
    lines = str(info.value).splitlines()
    assert len(lines) == len(info.value.problems) >= 2


def test_the_good_document_loads(machine_file):
    ctrl = thymio_fsm.load(machine_file(GOOD))
    assert ctrl.state == "drive"
