"""Round 2 of the bad-input corpus (issue 24): the surfaces added since the first round (sweep,
batch overrides, calibrate, tracks, robot profiles) given the mistakes users made and some
malicious inputs. Each file of tests/bad_inputs/round2 and each command or call below is one case
of a class of issue 24; each ends with a clean error whose first line says where and what (exit 2,
1 for validate), never a traceback, an internal error, or a silent wrong answer."""
from __future__ import annotations

import math
import os
import shlex
import shutil

import numpy as np
import pytest

import thymio_fsm
from tests.support import MACHINES, ROOT
from thymio_fsm import Observation
from thymio_fsm.cli import main
from thymio_fsm.errors import ThymioFSMError

CORPUS = ROOT / "tests" / "bad_inputs" / "round2"
MACHINE = str(MACHINES / "square_track.yaml")
CASES = [tuple(part.strip() for part in line.split(" | ")) for line in (CORPUS / "expected.txt").read_text().splitlines()
         if line.strip() and not line.startswith("#")]
DATA = {"band.png", "transparent.png", "huge_header.png"}  # images the track files name


def run(argv, capsys, want=2):
    code = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err and "internal error" not in err, err
    assert code == want, (argv, code, err)
    return err.splitlines()[0] if err else ""


def test_every_file_of_the_corpus_has_a_case():
    files = {p.name for p in CORPUS.iterdir() if p.name != "expected.txt"} - DATA
    assert files == {name for name, _, _ in CASES}


@pytest.mark.parametrize("name, command, fragment", CASES, ids=[c[0] for c in CASES])
def test_bad_file_gives_its_error(name, command, fragment, tmp_path, capsys):
    path = CORPUS / name
    if name.startswith("stress_"):
        shutil.copy(path, tmp_path / "stress.json")
    argv = [a.format(file=path, machine=MACHINE, dir=tmp_path) for a in shlex.split(command)]
    first = run(argv, capsys, want=1 if argv[0] == "validate" else 2)
    assert fragment in first, first


@pytest.mark.parametrize("argv, fragment", [
    # class 2: was the same trace, byte for byte, as 10
    (["run", MACHINE, "--actuation-delay", "50", "--laps", "1"], "is longer than a control tick at 10 Hz (10 steps)"),
    # class 4: a start outside the walls
    (["run", MACHINE, "--walls", "--start=5,5,0", "--laps", "1"], "puts the robot's body 550 cm past the walls"),
    # class 5: a colour override equal to another colour; a bool colour (the API's {"blue": True})
    (["run", MACHINE, "--set", "red=862", "--laps", "1"], "have the same reading 862 (overridden by red='862')"),
    # class 9: a grid built before its size was checked; bounds of inf; unreachable schemes
    (["sweep", MACHINE, "--param", "exit_speed=0:1:10000", "--param", "cruise_speed=0:1:10000",
      "--scheduler", "serial"], "the grid has 100,000,000 points, more than 10,000"),
    (["sweep", MACHINE, "--param", "exit_speed=0:inf:3", "--scheduler", "serial"], "must be finite numbers"),
    (["sweep", MACHINE, "--param", "exit_speed=0.01", "--scheduler", "tls://127.0.0.1:1"], "over tcp:// only"),
    (["sweep", MACHINE, "--param", "exit_speed=0.01", "--scheduler", "inproc://x"], "over tcp:// only"),
    (["sweep", MACHINE, "--param", "exit_speed=0.01", "--scheduler", "ucx://127.0.0.1:1"], "over tcp:// only"),
    (["replay", MACHINE, "/dev/zero"], "it is a character device, not a file"),
    (["run", "/dev/zero"], "it is a character device, not a file"),
    (["run", MACHINE, "--track", "/dev/zero"], "it is a character device, not a file"),
])
def test_bad_command_gives_its_error(argv, fragment, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    first = run(argv, capsys)
    assert fragment in first, first


@pytest.mark.parametrize("role", ["machine", "track", "trace"])
def test_a_named_pipe_is_refused_not_waited_on(role, tmp_path, capsys):
    fifo = tmp_path / f"pipe.{'csv' if role == 'trace' else 'yaml'}"
    os.mkfifo(fifo)
    argv = {"machine": ["validate", str(fifo)], "track": ["track", str(fifo)],
            "trace": ["replay", MACHINE, str(fifo)]}[role]
    first = run(argv, capsys, want=1 if role == "machine" else 2)
    assert "is a named pipe (FIFO), not a file" in first, first


def test_calibrate_never_writes_over_the_machine_it_extends(tmp_path, capsys):
    # class 8: the user's machine was replaced by one that extends itself
    mine = tmp_path / "mine.yaml"
    shutil.copy(MACHINE, mine)
    before = mine.read_bytes()
    first = run(["calibrate", "--track", "square", "--machine", str(mine), "--out", str(mine)], capsys)
    assert "writing it would destroy an input" in first, first
    assert mine.read_bytes() == before
    link = tmp_path / "link.yaml"
    link.symlink_to(mine)
    assert "would destroy an input" in run(["calibrate", "--track", "square", "--machine", str(mine),
                                            "--out", str(link)], capsys)
    child = tmp_path / "child.yaml"
    assert main(["calibrate", "--track", "square", "--machine", str(mine), "--out", str(child)]) == 0
    capsys.readouterr()
    first = run(["calibrate", "--track", "square", "--machine", str(child), "--out", str(mine)], capsys)
    assert f"(which {child} extends)" in first, first
    assert mine.read_bytes() == before


@pytest.mark.parametrize("out", ["My Floor (v2).yaml", "2nd.yaml", "a-b.c.yaml"])
def test_calibrate_writes_a_machine_that_loads_whatever_its_names(tmp_path, capsys, out):
    # class 7: an --out name that is no machine name, a folder whose name is YAML syntax
    folder = tmp_path / "a: {b}, #c"
    folder.mkdir()
    shutil.copy(MACHINE, folder / "base.yaml")
    assert main(["calibrate", "--track", "square", "--machine", str(folder / "base.yaml"),
                 "--out", str(tmp_path / out)]) == 0
    capsys.readouterr()
    spec = thymio_fsm.load_spec(str(tmp_path / out))
    assert spec.name[0].isalpha() and list(spec.states) == list(thymio_fsm.load_spec(MACHINE).states)


def test_outputs_have_the_mode_the_umask_gives(tmp_path, capsys):
    # class 11: mkstemp's 0600 where the user's umask says 0644
    old = os.umask(0o022)
    try:
        assert main(["run", MACHINE, "--laps", "1", "--trace", str(tmp_path / "t.csv"),
                     "--plot", str(tmp_path / "p.png")]) == 0
    finally:
        os.umask(old)
    capsys.readouterr()
    for name in ("t.csv", "p.png"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o644, name


DERIVED = str(ROOT / "tests" / "bad_inputs" / "round2" / "band.png")  # any file: the calls fail before reading it


@pytest.mark.parametrize("call, fragment", [
    # class 1 and 10: load_batch overrides of the wrong length, type, name or unit; sizes
    (lambda: thymio_fsm.load_batch(MACHINE, 2, overrides={"exit_speed": [0.01, 0.02, 0.03]}), "got 3"),
    (lambda: thymio_fsm.load_batch(MACHINE, 2, overrides={"exit_speed": "3 m"}), "not a length"),
    (lambda: thymio_fsm.load_batch(MACHINE, 2, overrides={"exit_sped": 0.01}), "did you mean 'exit_speed'"),
    (lambda: thymio_fsm.load_batch(MACHINE, 2, overrides={"exit_speed": {1: 2}}), "one value or a sequence"),
    (lambda: thymio_fsm.load_batch(MACHINE, 2, overrides={"lane_width": [0.25, 0.9]}), "robot 1"),
    (lambda: thymio_fsm.load_batch(MACHINE, 10 ** 12), "a whole number from 1 to 1,000,000"),
    # class 5: a bool colour override became 1
    (lambda: thymio_fsm.load(MACHINE, overrides={"blue": True}), "colour 'blue' takes a reading"),
    (lambda: thymio_fsm.load(MACHINE, overrides={"red": 862}), "have the same reading 862"),
    # class 10: an observation with a 400-digit time, or arrays of the wrong shape, on every backend
    *[(lambda b=b: thymio_fsm.load(MACHINE, backend=b).step(Observation(10 ** 400, (862, 862))),
       "too large for a number") for b in ("transitions", "compiled", "numpy")],
    *[(lambda b=b: thymio_fsm.load(MACHINE, backend=b).step(Observation(0.0, np.zeros((2, 2)))),
       "expected a reading 0..1023") for b in ("transitions", "compiled")],
    (lambda: thymio_fsm.load_batch(MACHINE, 2).step(0.0, np.zeros((2, 3)), np.zeros((2, 3))), "expected shape (2, 2)"),
    (lambda: thymio_fsm.load_batch(MACHINE, 2).step(10 ** 400, np.zeros((2, 2)), np.zeros((2, 3))), "too large"),
    (lambda: thymio_fsm.testing.conformance(123), "conformance takes a backend"),
    (lambda: thymio_fsm.testing.conformance("compiled", examples=-1), "examples must be a whole number"),
    (lambda: thymio_fsm.testing.agrees("compiled", thymio_fsm.load_spec(MACHINE), []), "agrees takes a backend"),
    (lambda: thymio_fsm.testing.agrees(thymio_fsm.backend_class("compiled"), "spec", []), "takes a MachineSpec"),
])
def test_bad_call_is_a_library_error_that_says_what(call, fragment):
    import thymio_fsm.testing  # noqa: F401 - for the calls above
    with pytest.raises(ThymioFSMError) as info:
        call()
    assert fragment in str(info.value), str(info.value)


def test_a_16_bit_grey_png_reads_as_its_8_bit_colours(tmp_path):
    # class 4: a 16-bit greyscale PNG was read as all floor (Pillow's RGB conversion clips it to white)
    from PIL import Image

    from sim.world.track import load_track
    grey = np.full((100, 150), 255, np.uint8)
    grey[40:60, :] = 40
    Image.fromarray(grey).save(tmp_path / "g8.png")
    Image.fromarray(grey.astype(np.uint16) * 257).save(tmp_path / "g16.png")
    assert Image.open(tmp_path / "g16.png").mode.startswith("I")
    rasters = []
    for name in ("g8", "g16"):
        (tmp_path / f"{name}.yaml").write_text(
            f"kind: image\nimage: {name}.png\nresolution: 2 mm\ncolours: {{black: 76, white: 938}}\n"
            "pixels: {'#282828': black, '#ffffff': white}\nroles: {floor: white}\n")
        rasters.append(load_track(str(tmp_path / f"{name}.yaml")).raster)
    assert np.array_equal(rasters[0], rasters[1]) and (rasters[1] == 76).sum() == 20 * 150


def test_a_large_image_of_many_colours_stays_within_memory(tmp_path):
    # class 9: a 5000 x 5000 PNG of 32 colours (85 KB on disk) took 11 GB: pixels x colours x channels
    import tracemalloc

    from PIL import Image

    from sim.world.track import load_track
    palette = [(8 * k, 255 - 8 * k, (40 * k) % 256) for k in range(32)]
    idx = (np.add.outer(np.arange(5000) // 160, np.arange(5000) // 160) % 32).astype(np.uint8)
    Image.fromarray(np.array(palette, np.uint8)[idx]).save(tmp_path / "big.png")
    pixels = ", ".join(f"'#{r:02x}{g:02x}{b:02x}': c{k}" for k, (r, g, b) in enumerate(palette))
    colours = ", ".join(f"c{k}: {20 + 30 * k}" for k in range(32))
    (tmp_path / "big.yaml").write_text(f"kind: image\nimage: big.png\nresolution: 1 mm\ncolours: {{{colours}}}\n"
                                       f"pixels: {{{pixels}}}\nroles: {{floor: c0}}\n")
    tracemalloc.start()
    try:
        track = load_track(str(tmp_path / "big.yaml"))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert track.raster.shape == (5000, 5000) and len(np.unique(track.raster)) == 32
    assert peak < 1024 ** 3, f"peak {peak / 2 ** 20:.0f} MiB"
    assert math.isclose(float(track.raster[0, 0]), 20 + 30 * int(idx[-1, 0]))
