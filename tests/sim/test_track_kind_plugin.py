"""Issue 26's recipe for a new track kind: one class, outside the package, that subclasses a kind
base; it registers itself, and a file naming it loads, draws, judges laps and runs."""
from __future__ import annotations

import math

import pytest

import thymio_fsm
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import load_track
from sim.world.track_kinds import KINDS, LaneKind, box_corners  # noqa: F401 - box_corners: the helpers a kind may use
from tests.support import MACHINES


def define_octagon():
    class Octagon(LaneKind):
        """Eight lanes on a regular octagon of corner-centre ``radius``: the recipe's example kind."""

        name = "octagon"
        keys = LaneKind.keys + ("radius",)

        @classmethod
        def corners(cls, r, width):
            radius = r.length("radius", 0.8)
            return [(radius * math.cos(k * math.pi / 4 - math.pi * 5 / 8),
                     radius * math.sin(k * math.pi / 4 - math.pi * 5 / 8)) for k in range(8)]
    return Octagon


@pytest.fixture
def octagon(tmp_path):
    """The kind defined (which registers it) and a file of it; unregistered after, since the
    package's own checks (every shipped kind documented) go over KINDS."""
    kind = define_octagon()
    path = tmp_path / "octagon.yaml"
    path.write_text("kind: octagon\nradius: 0.8 m\nlane_width: 25 cm\n")
    yield str(path), kind
    KINDS.pop("octagon", None)


def test_a_kind_defined_outside_registers_itself_and_loads(octagon):
    octagon, kind = octagon
    assert KINDS["octagon"] is kind
    track = load_track(octagon)
    assert track.kind == "octagon" and track.direction == "ccw" and len(track.corners) == 8
    assert track.centreline.length == pytest.approx(8 * 2 * 0.8 * math.sin(math.pi / 8))


def test_it_runs_and_its_corners_are_checked_against_the_machine(octagon, capsys):
    from thymio_fsm.cli import main
    octagon, _ = octagon
    assert main(["run", str(MACHINES / "square_track.yaml"), "--track", octagon, "--laps", "1",
                 "--set", "turn_angle=45deg", "--max-time", "400"]) == 0
    assert "turn_angle" not in capsys.readouterr().err  # an octagon turns 45 deg: no warning
    run = simulate(thymio_fsm.load(MACHINES / "square_track.yaml", {"turn_angle": "45deg"}), load_track(octagon),
                   load_robot("thymio2"), seed=0, laps=1, max_time=400)
    assert run.summary["laps"] == 1


def test_its_laps_are_judged_as_every_kinds_are(octagon):
    from sim.judge.metrics import judge_trace
    from tests.support.laps import follow
    track = load_track(octagon[0])
    t, x, y, h = follow(track, 2)
    laps = judge_trace(track, t, x, y, h)
    assert len(laps) == 2 and all(lap.good for lap in laps)
    t, x, y, h = follow(track, 2, offset=1.3 * track.stretches[0].tolerance)
    assert not any(lap.good for lap in judge_trace(track, t, x, y, h))
