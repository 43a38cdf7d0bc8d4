"""Issue 15: no input gives a traceback, no output is lost, and the robot is safe when data goes stale.

Each test is one of the issue's findings; each failed before its fix.
"""
from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import time

import pytest

import thymio_fsm
from sim.studies.stress import wilson
from tests.support import MACHINES, ROOT
from thymio_fsm import Command, ThymioFSMError
from thymio_fsm.cli import main

SQUARE = str(MACHINES / "square_track.yaml")
CLI = [sys.executable, "-m", "thymio_fsm.cli"]


def cli(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    assert "Traceback" not in out.err and "internal error" not in out.err, out.err
    return code, out.out, out.err


# ---------------------------------------------------------------- stress statistics
def test_wilson_bounds_are_exact_at_the_ends_for_every_n_up_to_2000():
    for n in range(1, 2001):
        for k in {0, 1, n - 1, n}:
            lo, hi = wilson(k, n)
            p = k / n
            assert 0.0 <= lo <= p <= hi <= 1.0, (k, n, lo, hi)
            assert p - lo >= 0 and hi - p >= 0, "the plot's error bars must not be negative"
    assert wilson(7, 7)[1] == 1.0 and wilson(0, 7)[0] == 0.0


def test_a_small_stress_run_plots_and_exits_by_its_claims(tmp_path, capsys):
    from sim.studies import stress_report
    from sim.studies.stress import run_all
    from sim.studies.stress_cases import ALL
    cases = [c for c in ALL if c.key in ("baseline", "exit_0.1")]
    results = run_all(2, 1, 1, cases, progress=False)
    full = {p: {c.key: results[p].get(c.key, results[p]["baseline"]) for c in ALL} for p in results}
    stress_report.write_png(full, str(tmp_path / "s.png"))  # crashed on yerr < 0 before
    assert (tmp_path / "s.png").stat().st_size > 0


@pytest.mark.parametrize("content, fragment", [
    (None, "no stress.json here"),
    ("", "not the JSON a stress run writes"),
    ("{bad", "not the JSON a stress run writes"),
    ("[]", "expected an object"),
    ('{"runs": 1}', "key 'laps' is missing"),
])
def test_replot_with_a_missing_or_bad_stress_json_is_a_clean_error(tmp_path, capsys, content, fragment):
    if content is not None:
        (tmp_path / "stress.json").write_text(content)
    code, out, err = cli(["stress", "--replot", "--out", str(tmp_path)], capsys)
    assert code == 2 and fragment in err


# ---------------------------------------------------------------- run options, checked first
@pytest.mark.parametrize("args, fragment", [
    (["--max-time", "inf"], "finite"),
    (["--noise", "inf"], "finite"),
    (["--control-rate", "inf"], "finite"),
    (["--control-rate", "1e-9"], "in [0.5, 1000]"),
    (["--seed", "-1"], "a seed in [0"),
    (["--seed", "1.5"], "whole number"),
    (["--laps", "0"], "positive"),
    (["--plot", "out.txt"], "must end in .png, .svg, .pdf"),
    (["--trace", "/no/such/folder/run.csv"], "does not exist"),
    (["--control-rate", "1000", "--max-time", "9000000"], "GiB"),
])
def test_bad_run_options_are_refused_before_any_work(args, fragment, capsys):
    start = time.perf_counter()
    code, out, err = cli(["run", SQUARE, *args], capsys)
    assert code == 2 and fragment in err, err
    assert time.perf_counter() - start < 5, "refused before simulating"


def test_a_stress_run_too_big_for_memory_is_refused_with_the_numbers(tmp_path, capsys):
    code, out, err = cli(["stress", "--runs", "5000", "--out", str(tmp_path)], capsys)
    assert code == 2 and "robots in one batch" in err and "use at most" in err
    assert not os.listdir(tmp_path), "refused before writing anything"


def test_a_failing_plot_loses_neither_the_trace_nor_leaves_a_half_file(tmp_path, capsys, monkeypatch):
    import sim.view.plot

    def broken(run, path, **how):  # the CLI also says what to draw (machine, overrides, by_state)
        with open(path, "w") as fh:
            fh.write("half")
        raise OSError(28, "No space left on device", path)
    monkeypatch.setattr(sim.view.plot, "plot_run", broken)
    trace, plot = tmp_path / "run.csv", tmp_path / "run.png"
    code, out, err = cli(["run", SQUARE, "--laps", "1", "--trace", str(trace), "--plot", str(plot)], capsys)
    assert code == 2 and "No space left on device" in err
    assert trace.exists() and trace.read_text().startswith("t,"), "the finished trace is kept"
    assert not plot.exists() and not [p for p in os.listdir(tmp_path) if p.startswith(".tmp-")]


# ---------------------------------------------------------------- replay reads robustly
def good_trace(tmp_path):
    path = tmp_path / "run.csv"
    assert main(["run", SQUARE, "--laps", "1", "--max-time", "20", "--trace", str(path)]) == 0
    return path


@pytest.mark.parametrize("edit, fragment", [
    (lambda text: b"\x00\xff\xfe binary" + text.encode()[:100], "not UTF-8"),
    (lambda text: text.split("\n")[0] + "\n", "no rows"),
    (lambda text: text.replace("ground_left", "ground_lft"), "no ground_left column"),
    (lambda text: text.replace("\n0.1,", "\n0.1" + "9" * 140_000 + ",", 1), "not a readable CSV here"),
    (lambda text: "\n".join([text.split("\n")[0], *text.split("\n")[1:3][::-1]]) + "\n", "time goes backwards"),
])
def test_bad_traces_are_errors_with_their_place(tmp_path, capsys, edit, fragment):
    path = good_trace(tmp_path)
    capsys.readouterr()
    text = path.read_text()
    bad = edit(text)
    (tmp_path / "bad.csv").write_bytes(bad if isinstance(bad, bytes) else bad.encode())
    code, out, err = cli(["replay", SQUARE, str(tmp_path / "bad.csv")], capsys)
    assert code == 2 and fragment in err, err
    assert str(tmp_path / "bad.csv") + ":" in err


def test_an_out_of_range_reading_names_its_row_and_column(tmp_path, capsys):
    path = good_trace(tmp_path)
    capsys.readouterr()
    lines = path.read_text().split("\n")
    head = lines[0].split(",")
    row = lines[3].split(",")
    row[head.index("ground_left")] = "5000"
    lines[3] = ",".join(row)
    (tmp_path / "bad.csv").write_text("\n".join(lines))
    code, out, err = cli(["replay", SQUARE, str(tmp_path / "bad.csv")], capsys)
    assert code == 2 and f"bad.csv:4:{head.index('ground_left') + 1}: column ground_left: a reading is 0..1023" in err


def test_replay_stops_at_the_first_divergence_unless_asked(tmp_path, capsys):
    path = good_trace(tmp_path)
    edited = tmp_path / "edited.yaml"
    edited.write_text(f"extends: {SQUARE}\nparams:\n  cruise_speed: 0.09 m/s\n")
    capsys.readouterr()
    code, out, err = cli(["replay", str(edited), str(path)], capsys)
    assert code == 1 and out.count("recorded:") == 1 and "--all to see them" in out
    code, out, err = cli(["replay", str(edited), str(path), "--all", "--limit", "3"], capsys)
    assert code == 1 and out.count("recorded:") == 3


# ---------------------------------------------------------------- small CLI faults
def test_a_broken_pipe_ends_quietly():
    proc = subprocess.run(f"{sys.executable} -m thymio_fsm.cli show {SQUARE} | head -1", shell=True,
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.stdout.startswith("machine square_track") and proc.stderr == ""


def test_the_thymio_command_checks_its_arguments_before_needing_tdmclient(capsys):
    code, out, err = cli(["thymio", SQUARE, "--period", "0"], capsys)
    assert code == 2 and "--period" in err and "tdmclient" not in err
    code, out, err = cli(["thymio", str(MACHINES / "nope.yaml")], capsys)
    assert code == 2 and "nope.yaml" in err and "tdmclient" not in err


@pytest.mark.parametrize("call", [
    lambda: thymio_fsm.loads_spec("states: {s: {terminal: true}}", overrides={1: 2}),
    lambda: thymio_fsm.loads_spec("states: {s: {terminal: true}}", overrides="sp=0.5"),
    lambda: thymio_fsm.loads_spec("states: {s: {terminal: true}}", overrides=5),
    lambda: thymio_fsm.load(SQUARE, backend="fast"),
    lambda: thymio_fsm.load(123),
    lambda: thymio_fsm.load_batch(SQUARE, 0),
    lambda: thymio_fsm.load(SQUARE).reload(None),
    lambda: thymio_fsm.load(SQUARE).reload(123),
])
def test_api_entry_points_check_their_argument_types(call):
    with pytest.raises(ThymioFSMError) as info:
        call()
    assert "got" in str(info.value), "the message shows what was given"


# ---------------------------------------------------------------- validation
def test_a_trap_beside_the_main_loop_and_a_terminal_state_with_transitions_are_warned():
    spec = thymio_fsm.loads_spec("""
initial: start
states:
  start: {transitions: [{to: a, when: left == red}, {to: c, when: left == blue}]}
  a: {transitions: [{to: b, when: left == blue}]}
  b: {transitions: [{to: a, when: left == red}]}
  c: {transitions: [{to: d, when: left == red}]}
  d: {transitions: [{to: e, when: left == blue}]}
  e: {transitions: [{to: c, when: left == floor}, {to: f, when: right == floor}]}
  f: {terminal: true, transitions: [{to: c}]}
""")
    messages = [w.message for w in spec.warnings]
    assert any("states 'a', 'b' can never be left" in m for m in messages), messages
    assert not any("'c'" in m and "never be left" in m for m in messages), "the main loop is no trap"
    assert any("'f' is marked 'terminal: true' but has transitions" in m for m in messages)


def test_a_too_deep_extends_chain_is_reported_in_the_file_given(tmp_path, capsys):
    (tmp_path / "m0.yaml").write_text("states: {s: {terminal: true}}\n")
    for i in range(1, 11):
        (tmp_path / f"m{i}.yaml").write_text(f"extends: m{i - 1}.yaml\n")
    code, out, err = cli(["validate", str(tmp_path / "m10.yaml")], capsys)
    assert code == 1 and err.startswith(str(tmp_path / "m10.yaml") + ":1:10:") and "deeper than 8" in err


# ---------------------------------------------------------------- defaults write to the working directory
def test_default_outputs_are_in_the_working_directory():
    from thymio_fsm.cli import build_parser
    args = build_parser().parse_args(["stress"])
    assert args.out == "stress"
    for script in ("bench.py", "recovery_envelope.py"):
        text = (ROOT / "benchmarks" / script).read_text()
        assert 'default=os.path.join(ROOT, "docs"' not in text and 'ap.add_argument("--out", default="' in text


# ---------------------------------------------------------------- workers end with their run
def children_of(pid):
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry))
    return out


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc to find the worker processes")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_no_stress_worker_outlives_its_run(tmp_path, sig):
    proc = subprocess.Popen([*CLI, "stress", "--runs", "3", "--laps", "3", "--jobs", "2", "--out", str(tmp_path)],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    workers = []
    deadline = time.time() + 60
    while time.time() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = [p for p in children_of(proc.pid) if alive(p)]
    assert len(workers) >= 2, "the run started its workers"
    proc.send_signal(sig)
    proc.wait(timeout=30)
    gone = time.time() + 10
    while time.time() < gone and any(alive(p) for p in workers):
        time.sleep(0.1)
    assert not any(alive(p) for p in workers), f"workers {workers} outlived a run ended by {sig!r}"
    if sig != signal.SIGKILL:
        assert "Traceback" not in proc.stderr.read()


def _sigterm_handler(_):
    return signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_terminated_worker_just_ends():
    """Workers do not inherit the run's SIGTERM handler: it raised SystemExit inside whatever the
    worker was doing, and inside numba's compiler callback that was printed as a traceback (CI,
    a cold kernel cache) while the worker went on until it was killed."""
    from sim.engine.workers import pool_map
    out = []
    pool_map(_sigterm_handler, [0, 1, 2, 3], 2, out.append)
    assert out == [True] * 4


# ---------------------------------------------------------------- safety on a robot
def test_saturation_keeps_the_curvature():
    from thymio_fsm.adapters.safety import saturate, saturate_twist
    from thymio_fsm.adapters.thymio import targets
    cmd = Command(0.15, 2.0, "s")  # right wheel 0.244 m/s: beyond the Thymio's 0.166
    left, right = targets(cmd)
    assert max(left, right) == 500
    (vl, vr), (l0, r0) = (left, right), cmd.wheel_speeds(0.094)
    assert vl / vr == pytest.approx(l0 / r0, rel=0.01), "same ratio of wheel speeds: same arc"
    v, w = saturate_twist(0.15, 2.0, 0.094, 0.166)
    assert v / w == pytest.approx(0.15 / 2.0) and max(abs(v - 0.047 * w), abs(v + 0.047 * w)) == pytest.approx(0.166)
    assert saturate(0.1, -0.05, 0.166) == (0.1, -0.05), "within the limit: untouched"


def test_thymio_link_stops_when_data_goes_stale_and_says_so():
    from tests.support.fakes import FakeClient, FakeNode, clock
    from thymio_fsm.adapters.thymio import ThymioLink
    said = []
    node = FakeNode(silent_from=4, back_at=12)
    link = ThymioLink(thymio_fsm.load(SQUARE), clock=clock(), say=said.append)
    asyncio.run(link.run(FakeClient(node=node), node, max_ticks=16))
    moving = [i for i, (l, r) in enumerate(node.flushed[:16]) if (l, r) != (0, 0)]
    stopped = [i for i, (l, r) in enumerate(node.flushed[:16]) if (l, r) == (0, 0)]
    assert moving[:3] == [0, 1, 2] and stopped, node.flushed
    assert stopped[0] <= 4 + 3 + 1, "stopped within 3 periods of the last fresh data"
    assert moving[-1] > stopped[0], "drives on once the data is fresh again"
    assert any("no fresh" in m and "motors stopped" in m for m in said) and any("fresh data again" in m for m in said)


def test_coppelia_link_stops_when_the_simulation_stalls():
    from tests.support.fakes import FakeSim
    from thymio_fsm.adapters.coppelia import CoppeliaLink
    sim, said = FakeSim(), []

    class Stalling:
        def __init__(self):
            self.steps = 0

        def step(self):
            self.steps += 1
            if self.steps < 5:
                sim.t += 0.05
    wall = [0.0]
    link = CoppeliaLink(thymio_fsm.load(SQUARE), sim, left_motor=1, right_motor=2, ground_sensors=[3, 4], say=said.append)
    link._wall = lambda: wall.__setitem__(0, wall[0] + 0.1) or wall[0]
    link.run(Stalling(), max_ticks=12)
    assert sim.velocity == {1: 0.0, 2: 0.0} and any("no fresh simulation" in m for m in said)


def test_ros2_logic_stops_on_stale_data_and_saturates():
    from thymio_fsm.adapters.ros2 import Ros2Logic
    said = []
    logic = Ros2Logic(thymio_fsm.load(SQUARE), 0.1, ground_min=0.0, ground_max=1023.0, log=said.append)
    assert logic.tick(0.0) == (0.0, 0.0), "nothing yet: stay still"
    for k in range(5):
        now = 0.1 * (k + 1)
        logic.on_range("left", 862, now), logic.on_range("right", 862, now), logic.on_odom(0.0, 0.0, 0.0, now)
        v, w = logic.tick(now)
    assert v > 0, "driving on fresh data"
    assert logic.tick(0.5 + 0.31) == (0.0, 0.0) and any("no fresh" in m for m in said)
    logic.on_range("left", 862, 0.9), logic.on_range("right", 862, 0.9), logic.on_odom(0.0, 0.0, 0.0, 0.9)
    assert logic.tick(0.9)[0] > 0 and any("fresh data again" in m for m in said)


def test_the_readme_documents_exit_codes_and_the_watchdog():
    text = (ROOT / "README.md").read_text()
    assert "## Exit codes and safety" in text and "**watchdog**" in text
    for code in ("| 0 |", "| 1 |", "| 2 |"):
        assert code in text
