"""Issue 30: where a lap is judged. A line follower steers its sensors, 7.2 cm ahead of the axle, so a
path is judged at the sensors' midpoint (the nose); a lane track at the axle, as the report's
"crossed ... on the middle" is about the body. ``judged_at`` in a track file says which."""
from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from hypothesis import example, given, note, strategies as st

from thymio_fsm.errors import DefinitionError
from sim.judge.metrics import CHUNK, LapJudge
from sim.world.track import load_track
from tests.support.budget import budget

LEAD = 0.072  # the Thymio's ground sensors lead its axle by 7.2 cm


def path_track(tmp_path, radius: float, straight: float, shape: str, judged_at: str | None = None):
    if shape == "stadium":
        segs = [f"{{straight: {straight} m}}", f"{{arc: {radius} m, angle: 180 deg}}"] * 2
    else:  # a rounded rectangle
        segs = [f"{{straight: {straight} m}}", f"{{arc: {radius} m, angle: 90 deg}}",
                f"{{straight: {straight / 2} m}}", f"{{arc: {radius} m, angle: 90 deg}}"] * 2
    text = textwrap.dedent(f"""\
        kind: path
        width: 3 cm
        resolution: 2 mm
        from: [0 m, 0 m, 0 deg]
        segments: [{", ".join(segs)}]
        """) + (f"judged_at: {judged_at}\n" if judged_at else "")
    path = tmp_path / "arc.yaml"
    path.write_text(text)
    return load_track(str(path))


def nose_on_the_line(track, laps: float, wobble: float, turn: float, phase: float):
    """Poses (x, y, yaw) of the axle of a robot whose nose runs round the centre-line ``laps`` times,
    1 cm a tick (0.1 m/s at 10 Hz), off the line's middle by up to ``wobble`` and turned from the
    line's heading by up to ``turn``: its nose never leaves the band, its axle may."""
    line = track.centreline
    s = np.arange(0.0, laps * line.length, 0.01)
    cx, cy, heading = line.at(s)
    off = wobble * np.sin(2 * math.pi * s / 0.37 + phase)
    nx, ny = cx - np.sin(heading) * off, cy + np.cos(heading) * off
    yaw = np.unwrap(heading) + turn * np.sin(2 * math.pi * s / 0.23 + 2 * phase)
    return nx - LEAD * np.cos(yaw), ny - LEAD * np.sin(yaw), yaw


def judged(track, x, y, yaw):
    judge = LapJudge(track, 1, 0.1)
    for a in range(0, len(x), CHUNK):
        judge.feed(x[a:a + CHUNK], y[a:a + CHUNK], yaw[a:a + CHUNK])
    return judge.laps[0]


@budget(ci=40, dev=200, soak=2000)
@given(radius=st.floats(0.04, 0.3), straight=st.floats(0.2, 0.8), shape=st.sampled_from(["stadium", "rectangle"]),
       wobble=st.floats(0.0, 0.027), turn=st.floats(0.0, math.radians(25)), phase=st.floats(0, 2 * math.pi))
@example(radius=0.04, straight=0.3, shape="stadium", wobble=0.027, turn=math.radians(25), phase=0.0)
def test_a_path_lap_is_good_whenever_the_nose_stays_within_the_tolerance(tmp_path_factory, radius, straight, shape,
                                                                         wobble, turn, phase):
    """On any closed path with arcs down to 4 cm radius: a robot whose sensors' midpoint stays within
    the line's tolerance (3 cm) all the way round scores every lap good, wherever its axle goes."""
    track = path_track(tmp_path_factory.mktemp("arc"), radius, straight, shape)
    assert track.judged_at == "nose"
    x, y, yaw = nose_on_the_line(track, 2.3, wobble, turn, phase)
    laps = judged(track, x, y, yaw)
    note(f"{len(laps)} laps: {[lap.max_offset for lap in laps]}")
    assert len(laps) == 2 and all(lap.good for lap in laps)


def test_on_a_tight_arc_the_axle_cuts_inside_the_line_that_the_nose_follows(tmp_path):
    """The difference on a 5 cm arc: the nose on the line's middle exactly, facing along it; the axle,
    7.2 cm behind on the tangent, is then sqrt(5^2 + 7.2^2) - 5 = 3.77 cm off the arc, beyond the
    line's 3 cm: judged there, a lap whose sensors never left the line is bad."""
    x, y, yaw = nose_on_the_line(path_track(tmp_path, 0.05, 0.4, "stadium"), 2.3, 0.0, 0.0, 0.0)
    nose = judged(path_track(tmp_path, 0.05, 0.4, "stadium"), x, y, yaw)
    axle = judged(path_track(tmp_path, 0.05, 0.4, "stadium", judged_at="axle"), x, y, yaw)
    assert all(lap.good for lap in nose) and len(nose) == 2
    assert not any(lap.good for lap in axle) and len(axle) == 2
    worst = max(max(lap.max_offset) for lap in axle)
    # measured 3.96 cm: the judge puts a point on the branch its heading follows, a little farther
    # than the arc's 3.77 cm where the arc meets a straight
    assert 0.03 < worst < 0.045, worst


def test_lane_tracks_are_judged_at_the_axle_and_paths_at_the_nose_by_default():
    for name in ("square", "rectangle", "hexagon", "enki_square", "square_box"):
        assert load_track(name).judged_at == "axle", name
    for name in ("oval", "figure8", "hairpin"):
        assert load_track(name).judged_at == "nose", name


@pytest.mark.parametrize("value,what", [("tail", "judged_at is axle"), ("[1, 2]", "got a list")])
def test_a_wrong_judged_at_is_an_error_at_its_place(tmp_path, value, what):
    path = tmp_path / "t.yaml"
    path.write_text(f"kind: path\nfrom: [0 m, 0 m, 0 deg]\nsegments: [{{straight: 1 m}}, {{arc: 0.2 m, angle: 180 deg}}, "
                    f"{{straight: 1 m}}, {{arc: 0.2 m, angle: 180 deg}}]\njudged_at: {value}\n")
    with pytest.raises(DefinitionError) as err:
        load_track(str(path))
    assert "t.yaml:4:12" in str(err.value) and what in str(err.value), str(err.value)


def test_a_wrong_judged_at_is_reported_with_the_file_s_other_mistakes(tmp_path):
    # a path too long to build stopped the reader before it read judged_at: the user fixed one
    # mistake only to be shown the next
    path = tmp_path / "t.yaml"
    path.write_text("kind: path\nwidth: 3 cm\njudged_at: middle\nfrom: [0, 0, 0]\n"
                    "segments:\n  - {arc: 1e308 m, angle: 360 deg}\n")
    with pytest.raises(DefinitionError) as err:
        load_track(str(path))
    text = str(err.value)
    assert "t.yaml:6:3" in text and "at most 100 m" in text, text
    assert "t.yaml:3:12" in text and "judged_at is axle" in text, text
