"""``thymio-fsm sweep``: the same rows whatever runs it (Dask's LocalCluster, its synchronous
scheduler, no Dask) and however it is chunked; a killed sweep resumes to the same result; a bad
--param is a clear usage error."""
from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

from sim.studies.sweep import Sweep, SweepError, parse_param, run_sweep
from tests.support import MACHINES

MACHINE = str(MACHINES / "square_track.yaml")
SMALL = Sweep(MACHINE, (("exit_speed", (0.03, 0.05)),), runs=2, laps=1, chunk=2)  # fast exits: short laps


def rows_of(sweep, out, scheduler, workers=2):
    return run_sweep(sweep, str(out), scheduler, workers)


def test_serial_rows_are_one_per_run_with_their_point_and_seed(tmp_path):
    rows = rows_of(SMALL, tmp_path, "serial")
    assert [(r["exit_speed"], r["seed"]) for r in rows] == [(0.03, 0), (0.03, 1), (0.05, 0), (0.05, 1)]
    assert all(r["laps"] == 1 and 0 <= r["good_laps"] <= 1 for r in rows)


def test_chunking_does_not_change_a_row(tmp_path):
    one = rows_of(Sweep(MACHINE, SMALL.params, 2, 1, chunk=1), tmp_path / "a", "serial")
    all_ = rows_of(Sweep(MACHINE, SMALL.params, 2, 1, chunk=64), tmp_path / "b", "serial")
    assert one == all_


def test_local_cluster_and_synchronous_scheduler_give_the_serial_rows(tmp_path):
    pytest.importorskip("distributed", reason="Dask distributed is not installed (pip install -e '.[sweep]')")
    serial = rows_of(SMALL, tmp_path / "serial", "serial")
    assert rows_of(SMALL, tmp_path / "sync", "synchronous") == serial
    assert rows_of(SMALL, tmp_path / "cluster", "local", workers=2) == serial


@pytest.mark.slow  # over 15 s of the default run: -m "not slow" leaves it out of a quick loop
@pytest.mark.stress  # 16 s of sweeping: -m stress, which CI runs
def test_a_killed_sweep_resumes_to_the_same_result(tmp_path):
    args = ["--param", "exit_speed=0.03,0.05", "--runs", "2", "--laps", "1", "--chunk", "1",
            "--scheduler", "serial"]
    cmd = [sys.executable, "-m", "thymio_fsm.cli", "sweep", MACHINE, *args]
    whole = tmp_path / "whole"
    assert subprocess.run([*cmd, "--out", str(whole)], capture_output=True, timeout=300).returncode == 0
    cut = tmp_path / "cut"
    proc = subprocess.Popen([*cmd, "--out", str(cut)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    chunks = cut / "chunks"
    deadline = time.time() + 120
    while time.time() < deadline and not (chunks.is_dir() and any(p.suffix == ".json" for p in chunks.iterdir())):
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    kept = [p for p in chunks.iterdir() if p.suffix == ".json"]
    assert 1 <= len(kept) < 4, "killed part-way: some chunks kept, not all"
    assert not (cut / "runs.csv").exists()
    done = subprocess.run([*cmd, "--out", str(cut)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (cut / "runs.csv").read_text() == (whole / "runs.csv").read_text()
    assert sorted(p.name for p in chunks.iterdir()) == sorted(p.name for p in (whole / "chunks").iterdir())


def test_the_command_writes_the_csv_and_the_plot(tmp_path):
    from thymio_fsm.cli import main
    out = tmp_path / "s"
    assert main(["sweep", MACHINE, "--param", "exit_speed=0.01:0.1:2", "--runs", "2", "--laps", "1",
                 "--scheduler", "serial", "--out", str(out)]) == 0
    with open(out / "runs.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and {"exit_speed", "seed", "good_laps", "good_fraction"} <= set(rows[0])
    assert os.path.getsize(out / "sweep.png") > 5000


@pytest.mark.parametrize("spec, message", [
    ("exit_speed", "expected NAME=START:STOP:COUNT or NAME=V1,V2,..."),
    ("exit_speed=", "expected NAME=START:STOP:COUNT"),
    ("exit_speed=0.01:0.1", "a range is START:STOP:COUNT, three numbers"),
    ("exit_speed=0.01:0.1:2.5", "COUNT is a whole number"),
    ("exit_speed=0.01:0.1:0", "COUNT is a whole number"),
    ("exit_speed=fast", "the values must be numbers"),
    ("exit_speed=nan", "every value must be finite"),
    ("exit_speed=0:1:100000", "more than"),
])
def test_bad_param_specs_say_what_would_be_right(spec, message):
    with pytest.raises(SweepError, match=message.replace(".", r"\.").replace("(", r"\(")):
        parse_param(spec)


@pytest.mark.parametrize("argv, message", [
    (["--param", "nope=1,2"], "has no param 'nope'"),
    (["--param", "exit_speed=0.01", "--param", "exit_speed=0.1"], "given twice"),
    ([], "give at least one --param"),
    (["--param", "exit_speed=5"], "outside 'exit_speed''s documented range"),
    (["--param", "exit_speed=0.05", "--scheduler", "foo"], "expected local, synchronous, serial or a Dask"),
    (["--param", "exit_speed=0.05", "--track", "no_such_track"], "no_such_track"),
    (["--param", "exit_speed=0.05", "--robot", "no_such_robot"], "no_such_robot"),
])
def test_bad_sweeps_are_usage_errors(tmp_path, capsys, argv, message):
    from thymio_fsm.cli import main
    if "--scheduler" not in argv:
        argv = [*argv, "--scheduler", "serial"]
    assert main(["sweep", MACHINE, *argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


def test_parquet_holds_the_csv_rows_where_pyarrow_is_installed(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed (the CSV is written without it)")
    from sim.studies.sweep import write_rows
    rows = [{"exit_speed": 0.01, "point": 0, "seed": s, "laps": 2, "good_laps": s, "good_fraction": s / 2}
            for s in range(3)]
    written = write_rows(rows, str(tmp_path))
    assert written == [str(tmp_path / "runs.csv"), str(tmp_path / "runs.parquet")]
    assert pq.read_table(tmp_path / "runs.parquet").to_pylist() == rows


def test_a_sweep_point_gives_the_good_laps_of_run_with_its_set(tmp_path):
    # issue 24: a sweep over lane_width kept the default 'advance' (derived from lane_width) for every
    # robot, so its good laps were not those of the runs it claimed to be
    import thymio_fsm
    from sim.world.robot import load_robot
    from sim.engine.run import simulate
    from sim.studies.stress import GIVE_UP_AFTER, LAP_TIME_BUDGET
    from sim.world.track import load_track
    sweep = Sweep(MACHINE, (("lane_width", (0.2, 0.25, 0.3)),), runs=2, laps=2, chunk=6)
    rows = run_sweep(sweep, str(tmp_path), "serial")
    track, robot = load_track("square"), load_robot("thymio2")
    for r in rows:
        ctrl = thymio_fsm.load(MACHINE, overrides={"lane_width": r["lane_width"]})
        run = simulate(ctrl, track, robot, seed=r["seed"], laps=sweep.laps, give_up_after=GIVE_UP_AFTER,
                       max_time=sweep.laps * LAP_TIME_BUDGET + GIVE_UP_AFTER)
        good = [lap.good for lap in run.laps]
        assert (r["laps"], r["good_laps"]) == (len(good), sum(good)), r
        # the laps' times too: a robot driving the default 'advance' finishes them at other times
        assert r["sim_time_s"] == pytest.approx(run.summary["sim_time_s"], abs=1e-3), r


@pytest.mark.parametrize("content, why", [
    ("[]", "not a {version, key, rows} object"),
    ("{}", "not a {version, key, rows} object"),
    ('{"version": 1, "key": "K", "rows": [{"point": 0}]', "unreadable"),
    ('{"version": 0, "key": "K", "rows": []}', "version 0"),
    ('{"version": 1, "key": "other", "rows": []}', "the key of another chunk"),
    ("GOOD7", "impossible counts: 7 good laps"),
    ("SEED9", "a row of another run"),
    ("NAN", "a simulated time"),
])
def test_a_resumed_sweep_recomputes_a_bad_chunk_with_a_warning(tmp_path, content, why):
    import json
    sweep = Sweep(MACHINE, (("exit_speed", (0.03,)),), runs=2, laps=1, chunk=2)
    fresh = run_sweep(sweep, str(tmp_path / "fresh"), "serial")
    (chunk,) = sweep.chunks()
    path = tmp_path / "fresh" / "chunks" / f"{chunk['key']}.json"
    good = json.loads(path.read_text())
    if content.startswith(("GOOD", "SEED", "NAN")):
        bad = json.loads(path.read_text())
        bad["rows"][0].update({"GOOD7": {"good_laps": 7}, "SEED9": {"seed": 9}, "NAN": {"sim_time_s": None}}[content])
        content = json.dumps(bad)
    path.write_text(content.replace('"K"', json.dumps(chunk["key"])))
    warnings = []
    again = run_sweep(sweep, str(tmp_path / "fresh"), "serial", warn=warnings.append)
    assert again == fresh
    assert len(warnings) == 1 and why in warnings[0] and str(path) in warnings[0], warnings
    assert json.loads(path.read_text()) == good  # rewritten as the sweep writes it
