"""Issue 10, your own circuit and floor: each finding as a test, and the runs it asks for.

Laps are re-judged here by this file's own code (winding round the circuit, lane by lane), not by
sim/judge/metrics.py, so the simulator's figures are checked by an independent computation.
"""
from __future__ import annotations

import json
import math
import os
import pathlib

import numpy as np
import pytest

import thymio_fsm
from sim.judge.floorcheck import FloorMismatch, check_floor
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import TRACKS_DIR, load_track
from sim.world.track_kinds import KINDS
from tests.support import MACHINES, ROOT
from thymio_fsm.cli import main

SQUARE = str(MACHINES / "square_track.yaml")


# ---------------------------------------------------------------- an independent judge
def read_csv(path):
    import csv
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in ("t", "x", "y", "yaw")}


def independent_laps(corners, width, x, y):
    """Good flags of the laps of a trajectory round a convex lane circuit, computed from scratch:
    a lap is one more turn of the robot's bearing from the circuit's centre; a lap is good when on
    each lane, over the central 60 % of its blue part, the robot stays within width / 6 of its axis."""
    c = np.mean(corners, axis=0)
    bearing = np.unwrap(np.arctan2(y - c[1], x - c[0]))
    turns = (bearing - bearing[0]) / (2 * math.pi)
    ends = [int(np.argmax(turns >= k)) for k in range(1, int(turns.max()) + 1)]
    flags, begin = [], 0
    for end in ends:
        xs, ys = x[begin:end + 1], y[begin:end + 1]
        ok = True
        for a, b in zip(corners, corners[1:] + corners[:1]):
            d = np.subtract(b, a)
            length = float(np.hypot(*d))
            u = d / length
            along = (xs - a[0]) * u[0] + (ys - a[1]) * u[1]
            across = -(xs - a[0]) * u[1] + (ys - a[1]) * u[0]
            lo, hi = width / 2 + 0.2 * (length - width), width / 2 + 0.8 * (length - width)
            here = (along >= lo) & (along <= hi) & (np.abs(across) < 0.3)
            ok &= bool(here.any()) and bool(np.abs(across[here]).max() <= width / 6)
        flags.append(ok)
        begin = end
    return flags


def run_cli(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


# ---------------------------------------------------------------- finding 1 and the done-when runs
def test_a_centre_line_follower_on_the_rectangle_is_all_good():
    """Finding 1: the old metric took in the opposite long lane and scored this 0 %."""
    from tests.support.laps import follow
    track = load_track("rectangle")
    t, x, y, h = follow(track, 3)
    from sim.judge.metrics import judge_trace
    laps = judge_trace(track, t, x, y, h)
    assert [lap.good for lap in laps] == [True] * 3
    assert independent_laps(list(track.corners), track.width, x, y) == [True] * 3


@pytest.mark.parametrize("track, sets", [("rectangle", []), ("square_20cm", ["--set", "lane_width=0.2m"]),
                                         ("square_1_5m", [])])
def test_square_track_laps_other_circuits_and_an_independent_judge_agrees(track, sets, tmp_path, capsys):
    trace = tmp_path / "run.csv"
    code, out, err = run_cli(["run", SQUARE, "--track", track, "--laps", "20", "--seed", "1", "--json",
                              "--trace", str(trace), *sets], capsys)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["laps"] == 20 and summary["good_fraction"] >= 0.9, summary
    tr = load_track(track)
    rec = read_csv(trace)
    flags = independent_laps(list(tr.corners), tr.width, rec["x"], rec["y"])
    assert len(flags) >= 20, "finding 7: the trace holds every lap asked for"
    assert sum(flags[:20]) == summary["good_laps"], (flags, summary)


# ---------------------------------------------------------------- finding 2
def test_narrow_lanes_say_which_param_to_set(capsys):
    code, out, err = run_cli(["run", SQUARE, "--track", "square_20cm", "--laps", "1", "--json"], capsys)
    assert code == 0
    assert "lane_width 0.25 m but track 'square_20cm' is 0.2 m wide; run it with --set lane_width=0.2m" in err


def test_one_override_moves_every_param_derived_from_it():
    spec = thymio_fsm.load_spec(SQUARE, overrides={"lane_width": "0.2 m"})
    assert spec.params["advance"].value == pytest.approx(0.1 + 0.072)
    assert spec.params["advance"].formula == "lane_width / 2 + sensor_lead"
    base = thymio_fsm.load_spec(SQUARE)
    assert base.params["advance"].value == pytest.approx(0.197), "the report's 0.2 m on 25 cm lanes (§III)"


# ---------------------------------------------------------------- finding 3
def test_a_floor_the_machine_misreads_is_an_error_naming_both_numbers(capsys):
    code, out, err = run_cli(["run", SQUARE, "--track", "enki_square", "--laps", "1"], capsys)
    assert code != 0 and "Traceback" not in err
    assert "the floor's 'floor' reads 938, which machine 'square_track' classes as nothing (its floor is 1023" in err
    assert "--set blue=800 --set red=650 --set floor=938" in err


def test_derived_readings_follow_the_colours():
    spec = thymio_fsm.load_spec(SQUARE, overrides={"red": "650", "blue": "800", "floor": "938"})
    assert spec.colours == {"blue": 800, "red": 650, "floor": 938}
    assert spec.params["edge_reading"].value == 725 and spec.params["edge_reading"].dimension == "reading"
    assert spec.params["blue_top"].value == pytest.approx(800 + 138 / 3)


def test_colours_too_close_for_the_noise_are_warned(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text(f"extends: {SQUARE}\ncolours: {{green: 672}}\n")
    spec = thymio_fsm.load_spec(m, overrides={"red": "650", "blue": "800", "floor": "938"})
    assert any("'red' (650) and 'green' (672) are 22 apart" in w.message for w in spec.warnings), "validate says so"
    warnings = check_floor(spec, load_track("enki_square"), load_robot("thymio2"))
    assert any("2 x tolerance + 3 x sensor noise (130)" in w for w in warnings)


def test_an_enki_floor_needs_only_its_colours():
    ctrl = thymio_fsm.load(SQUARE, overrides={"blue": 800, "red": 650, "floor": 938})
    run = simulate(ctrl, load_track("enki_square"), load_robot("thymio2"), seed=1, laps=20, max_time=20 * 160 + 300)
    assert run.summary["laps"] == 20 and run.summary["good_fraction"] >= 0.9, run.summary


# ---------------------------------------------------------------- finding 4
@pytest.mark.parametrize("machine, tracks", [
    ("square_track.yaml", ["square", "square_20cm", "square_1_5m", "rectangle", "hexagon", "mat"]),
    ("line_follower.yaml", ["oval", "figure8"]),
])
def test_tracks_name_their_colours_as_the_machines_do(machine, tracks):
    spec = thymio_fsm.load_spec(MACHINES / machine)
    for name in tracks:
        track = load_track(name)
        assert set(track.colours) <= set(spec.colours), name
        check_floor(spec, track)  # raises on a misread colour
    # a floor without the colours a machine asks about: said, not refused (the machine may not need them all)
    warnings = check_floor(thymio_fsm.load_spec(SQUARE), load_track("oval"))
    assert any("compares its sensors with 'blue', 'floor', 'red', which track 'oval' does not show" in w
               for w in warnings), warnings
    # and a colour it asks about, misread, is refused
    with pytest.raises(FloorMismatch, match="the floor's 'white' reads 938, which .* classes as nothing"):
        check_floor(thymio_fsm.loads_spec("colours: {black: 300, white: 1000}\nstates:\n  a:\n"
                                          "    transitions: [{to: a, when: left == white}]\n"), load_track("oval"))


# ---------------------------------------------------------------- finding 5
def test_every_key_of_every_track_kind_is_documented():
    doc = (ROOT / "docs" / "tracks.md").read_text()
    for kind, cls in KINDS.items():
        section = doc.split(f"## `{kind}`")[1].split("\n## ")[0]
        for key in cls.keys:
            if key in ("kind", "name"):
                continue
            assert f"`{key}`" in section, f"docs/tracks.md, kind {kind}: key {key!r} is not described"


def test_every_shipped_track_starts_on_its_track_facing_along_it():
    for f in sorted(os.listdir(TRACKS_DIR)):
        if not f.endswith(".yaml"):
            continue
        track = load_track(f[:-5])
        assert os.path.exists(os.path.join(TRACKS_DIR, "previews", f[:-5] + ".png")), f"{f} has no preview"
        if track.centreline is None:  # an arena (boxes.yaml): a floor to roam, no track to start on
            assert track.kind == "arena" and track.value_at(*track.start[:2]) == track.floor_value, f
            continue
        x, y, yaw = track.start
        s, lat, d = track.centreline.project(x, y)
        assert track.value_at(x, y) != track.floor_value, f"{f}: the default start is on the floor"
        heading = track.centreline.at(s)[2]
        assert abs(math.remainder(yaw - heading, 2 * math.pi)) < 1e-6, f"{f}: not facing the travel direction"
        if track.corners:  # on the colour of the middle of the first lane, not in a corner square
            mx, my, _ = track.centreline.at((track.stretches[0].lo + track.stretches[0].hi) / 2)
            assert track.colour_at(x, y) == track.colour_at(mx, my), f"{f}: the default start is not on a lane"
        assert os.path.exists(os.path.join(TRACKS_DIR, "previews", f[:-5] + ".png")), f"{f} has no preview"


def image_track(tmp_path, geometry=""):
    from PIL import Image
    img = np.full((100, 200, 3), 255, dtype=np.uint8)
    img[40:60, :, :] = (0, 0, 255)
    Image.fromarray(img).save(tmp_path / "band.png")
    p = tmp_path / "band.yaml"
    p.write_text("kind: image\nimage: band.png\nresolution: 2 mm\ncolours: {floor: 1023, blue: 862}\n"
                 "pixels: {'#ffffff': floor, '#0000ff': blue}\n" + geometry)
    return p


def test_a_track_that_cannot_count_laps_says_so(tmp_path, capsys):
    p = image_track(tmp_path)
    code, out, err = run_cli(["run", SQUARE, "--track", str(p), "--laps", "3"], capsys)
    assert code == 2 and "cannot count laps" in err
    code, out, err = run_cli(["run", SQUARE, "--track", str(p), "--max-time", "5"], capsys)
    assert code == 0 and "cannot count laps (no centre-line)" in out


def test_the_shipped_image_track_counts_laps_from_its_corners():
    track = load_track("mat")
    assert track.kind == "image" and track.can_count_laps and len(track.corners) == 4
    ctrl = thymio_fsm.load(SQUARE)
    run = simulate(ctrl, track, load_robot("thymio2"), seed=2, laps=3, max_time=900)
    assert run.summary["laps"] == 3 and run.summary["good_laps"] >= 2, run.summary


# ---------------------------------------------------------------- finding 6
def test_a_run_that_stops_short_scores_against_the_laps_asked_for():
    ctrl = thymio_fsm.load(SQUARE)
    run = simulate(ctrl, load_track("square"), load_robot("thymio2"), seed=1, laps=20, max_time=260)
    s = run.summary
    assert s["laps_requested"] == 20 and 1 <= s["laps"] < 20
    assert s["good_fraction"] == s["good_laps"] / 20 <= s["laps"] / 20


# ---------------------------------------------------------------- finding 7
@pytest.mark.parametrize("laps", [1, 3])
def test_a_run_asked_for_l_laps_holds_l_laps_by_an_outside_count(laps):
    ctrl = thymio_fsm.load(SQUARE)
    track = load_track("square")
    run = simulate(ctrl, track, load_robot("thymio2"), seed=4, laps=laps, max_time=laps * 200 + 100)
    flags = independent_laps(list(track.corners), track.width, run.trace.x, run.trace.y)
    assert len(run.laps) == laps and len(flags) == laps, "the old corner boxes stopped a run before its last lap"


# ---------------------------------------------------------------- calibrate
def test_calibrate_from_a_track_writes_a_machine_that_reads_it(tmp_path, capsys):
    out = tmp_path / "enki_square_track.yaml"
    code, text, err = run_cli(["calibrate", "--track", "enki_square", "--machine", SQUARE, "--out", str(out)], capsys)
    assert code == 0, err
    spec = thymio_fsm.load_spec(out)
    assert spec.colours == pytest.approx({"blue": 800, "red": 650, "floor": 938}, abs=3)
    assert 40 <= spec.colour_tolerance <= 60
    check_floor(spec, load_track("enki_square"), load_robot("thymio2"))
    assert "sd 1" in text or "sd 9" in text, "the noise seen is reported"


def test_calibrate_from_a_labelled_recording(tmp_path, capsys):
    rec = tmp_path / "rec.csv"
    rng = np.random.default_rng(0)
    lines = ["t,ground_left,ground_right,label"]
    for k, (colour, value) in enumerate([("blue", 800)] * 50 + [("red", 650)] * 50 + [("floor", 938)] * 50):
        lines.append(f"{k / 10},{value + rng.normal(0, 8):.0f},{value + rng.normal(0, 8):.0f},{colour}")
    rec.write_text("\n".join(lines) + "\n")
    code, text, err = run_cli(["calibrate", "--trace", str(rec)], capsys)
    assert code == 0, err
    assert "blue: 80" in text and "red: 65" in text and "floor: 93" in text and "100 readings" in text


def test_calibrate_from_a_simulated_runs_trace(tmp_path, capsys):
    trace = tmp_path / "run.csv"
    sets = ["--set", "blue=800", "--set", "red=650", "--set", "floor=938"]
    assert main(["run", SQUARE, "--track", "enki_square", "--laps", "1", "--trace", str(trace), *sets]) == 0
    capsys.readouterr()
    code, text, err = run_cli(["calibrate", "--trace", str(trace), "--track", "enki_square"], capsys)
    assert code == 0, err
    values = dict(line.split(":")[0].split()[-1:] + [int(line.split(":")[1].split()[0])]
                  for line in text.splitlines() if line.startswith("  "))
    assert values == pytest.approx({"blue": 800, "red": 650}, abs=4), "a good lap never reads the floor"


def test_calibrate_on_a_robot_asks_for_each_colour_and_reads_both_sensors():
    import asyncio

    from tests.support.fakes import FakeClient, FakeNode
    from thymio_fsm.adapters.thymio import calibrate_colours
    node, asked = FakeNode(ground=(801, 799)), []

    def ask(colour):
        asked.append(colour)
        node.v.prox.ground.delta = {"blue": [801, 799], "red": [651, 649]}[colour]
    got = asyncio.run(calibrate_colours(FakeClient(), node, ["blue", "red"], 5, ask))
    assert asked == ["blue", "red"]
    assert got == {"blue": [801, 799] * 5, "red": [651, 649] * 5}


def test_calibrate_needs_one_source(capsys):
    code, _, err = run_cli(["calibrate"], capsys)
    assert code == 2 and "from one source" in err


# ---------------------------------------------------------------- the second behaviour
@pytest.mark.parametrize("track", ["oval", "figure8"])
def test_line_follower_laps_both_paths(track):
    ctrl = thymio_fsm.load(MACHINES / "line_follower.yaml")
    run = simulate(ctrl, load_track(track), load_robot("thymio2"), seed=1, laps=10, max_time=1200)
    assert run.summary["laps"] == 10 and run.summary["good_fraction"] >= 0.9, run.summary


def test_the_readme_walkthrough_files_exist():
    readme = (ROOT / "README.md").read_text()
    assert "## Your own track and floor" in readme
    assert pathlib.Path(TRACKS_DIR, "enki_square.yaml").exists()
