"""Derived params: a param as a formula of other params and colours, checked for type and cycles."""
from __future__ import annotations

import textwrap

import pytest

import thymio_fsm
from thymio_fsm import DefinitionError
from thymio_fsm.lang.dump import dump as dumps
from tests.support import MACHINES


def doc(params: str) -> str:
    return textwrap.dedent("""
        colours: {blue: 862, red: 730, floor: 1023}
        params:
        %s
        states:
          s:
            drive: {v: speed, w: 0}
            transitions: [{to: s, when: raw(left) > edge and dist(mark) > advance}]
        snapshots: [mark]
        """) % textwrap.indent(textwrap.dedent(params).strip(), "  ")


BASE = """
speed: 0.1 m/s
lane_width: 25 cm
sensor_lead: 7.2 cm
advance: lane_width / 2 + sensor_lead
edge: (red + blue) / 2
"""


def load(params=BASE, overrides=None) -> thymio_fsm.MachineSpec:
    return thymio_fsm.loads_spec(doc(params), overrides=overrides)


def test_formulas_are_evaluated_with_their_dimension():
    spec = load()
    assert spec.params["advance"].value == pytest.approx(0.197)
    assert spec.params["advance"].dimension == "length"
    assert spec.params["edge"].value == 796 and spec.params["edge"].dimension == "reading"


def test_overrides_reach_every_derived_param():
    spec = load(overrides={"lane_width": "20 cm", "red": 650, "blue": "800"})
    assert spec.params["advance"].value == pytest.approx(0.172)
    assert spec.params["edge"].value == 725


def test_a_derived_param_may_itself_be_overridden_with_its_dimension():
    assert load(overrides={"advance": "0.3 m"}).params["advance"].value == 0.3
    with pytest.raises(DefinitionError, match=r"'advance' is a length \(m\), not a speed"):
        load(overrides={"advance": "0.3 m/s"})


def test_the_order_of_formulas_does_not_matter_and_a_cycle_is_named():
    spec = load("""
        advance: lane_width / 2 + sensor_lead
        speed: 0.1 m/s
        edge: (red + blue) / 2
        lane_width: 25 cm
        sensor_lead: 7.2 cm
        """)
    assert spec.params["advance"].value == pytest.approx(0.197)
    with pytest.raises(DefinitionError, match="in a cycle: lane_width -> advance -> lane_width"):
        load(BASE.replace("lane_width: 25 cm", "lane_width: advance * 2"))


@pytest.mark.parametrize("formula, fragment", [
    ("lane_width + speed", "cannot add a speed to a length"),
    ("sensor_lead - 2 mm", "a formula's numbers have no units"),
    ("lane_width / 2 + x", "changes while the robot runs"),
    ("lane_widht / 2", "did you mean 'lane_width'"),
    ("advance", "derived from itself"),
    ("lane_width / 0", "not a finite number"),
    ("cos(lane_width)", "cos() takes an angle"),
    ("__import__('os')", "not part of the language"),
])
def test_bad_formulas_are_errors_at_their_place(formula, fragment):
    with pytest.raises(DefinitionError) as info:
        load(BASE.replace("advance: lane_width / 2 + sensor_lead", f"advance: {formula}"))
    problem = next(p for p in info.value.problems if fragment in p.message)
    assert problem.loc.line == 7, problem


def test_bounds_apply_to_the_derived_value():
    params = BASE.replace("advance: lane_width / 2 + sensor_lead",
                          "advance: {value: lane_width / 2 + sensor_lead, min: 0.05 m, max: 0.25 m}")
    assert load(params).params["advance"].low == 0.05
    with pytest.raises(DefinitionError, match="outside its range"):
        load(params, overrides={"lane_width": "0.5 m"})
    with pytest.raises(DefinitionError, match=r"max is a speed \(m/s\), but its formula gives a length"):
        load(params.replace("max: 0.25 m", "max: 0.25 m/s"))


def test_params_used_only_by_formulas_are_used():
    assert not [w for w in load().warnings if "never used" in w.message]


def test_dump_keeps_the_formula_and_loads_back_equal():
    spec = load()
    text = dumps(spec)
    assert "lane_width / 2 + sensor_lead" in text
    again = thymio_fsm.loads_spec(text)
    assert again == spec and again.params["advance"].formula == spec.params["advance"].formula
    overridden = load(overrides={"advance": "0.3 m"})
    assert thymio_fsm.loads_spec(dumps(overridden)).params["advance"].value == 0.3


def test_a_colour_override_must_be_a_reading():
    with pytest.raises(DefinitionError, match="colour 'red' takes a reading"):
        load(overrides={"red": "bright"})


def test_a_formula_on_a_failed_formula_is_skipped_not_evaluated():
    """Found by the loader-totality property (dev profile): line_follower with its 'black' colour
    deleted made side_margin fail, and line_seen (derived from it) was evaluated on NaN: ValueError."""
    text = (MACHINES / "line_follower.yaml").read_text()
    broken = text.replace("  black: 76                     # Enki's Thymio II over black paper (sim/physics/enki_sensor.py)\n", "")
    assert broken != text
    with pytest.raises(DefinitionError) as info:
        thymio_fsm.loads_spec(broken)
    assert any("'black'" in p.message for p in info.value.problems)
