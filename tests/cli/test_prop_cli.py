"""The CLI fuzzed: argv for every subcommand, from a dictionary of bad numbers, paths and strings
(the round-2 corpus of bad tracks, robot profiles and traces among the paths, sweep's --param and
--scheduler from their own lists).

Whatever the arguments, a command ends with 0, 1 or 2, prints no traceback and no internal
error, and stays within a time and memory bound. Simulations and stress runs that would start
are stopped at their first step (their arguments were accepted: that is what is fuzzed here);
what they do with good arguments is tested elsewhere.
"""
from __future__ import annotations

import os
import time

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from tests.support.budget import budget
from tests.support import MACHINES, ROOT
from thymio_fsm.cli import main

NUMBERS = ["0", "-1", "1", "2", "1.5", "1e-9", "1e9", "1e300", "inf", "-inf", "nan", "abc", "", "0x10", "1_0",
           "9" * 400, "5 m", "-0", "3"]
STRINGS = ["", "-", "--", "=", "a=b", "exit_speed=fast", "exit_speed=inf", "exit_speed=0.02", "lane_width=0.2m",
           "blue=2000", "nope=1", "x" * 3000, "ß∂", "a\x00b", "$(rm -rf /)", "../../etc/passwd"]
SUBCOMMANDS = ["validate", "show", "diagram", "replay", "run", "stress", "calibrate", "track", "thymio", "sweep"]
PARAMS = ["exit_speed=0.01:0.02:3", "exit_speed=0:inf:3", "exit_speed=0.01,0.02", "nope=1", "lane_width=1",
          "exit_speed=0:1:100000", "cruise_speed=0.05:0.1:2", "exit_speed=", "=1", "exit_speed=1:2", "a=b=c"]
SCHEDULERS = ["serial", "synchronous", "local", "tls://127.0.0.1:1", "inproc://x", "ucx://h:1", "nowhere", "tcp://"]
OPTIONS = {
    "run": ["--laps", "--max-time", "--seed", "--noise", "--control-rate", "--motor-lag", "--start", "--set",
            "--track", "--robot", "--plot", "--trace"],
    "stress": ["--runs", "--laps", "--jobs", "--track", "--out"],
    "calibrate": ["--track", "--trace", "--samples", "--seed", "--machine", "--out", "--robot", "--colours"],
    "track": ["--preview"],
    "replay": ["--set", "--recorded-with", "--limit"],
    "show": ["--set"],
    "diagram": ["--format", "--set"],
    "thymio": ["--period", "--speed-per-unit", "--wheel-base", "--stale-periods", "--set"],
    "validate": ["-q"],
    "sweep": ["--param", "--param", "--runs", "--laps", "--track", "--robot", "--out", "--scheduler", "--chunk",
              "--workers"],
}


class Reached(KeyboardInterrupt):
    """Raised where a command would start its real work: its arguments were all accepted."""


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz")
    (d / "empty.yaml").write_text("")
    (d / "binary.yaml").write_bytes(b"\xff\xfe\x00garbage")
    (d / "list.yaml").write_text("- 1\n- 2\n")
    (d / "trace.csv").write_text("t,odom_x,odom_y,odom_yaw,ground_left,ground_right,state,fired,v,w\n"
                                 "0,0,0,0,862,862,forward,,0.1,0\n")
    (d / "bad.csv").write_bytes(b"\x00\x01\x02")
    (d / "folder").mkdir()
    import shutil
    # the bad tracks, robot profiles and traces of the round-2 corpus, copied (with the images they
    # name): a drawn --out may name any of these paths, and must never write into the repository
    corpus = []
    for p in sorted((ROOT / "tests" / "bad_inputs" / "round2").iterdir()):
        shutil.copy(p, d / p.name)
        if p.suffix in (".yaml", ".csv", ".json"):
            corpus.append(str(d / p.name))
    for f in (MACHINES / "square_track.yaml", MACHINES / "line_follower.yaml", ROOT / "sim" / "tracks" / "oval.yaml"):
        shutil.copy(f, d / f.name)  # copies for the same reason: an --out drawn from the paths writes here
    return corpus + [str(d / "square_track.yaml"), str(d / "line_follower.yaml"), "square", "oval", "rectangle",
            str(d / "oval.yaml"), str(d / "empty.yaml"), str(d / "binary.yaml"),
            str(d / "list.yaml"), str(d / "trace.csv"), str(d / "bad.csv"), str(d / "folder"), str(d / "out.png"),
            str(d / "out.csv"), str(d / "out.yaml"), str(d / "out.txt"), "/nonexistent/x.yaml", "/", "/dev/null",
            "thymio2", "thymio2_point"]


def argv_for(paths):
    value = st.sampled_from(NUMBERS + STRINGS + paths)

    @st.composite
    def build(draw):
        cmd = draw(st.sampled_from(SUBCOMMANDS))
        args = [cmd]
        if cmd != "stress" and cmd != "calibrate":
            args.append(draw(st.sampled_from(paths + STRINGS[:6])))
        if cmd == "replay":
            args.append(draw(st.sampled_from(paths)))
        for opt in draw(st.lists(st.sampled_from(OPTIONS[cmd]), max_size=4)):
            args.append(opt)
            if opt == "--param":
                args.append(draw(st.sampled_from(PARAMS + STRINGS[:6])))
            elif opt == "--scheduler":
                args.append(draw(st.sampled_from(SCHEDULERS)))
            elif opt not in ("-q",):
                args.append(draw(value))
        if draw(st.booleans()):
            args.append(draw(value))  # a stray positional or a value where none is wanted
        return args
    return build()


def rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.fixture
def stop_at_work(monkeypatch):
    import sim.engine.run
    import sim.studies.stress
    import sim.studies.sweep

    def reached(*a, **k):
        raise Reached
    monkeypatch.setattr(sim.engine.run, "simulate", reached)
    monkeypatch.setattr(sim.studies.stress, "run_all", reached)
    monkeypatch.setattr(sim.studies.sweep, "run_sweep", reached)
    monkeypatch.setattr("thymio_fsm.adapters.thymio.calibrate_on_robot", reached)
    monkeypatch.setattr("builtins.input", reached)


@settings(budget(ci=250, dev=1000, soak=5000),
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow], deadline=None)
@given(data=st.data())
def test_no_argv_gives_a_traceback(data, paths, stop_at_work, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # anything a command writes by default lands here
    argv = data.draw(argv_for(paths))
    check(argv, capsys)


# found by the fuzzer, fixed at their cause, kept:
@pytest.mark.parametrize("argv", [
    ["track", str(MACHINES / "square_track.yaml")],  # a machine given as a track: no 'kind:' crashed describe()
    ["validate", "a=b", "a\x00b"],  # a NUL in a path: open() raised ValueError
    ["replay", str(MACHINES / "square_track.yaml"), "x\x00.csv"],
    ["track", "sq\x00uare"],
])
def test_found_by_the_fuzzer(argv, capsys, tmp_path, monkeypatch, stop_at_work):
    monkeypatch.chdir(tmp_path)
    assert check(argv, capsys) == 2


def check(argv, capsys) -> int:
    before, start = rss_bytes(), time.perf_counter()
    code = main(argv)
    elapsed, grown = time.perf_counter() - start, rss_bytes() - before
    err = capsys.readouterr().err
    assert "Traceback" not in err and "internal error" not in err, (argv, err)
    assert code in (0, 1, 2, 130), (argv, code, err)
    assert elapsed < 20, (argv, elapsed)
    assert grown < 1024 ** 3, (argv, grown)
    return code
