"""Issue 25: a photo of a real mat, whose pixel colours are never exact. An image track maps each
pixel to the nearest 'pixels:' colour within pixel_tolerance, names what a pixel near none becomes
(unmatched:), and reports the share of such pixels; laps and calibrate work off it."""
from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from PIL import Image

import thymio_fsm
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import TRACKS_DIR, load_track
from tests.support import MACHINES
from thymio_fsm.cli import main

MAT_YAML = open(os.path.join(TRACKS_DIR, "mat.yaml"), encoding="utf-8").read()


def snap(folder, name, junk_share):
    """mat.png as a camera sees it: every channel off by up to 25, and ``junk_share`` of the pixels
    anything at all (glare, dirt)."""
    rgb = np.asarray(Image.open(os.path.join(TRACKS_DIR, "mat.png")).convert("RGB")).astype(int)
    rng = np.random.default_rng(7)
    noisy = rgb + rng.integers(-25, 26, size=rgb.shape)
    junk = rng.random(rgb.shape[:2]) < junk_share
    noisy[junk] = rng.integers(0, 256, size=(int(junk.sum()), 3))
    Image.fromarray(np.clip(noisy, 0, 255).astype(np.uint8)).save(folder / name)


@pytest.fixture(scope="module")
def photo(tmp_path_factory):
    folder = tmp_path_factory.mktemp("photo")
    snap(folder, "photo.png", 0.01)
    snap(folder, "clean.png", 0.0)
    return folder


def write(folder, extra: str):
    path = folder / f"photo_{abs(hash(extra))}.yaml"
    path.write_text(MAT_YAML.replace("image: mat.png", "image: photo.png") + extra)
    return str(path)


def test_an_exact_drawing_still_fails_on_a_stray_pixel_and_says_how_to_read_a_photo(photo):
    with pytest.raises(thymio_fsm.DefinitionError, match="for a photo give 'unmatched: floor'"):
        load_track(write(photo, ""))


def test_a_photo_maps_pixels_to_the_nearest_colour_and_reports_the_rest(photo):
    track = load_track(write(photo, "pixel_tolerance: 120\nunmatched: floor\n"))
    (note,) = track.notes
    share = float(note.split(" %")[0])
    assert 0.3 < share < 1.0, note  # of the 1 % junk, those far from every colour
    exact = load_track(os.path.join(TRACKS_DIR, "mat.yaml"))
    agree = float(np.mean(track.raster == exact.raster))
    assert agree > 0.99  # the noise within tolerance maps back to the drawn colours


def test_square_track_laps_a_photo_whose_channels_are_noisy(photo):
    # every pixel off by up to 25 a channel: within tolerance, so the floor is the drawing's again
    path = write(photo, "pixel_tolerance: 120\nunmatched: floor\n").replace("photo_", "clean_")
    with open(path, "w") as fh:
        fh.write(MAT_YAML.replace("image: mat.png", "image: clean.png") + "pixel_tolerance: 120\nunmatched: floor\n")
    track = load_track(path)
    assert track.notes == ()  # no pixel is far from its colour
    run = simulate(thymio_fsm.load(MACHINES / "square_track.yaml"), track, load_robot("thymio2"), seed=0, laps=2,
                   max_time=600)
    assert run.summary["good_laps"] == 2


def test_bad_photo_keys_are_located_errors(photo):
    with pytest.raises(thymio_fsm.DefinitionError, match=r"pixel_tolerance is \|dr\| \+ \|dg\| \+ \|db\|, a number"):
        load_track(write(photo, "pixel_tolerance: -3\nunmatched: floor\n"))
    with pytest.raises(thymio_fsm.DefinitionError, match="unmatched names the colour .* one of colours: "):
        load_track(write(photo, "unmatched: green\n"))


def test_track_and_calibrate_on_a_photo(photo, capsys):
    path = write(photo, "pixel_tolerance: 120\nunmatched: floor\n")
    assert main(["track", path]) == 0
    assert "note: 0." in capsys.readouterr().out
    assert main(["calibrate", "--track", path, "--samples", "50"]) == 0
    out = capsys.readouterr().out
    assert "blue:" in out and "red:" in out and "floor:" in out
