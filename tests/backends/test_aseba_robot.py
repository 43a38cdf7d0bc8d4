"""The program that runs on the Thymio by itself (thymio_fsm/aseba/robot.py), ``thymio-fsm aseba``,
``thymio --untethered`` and ``run --sim playground``.

Without a VM: every shipped machine compiles and fits the robot, the motor targets stay within
the error the compiler reports (the VM's arithmetic, simulated exactly), and the command line says
what is wrong. On the VM (Aseba Playground, skipped with the reason where it is missing): the
program's own trace, replayed through the reference backend, takes the same state and transition
on every tick, with commands within the reported bound; and the robot, run by its program alone,
follows the oval. The behaviour table of docs/aseba.md is ``-m fidelity``, the VM's own trace
``-m conformance``; both run in CI.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, strategies as st

import thymio_fsm
from thymio_fsm.aseba import fixed as X
from thymio_fsm.aseba.compile import USER_WORDS
from thymio_fsm.aseba.robot import RobotTarget, compile_for_robot, motors
from thymio_fsm.aseba.untethered import parse_target
from thymio_fsm.errors import UsageError
from thymio_fsm.replay import replay
from thymio_fsm.traces import read_trace

from tests.support.budget import budget

ROOT = Path(__file__).resolve().parents[2]
MACHINES = ROOT / "machines"
SHIPPED = sorted(p.stem for p in MACHINES.glob("*.yaml"))
ENKI_COLOURS = ["--set", "blue=800", "--set", "red=650", "--set", "floor=938"]


def playground_missing() -> str | None:
    from sim.engine.playground import missing
    return missing()


needs_playground = pytest.mark.skipif(playground_missing() is not None,
                                      reason=f"Aseba Playground: {playground_missing()}")


# strict: this fails once they compile
NOT_YET = {"explorer": "its avoidance multiplies readings by its speed variable, and a product of two run-time "
                       "quantities has no Aseba form yet"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=NOT_YET[n],
                                                                          raises=thymio_fsm.DefinitionError))
                                  if n in NOT_YET else n for n in SHIPPED])
def test_every_shipped_machine_compiles_for_the_robot_and_fits_it(name):
    spec = thymio_fsm.load_spec(MACHINES / f"{name}.yaml")
    program = compile_for_robot(spec)
    assert program.words <= USER_WORDS
    tick = "onevent prox" if spec.rate in (None, 10.0) else "onevent timer0"  # firmware_line: 50 Hz on timer 0
    for handler in (tick, "onevent motor", "onevent go", "onevent stop", "onevent button.center"):
        assert handler in program.code
    assert any(n.startswith("odometry: travel in 1/") for n in program.notes)
    assert any(n.startswith("motor targets: ") for n in program.notes)
    assert program.states == tuple(thymio_fsm.load_spec(MACHINES / f"{name}.yaml").states)


def test_a_timer_rate_ticks_on_timer0_and_a_bad_target_is_refused():
    spec = thymio_fsm.load_spec(MACHINES / "line_follower.yaml")
    code = compile_for_robot(spec, RobotTarget(rate=20.0)).code
    assert "timer.period[0] = 50" in code and "onevent timer0" in code and "onevent prox" not in code
    for bad, why in ((RobotTarget(rate=500.0), "1 to 100 Hz"), (RobotTarget(ground="raw"), "delta"),
                     (RobotTarget(speed_per_unit=0.0), "speed_per_unit")):
        with pytest.raises(UsageError, match=why):
            compile_for_robot(spec, bad)


def _trunc_div(a: int, b: int) -> int:
    """The VM's division: truncated toward 0."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


@budget(ci=300, dev=3000, soak=30000)
@given(st.integers(-1660, 1660), st.integers(-3500, 3500), st.floats(0.0002, 0.0005), st.floats(0.05, 0.15))
def test_the_motor_targets_on_the_vm_are_within_the_reported_error(v, w, scale, base):
    """The targets the VM computes (math.muldiv, truncating; then each wheel clipped) are within
    the bound the compiler reports of the exact wheel speeds (sim/physics's wheel_speeds)."""
    from sim.physics.kinematics import wheel_speeds
    target = RobotTarget(speed_per_unit=scale, wheel_base=base, max_wheel_speed=500 * scale)
    _, code, notes = motors(target, 1660, 3500)  # v in 0.1 mm/s, w in mrad/s (fixed.py)
    numbers = [int(line.split("= ")[1]) for line in code if line.strip().startswith(("ob[", "oc["))]
    pv, pw, half_dv, half_dw = numbers
    k = int(next(line for line in code if "if oa[i] > " in line and "mt" not in line
                 and "> 0" not in line).split("> ")[1].split()[0])
    a, b = _trunc_div(v * pv, half_dv), _trunc_div(w * pw, half_dw)  # half units

    def rounded(h):  # the VM's (h + 1) / 2 or (h - 1) / 2, truncating
        return _trunc_div(h + 1, 2) if h > 0 else _trunc_div(h - 1, 2)
    left, right = (max(-k, min(k, rounded(a - b))), max(-k, min(k, rounded(a + b))))
    exact = wheel_speeds(v * X.UNIT_SPEED, w * X.UNIT_ANGULAR, base, k * scale)
    err = float(notes[0].split("within ")[1].split(" motor")[0])
    assert abs(left - exact[0] / scale) <= err + 1e-9
    assert abs(right - exact[1] / scale) <= err + 1e-9


@pytest.mark.parametrize("target, why", [("tcp:localhost", "tcp:HOST;PORT"), ("ser:baud=9600", "device="),
                                         ("/dev/ttyACM0", "give tcp:HOST;PORT")])
def test_an_aseba_target_that_is_not_one_is_an_error_saying_the_right_form(target, why):
    with pytest.raises(UsageError, match=why):
        parse_target(target)
    assert parse_target("tcp:127.0.0.1;33333") == ("tcp", "127.0.0.1", 33333)
    assert parse_target("ser:device=/dev/ttyACM0") == ("ser", "/dev/ttyACM0", 115200)


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "thymio_fsm.cli", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=timeout)


def test_thymio_fsm_aseba_writes_the_program_and_says_what_the_compiler_proved(tmp_path):
    out = tmp_path / "square_track.aesl"
    r = _cli("aseba", "machines/square_track.yaml", "--out", str(out), "--no-vm-check")  # the VM's check: below
    assert r.returncode == 0, r.stderr
    assert out.read_text().startswith("<!DOCTYPE aseba-source-code>")
    assert "advance->turn: dist(lane_end) >= 0.197 m -> 197.0 mm" in r.stdout
    assert "of the Thymio's 620 words of variables" in r.stderr
    bad = _cli("aseba", "machines/square_track.yaml", "--out", str(tmp_path / "no" / "x.aesl"))
    assert bad.returncode == 2 and "does not exist" in bad.stderr


@needs_playground
def test_thymio_fsm_aseba_checks_the_bytecode_on_the_vm_and_refuses_a_program_that_would_not_load(tmp_path):
    """square_lit's robot program is more than the VM takes: an error with the numbers, and no file
    that Thymio Suite would refuse; square_track's size is said, as the VM's own compiler counts it."""
    out = tmp_path / "square_lit.aesl"
    r = _cli("aseba", "machines/square_lit.yaml", "--out", str(out))
    assert r.returncode == 2 and not out.exists()  # a DefinitionError, as any machine that cannot compile
    assert "square_lit.yaml:1:1: the program does not fit the Thymio: its bytecode is more than the 1522 words" \
        in r.stderr
    ok = _cli("aseba", "machines/square_track.yaml", "--out", str(tmp_path / "square_track.aesl"))
    assert ok.returncode == 0 and "1381 of the VM's 1522 words of bytecode" in ok.stderr
    unchecked = _cli("aseba", "machines/square_lit.yaml", "--out", str(out), "--no-vm-check")
    assert unchecked.returncode == 0 and out.exists() and "checked when it loads" in unchecked.stderr


def test_untethered_options_without_untethered_are_refused():
    r = _cli("thymio", "machines/square_track.yaml", "--trace", "x.csv")
    assert r.returncode != 0 and "--trace is for --untethered" in r.stderr


def decisions_and_commands(machine: str, trace: str, sets: dict, program) -> tuple[int, int, list]:
    """Replay a trace through the reference: (ticks, ticks whose state or transition differ and are not
    explained, the command differences beyond the compiler's reported bound).

    A difference is explained when it is a transition whose guard reads a clock, fired on one side a
    tick before the other: the VM counts time in whole 10 ms units, while the reference subtracts the
    trace's float times, so 26.7 - 20.7 is 5.999999999999998 there and 6 s exactly on the VM."""
    ctrl = thymio_fsm.load(machine, sets)
    ticks = read_trace(trace)
    diffs = replay(ctrl, ticks, tolerance=1e-9)
    decided = [d for d in diffs if d.state != d.recorded.state or d.fired != d.recorded.fired]
    from thymio_fsm.lang import tree as T
    clocked = {tr.label for tr in ctrl.spec.all_transitions()
               if tr.debounce is not None or any(isinstance(n, T.Var) and n.name in ("t", "time_in_state")
                                                 or isinstance(n, T.Field) and n.field == "t"
                                                 for n in T.walk(tr.guard))}
    at = {d.tick: d for d in decided}
    unexplained = []
    for d in decided:
        pair = at.get(d.tick + 1) or at.get(d.tick - 1)
        one_tick_apart = pair is not None and {d.fired, d.recorded.fired, pair.fired, pair.recorded.fired} - {None} \
            <= clocked and len({d.fired, d.recorded.fired, pair.fired, pair.recorded.fired} - {None}) == 1
        if not one_tick_apart:
            unexplained.append(d)
    beyond = []
    for d in diffs:
        if d in decided:
            continue
        ev, ew = program.drive_error[d.state]
        if abs(d.v - d.recorded.v) > ev + 1e-9 or abs(d.w - d.recorded.w) > ew + 1e-9:
            beyond.append(d)
    assert len(decided) <= 0.01 * len(ticks), f"{len(decided)} of {len(ticks)} ticks decided otherwise"
    return len(ticks), len(unexplained), beyond


@needs_playground
@pytest.mark.conformance  # CI runs it: the VM's own trace against the reference
def test_untethered_over_tcp_records_a_trace_that_the_reference_replays_tick_for_tick(tmp_path):
    from thymio_fsm.aseba.vm import Playground
    trace = tmp_path / "robot.csv"
    with Playground() as pg:
        r = _cli("thymio", "machines/line_follower.yaml", "--untethered", "--port", f"tcp:127.0.0.1;{pg.port}",
                 "--trace", str(trace), "--max-time", "15")
    assert r.returncode == 0, r.stderr
    assert "it runs by itself" in r.stderr
    program = compile_for_robot(thymio_fsm.load_spec(MACHINES / "line_follower.yaml"))
    n, decided, beyond = decisions_and_commands(str(MACHINES / "line_follower.yaml"), str(trace), {}, program)
    assert n >= 140, f"only {n} ticks recorded in 15 s of the robot's clock"
    assert decided == 0 and not beyond


@needs_playground
@pytest.mark.fidelity  # CI runs it: a lap on the VM
def test_run_sim_playground_follows_the_oval_on_the_vm_alone_and_replays_tick_for_tick(tmp_path):
    trace = tmp_path / "oval.csv"
    r = _cli("run", "machines/line_follower.yaml", "--track", "oval", "--robot", "thymio2_enki", "--sim",
             "playground", "--laps", "1", "--json", "--trace", str(trace), timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["simulator"] == "Aseba Playground" and summary["repeatable"] is False
    assert summary["laps"] == 1, summary  # round the oval (its quality: tests/sim/test_playground_behaviour.py)
    program = compile_for_robot(thymio_fsm.load_spec(MACHINES / "line_follower.yaml"))
    n, decided, beyond = decisions_and_commands(str(MACHINES / "line_follower.yaml"), str(trace), {}, program)
    assert decided == 0 and not beyond, (n, decided, beyond[:3])
    odom = [(row.pose, row.t) for row in read_trace(str(trace))]
    assert math.isfinite(odom[-1][0][0]) and odom[-1][1] > 10


def test_without_the_packages_sim_playground_is_an_error_with_the_install_line(monkeypatch):
    import sim.engine.playground as P
    from sim.cli.common import simulator
    from types import SimpleNamespace
    monkeypatch.setattr(P, "missing", lambda: "asebaplayground is not installed: apt-get install aseba")
    with pytest.raises(UsageError, match="apt-get install aseba"):
        simulator(SimpleNamespace(sim="playground", speed_up=10.0))


def _cmdline(pid: str) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().decode("utf-8", "replace")
    except OSError:
        return ""


def _children(pid: int) -> list[str]:
    """The processes whose parent is ``pid``, from /proc (no pgrep needed)."""
    import os
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    if int(fh.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(entry)
            except (OSError, ValueError, IndexError):
                pass
    return out


@needs_playground
@pytest.mark.parametrize("how", ["SIGTERM", "SIGINT"])
def test_a_playground_run_ended_by_a_signal_leaves_no_process_and_no_folder(tmp_path, how):
    """Playground, its private dbus-daemon and its folder go with the run, on Ctrl-C and on SIGTERM."""
    import glob
    import os
    import signal
    import tempfile
    import time
    before = set(glob.glob(os.path.join(tempfile.gettempdir(), "thymio_fsm_playground_*")))
    proc = subprocess.Popen([sys.executable, "-m", "thymio_fsm.cli", "run", "machines/line_follower.yaml", "--track",
                             "oval", "--robot", "thymio2_enki", "--sim", "playground", "--laps", "3"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    children = []
    while time.monotonic() < deadline and len(children) < 2:  # until Playground and its bus run
        time.sleep(0.5)
        children = [c for c in _children(proc.pid) if any(tool in _cmdline(c)
                                                          for tool in ("asebaplayground", "dbus-daemon"))]
    assert len(children) == 2, f"Playground and its bus never started: {children}"
    time.sleep(2.0)
    proc.send_signal(getattr(signal, how))
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    time.sleep(0.5)
    for pid in children:
        assert not os.path.exists(f"/proc/{pid}"), f"Playground {pid} outlived its run"
    left = set(glob.glob(os.path.join(tempfile.gettempdir(), "thymio_fsm_playground_*"))) - before
    assert not left, f"left behind: {left}"


def test_the_link_gives_every_event_already_arrived_and_says_when_the_vm_stopped():
    """Link.events: the next event and every later one already in (the recorder fell behind);
    a VM's error message is a LinkError that names it."""
    import socket
    import struct
    from thymio_fsm.aseba.link import Link, LinkError
    ours, theirs = socket.socketpair()
    link = Link.__new__(Link)
    link.sock, link.timeout, link._buf = ours, 2.0, b""

    def message(kind, words):
        payload = struct.pack(f"<{len(words)}h", *words)
        return struct.pack("<HHH", len(payload), 1, kind) + payload
    theirs.sendall(message(0, [1, 2]) + message(0x9005, [7]) + message(0, [3, 4]) + message(0, [5, 6])[:5])
    assert link.events(0) == [(1, 2), (3, 4)]  # the third is not whole yet: it waits for the next call
    theirs.sendall(message(0, [5, 6])[5:])
    assert link.events(0) == [(5, 6)]
    theirs.sendall(message(0x9007, [1, 42]))
    with pytest.raises(LinkError, match="a division by zero"):
        link.wait_event(0)
    ours.close()
    theirs.close()


def test_a_tracks_world_for_playground_has_its_size_its_texture_and_the_start_in_cm():
    from sim.engine.playground import world_of
    from sim.world.track import load_track
    track = load_track("enki_square")
    world = world_of(track, (-0.15, -0.5, 0.3))
    rows, cols = track.raster.shape
    assert (world.width, world.height) == pytest.approx((cols * track.resolution * 100, rows * track.resolution * 100))
    assert world.floor.startswith(b"P6 ") and world.floor_name.endswith(".ppm")
    x0, y0 = track.origin
    assert (world.x, world.y, world.angle) == pytest.approx(((-0.15 - x0) * 100, (-0.5 - y0) * 100, 0.3))


class PlaygroundThroughTdm:
    """tdmclient's node and client, as through_tdm uses them, carried to the real VM in Playground:
    only the Thymio Device Manager's transport is stood in for; the program, its compilation and its
    events are the VM's."""

    def __init__(self, pg):
        self.pg, self.link, self.listeners, self.events = pg, None, [], []

    async def register_events(self, events):
        self.events = list(events)

    async def compile(self, code):
        from thymio_fsm.aseba.compile import aesl
        from thymio_fsm.aseba.vm import VMError
        try:
            self.pg.load(aesl(code, self.events))
        except VMError as exc:
            return str(exc)
        return None

    async def run(self):
        self.link = self.pg.link()

    def add_events_received_listener(self, fn):
        self.listeners.append(fn)

    async def watch(self, events=False):
        assert events

    async def send_events(self, named):
        for name, args in named.items():
            self.link.send_event([e[0] for e in self.events].index(name), args)

    async def sleep(self, dt):  # the client's: what arrived meanwhile goes to the listeners
        for args in self.link.events(0):
            for fn in self.listeners:
                fn(self, {"trace": list(args)})


@needs_playground
@pytest.mark.conformance  # CI runs it
def test_through_the_thymio_device_managers_interface_the_program_runs_and_its_trace_replays():
    import asyncio
    from thymio_fsm.aseba.untethered import through_tdm
    from thymio_fsm.aseba.vm import Playground
    spec = thymio_fsm.load_spec(MACHINES / "line_follower.yaml")
    program = compile_for_robot(spec, RobotTarget(start="go"))
    rows = []
    with Playground() as pg:
        node = PlaygroundThroughTdm(pg)
        asyncio.run(through_tdm(node, node, program, rows, max_time=10.0))
        node.link.close()
    assert len(rows) >= 90 and rows[0][0] == 0.0  # from the first tick on: the go event started it
    ctrl = thymio_fsm.load(MACHINES / "line_follower.yaml")
    from thymio_fsm.traces import RecordedTick
    ticks = [RecordedTick(t, odom, dict(zip(spec.sensors, readings)), state, fired, v, w)
             for t, _, odom, readings, state, fired, v, w in rows]
    assert replay(ctrl, ticks) == []


def test_a_program_the_thymio_device_manager_refuses_is_an_error_saying_what_it_said():
    import asyncio
    from thymio_fsm.aseba.untethered import through_tdm

    class Refusing:
        async def register_events(self, events):
            pass

        async def compile(self, code):
            return "Script too big for target bytecode size"
    program = compile_for_robot(thymio_fsm.load_spec(MACHINES / "line_follower.yaml"))
    with pytest.raises(UsageError, match="did not take the program: Script too big"):
        asyncio.run(through_tdm(None, Refusing(), program, None))


def test_a_turn_slower_than_one_motor_unit_still_turns_the_wheels():
    """The targets are rounded, not truncated: 4 mrad/s is 0.57 units a wheel, so 1, not 0 (a dead
    zone under one unit left the alignment less square in Playground, docs/aseba.md)."""
    _, code, _ = motors(RobotTarget(), 166, 3500)
    numbers = [int(line.split("= ")[1]) for line in code if line.strip().startswith(("ob[", "oc["))]
    pv, pw, half_dv, half_dw = numbers
    b = _trunc_div(4 * pw, half_dw)
    assert b == 1  # half units: 1.13 truncated
    assert _trunc_div(0 - b - 1, 2) == -1 and _trunc_div(0 + b + 1, 2) == 1  # left -1, right +1


def test_a_failed_load_leaves_an_earlier_trace_as_it_was(tmp_path, monkeypatch):
    """--untethered --trace writes the file only once a recording began: a robot that cannot be
    loaded must not replace last session's trace with an empty one."""
    import thymio_fsm.aseba.untethered as U
    trace = tmp_path / "robot.csv"
    trace.write_text("t,odom_x\n0.0,0.0\n")

    def refuse(source, port):
        raise UsageError("asebamassloader could not load the program")
    monkeypatch.setattr(U, "load", refuse)
    with pytest.raises(UsageError, match="could not load"):
        U.run_untethered(thymio_fsm.load_spec(MACHINES / "line_follower.yaml"), RobotTarget(), "tcp:127.0.0.1;1",
                         str(trace), lambda m: None)
    assert trace.read_text() == "t,odom_x\n0.0,0.0\n"
