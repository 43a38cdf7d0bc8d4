"""The thymio-fsm core commands, and the JSON Schema editors use."""
from __future__ import annotations

import jsonschema
import pytest
import yaml

import thymio_fsm
from thymio_fsm.cli import main
from thymio_fsm.lang.schema import machine_schema
from tests.support import MACHINES

SHIPPED = sorted(MACHINES.glob("*.yaml"))


def test_there_are_shipped_machines():
    assert {p.name for p in SHIPPED} >= {"square_track.yaml", "stress_exit_fast.yaml",
                                         "stress_turn_100.yaml", "no_adjust.yaml"}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_machine_matches_the_schema_and_names_it(path):
    text = path.read_text()
    assert text.startswith("# yaml-language-server: $schema=../thymio_fsm/lang/schema/machine.schema.json")
    jsonschema.validate(yaml.safe_load(text), machine_schema())


def test_schema_rejects_what_the_loader_rejects():
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"states": {"a": {"drvie": {}}}}, machine_schema())


def test_validate_exits_0_on_the_shipped_machines(capsys):
    assert main(["validate", *map(str, SHIPPED)]) == 0
    assert "square_track.yaml: ok" in capsys.readouterr().out


def test_validate_exits_1_with_path_line_col(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("states:\n  a:\n    transitions: [{to: b}]\n")
    assert main(["validate", str(bad)]) == 1
    assert capsys.readouterr().err.startswith(f"{bad}:3:")


@pytest.mark.parametrize("fmt", ["mermaid", "dot"])
def test_diagram_names_every_state(fmt, capsys):
    assert main(["diagram", str(MACHINES / "square_track.yaml"), "--format", fmt]) == 0
    out = capsys.readouterr().out
    for state in thymio_fsm.load_spec(MACHINES / "square_track.yaml").states:
        assert state in out
    assert out.startswith("stateDiagram-v2" if fmt == "mermaid" else "digraph")


@pytest.mark.parametrize("fmt, edge", [("mermaid", " --> "), ("dot", " -> ")])
def test_a_machine_wide_transition_is_one_edge_not_one_per_state(fmt, edge, capsys):
    # issue 25: square_track's 'always' safety net was drawn from each of its 9 states (7,589 px of dot)
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    assert main(["diagram", str(MACHINES / "square_track.yaml"), "--format", fmt]) == 0
    out = capsys.readouterr().out
    to_net = [ln for ln in out.splitlines() if edge in ln and "out_of_bounds" in ln.split(edge)[1]]
    own = sum(1 for st in spec.states.values() for tr in st.transitions if tr.dest == "out_of_bounds")
    assert len(to_net) == own + len(spec.always) and "any state but look_around, seek, out_of_bounds" in out


def test_show_resolves_overrides(capsys):
    assert main(["show", str(MACHINES / "square_track.yaml"), "--set", "exit_speed=0.1", "--source"]) == 0
    out = capsys.readouterr().out
    assert "exit_speed         = 0.1" in out and "python: " in out


@pytest.mark.parametrize("argv, fragment", [
    (["show", str(MACHINES / "square_track.yaml"), "--set", "exit_sped=0.1"], "did you mean 'exit_speed'"),
    (["show", str(MACHINES / "square_track.yaml"), "--set", "exit_speed"], "NAME=VALUE"),
    (["show", "no/such/file.yaml"], "cannot read"),
])
def test_cli_errors_are_clear(argv, fragment, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code, err = exc.code, str(exc.code)
    else:
        err = capsys.readouterr().err
    assert code not in (0, None)
    assert fragment in err
