"""Issue 25: ``sweep`` takes --set, like run and stress; and a finished chunk is reused only for the
machine as loaded (its key hashed the machine's own file, so an edit to the file it extends reused
stale chunks)."""
from __future__ import annotations

import os

import pytest

from sim.studies.sweep import Sweep, SweepError, check, run_sweep
from tests.support import MACHINES
from thymio_fsm.cli import main

MACHINE = str(MACHINES / "square_track.yaml")
POINTS = (("exit_speed", (0.03, 0.05)),)


def test_a_set_applies_to_every_run_as_the_same_param_in_the_file_would(tmp_path):
    variant = tmp_path / "fast_turns.yaml"
    variant.write_text(f"extends: {MACHINE}\nname: square_track\nparams:\n  turn_rate: 1.0 rad/s\n")
    by_set = run_sweep(Sweep(MACHINE, POINTS, 2, 1, chunk=2, sets=(("turn_rate", "1.0 rad/s"),)),
                       str(tmp_path / "a"), "serial", 1)
    by_file = run_sweep(Sweep(str(variant), POINTS, 2, 1, chunk=2), str(tmp_path / "b"), "serial", 1)
    plain = run_sweep(Sweep(MACHINE, POINTS, 2, 1, chunk=2), str(tmp_path / "c"), "serial", 1)
    strip = [{k: v for k, v in r.items() if k != "machine"} for r in by_set]
    assert strip == [{k: v for k, v in r.items() if k != "machine"} for r in by_file]
    assert [r["sim_time_s"] for r in by_set] != [r["sim_time_s"] for r in plain]  # it changed the runs


def test_a_param_set_and_swept_is_an_error():
    with pytest.raises(SweepError, match="exit_speed is given as --set and as --param"):
        check(Sweep(MACHINE, POINTS, 1, 1, sets=(("exit_speed", "0.02"),)))


def test_a_chunk_is_keyed_by_the_machine_as_loaded(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(open(MACHINE, encoding="utf-8").read())
    variant = tmp_path / "variant.yaml"
    variant.write_text("extends: base.yaml\nname: variant\n")
    sweep = Sweep(str(variant), POINTS, 1, 1)
    before = [c["key"] for c in sweep.chunks()]
    base.write_text(base.read_text().replace("cruise_speed: {value: 0.1 m/s", "cruise_speed: {value: 0.12 m/s"))
    assert [c["key"] for c in sweep.chunks()] != before  # the variant's own file did not change
    assert [c["key"] for c in Sweep(str(variant), POINTS, 1, 1, sets=(("turn_rate", "1"),)).chunks()] != \
        [c["key"] for c in sweep.chunks()]


def test_the_command_takes_set(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sweep", MACHINE, "--param", "exit_speed=0.03,0.05", "--runs", "1", "--laps", "1",
                 "--scheduler", "serial", "--set", "turn_rate=1", "--out", str(out)]) == 0
    assert os.path.exists(out / "runs.csv")
