"""``thymio-fsm thymio MACHINE --untethered``: put the compiled program on a Thymio, and record its trace.

The program (robot.py) runs on the robot by itself: nothing of the machine is computed here, and
the robot goes on when the computer goes away. While connected, each tick's ``trace`` event is
written to the trace CSV in the columns a simulated run writes (no true pose: the robot does not
know it), so ``thymio-fsm replay`` and the viewer take it.

A robot is reached through the Thymio Device Manager (``tdm``: tdmclient, as Thymio Suite runs it),
or by an Aseba target, as Aseba's own tools name it, loaded with ``asebamassloader`` (Debian's aseba):
- ``ser:device=/dev/ttyACM0``: the robot's USB serial port (or its radio dongle's);
- ``tcp:HOST;PORT``: Aseba Playground's robot, or an asebaswitch.
``auto`` (the default) is ``tdm`` where tdmclient is installed, else the USB port.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time

from ..errors import UsageError
from .link import Link, LinkError

LOAD_TIMEOUT = 30.0  # s: a serial robot takes longer to load than Playground


def parse_target(target: str) -> tuple[str, str, int | str]:
    """("tcp", host, port) or ("ser", device, baud) of an Aseba target string, or a UsageError."""
    if target.startswith("tcp:"):
        host, _, port = target[4:].partition(";")
        if not port.isdigit() or not host:
            raise UsageError(f"--port {target!r}: a TCP target is tcp:HOST;PORT, for example tcp:127.0.0.1;33333")
        return "tcp", host, int(port)
    if target.startswith("ser:"):
        fields = dict(part.partition("=")[::2] for part in target[4:].split(";") if part)
        if "device" not in fields:
            raise UsageError(f"--port {target!r}: a serial target is ser:device=/dev/ttyACM0")
        return "ser", fields["device"], int(fields.get("baud", "115200"))
    raise UsageError(f"--port {target!r}: give tcp:HOST;PORT (Playground, asebaswitch) or ser:device=PATH "
                     "(the robot's USB port)")


def load(source: str, target: str) -> str:
    """Compile and load a program with asebamassloader; what it said."""
    if shutil.which("asebamassloader") is None:
        raise UsageError("--untethered loads the program with asebamassloader: apt-get install aseba; or open the "
                         ".aesl from `thymio-fsm aseba` in Aseba Studio or Thymio Suite")
    with tempfile.TemporaryDirectory(prefix="thymio_fsm_load_") as tmp:
        path = os.path.join(tmp, "program.aesl")
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(source)
        env = dict(os.environ, LC_ALL=os.environ.get("LC_ALL", "C.UTF-8"))
        try:
            out = subprocess.run(["asebamassloader", "--once", path, target], capture_output=True, env=env,
                                 timeout=LOAD_TIMEOUT, start_new_session=True)
        except subprocess.TimeoutExpired as exc:
            said = ((exc.stdout or b"") + (exc.stderr or b"")).decode("utf-8", "replace").strip()
            raise UsageError(f"asebamassloader did not load the program onto {target} within {LOAD_TIMEOUT:g} s"
                             + (f": {said[-400:]}" if said else " (is the robot on, and the port right?)")) from None
    text = (out.stdout + out.stderr).decode("utf-8", "replace")
    if "bytecodes loaded" not in text:
        raise UsageError(f"asebamassloader could not load the program onto {target}: {text.strip()[-400:]}")
    return text.strip()


class _Serial:
    """pyserial's port with the socket methods Link uses."""

    def __init__(self, device: str, baud: int):
        try:
            import serial
        except ImportError:
            raise UsageError("recording over a serial port needs pyserial: pip install -e '.[aseba]'") from None
        try:
            self.port = serial.Serial(device, baud, timeout=1.0)
        except (OSError, serial.SerialException) as exc:
            raise UsageError(f"cannot open {device}: {exc}") from None

    def settimeout(self, t: float) -> None:
        self.port.timeout = t

    def recv(self, n: int) -> bytes:
        data = self.port.read(max(1, self.port.in_waiting or 1))
        if not data:
            import socket
            raise socket.timeout()
        return data

    def sendall(self, data: bytes) -> None:
        self.port.write(data)

    def close(self) -> None:
        self.port.close()


def connect(target: str, timeout: float = 5.0) -> Link:
    kind, where, port = parse_target(target)
    if kind == "tcp":
        return Link(where, port, timeout)
    link = Link.__new__(Link)
    link.sock, link.timeout, link._buf = _Serial(where, port), timeout, b""
    return link


def record(link: Link, program, rows: list, *, max_time: float | None = None) -> None:
    """Append each tick's trace row (the columns of thymio_fsm.traces.write_trace) to ``rows`` until
    ``max_time`` seconds of the robot's clock or Ctrl-C; a link that fails ends it too."""
    add = appender(program, rows, max_time)
    while add(link.wait_event(0)):
        pass


def resolve_port(port: str) -> str:
    """``auto``: the Thymio Device Manager where tdmclient is installed, else the robot's USB port."""
    if port != "auto":
        return port
    from importlib.util import find_spec
    return "tdm" if find_spec("tdmclient") is not None else "ser:device=/dev/ttyACM0"


def run_untethered(spec, target, port: str, trace: str | None, say, max_time: float | None = None) -> int:
    """Compile, load, and (with ``trace``) record until Ctrl-C or ``max_time``; the number of ticks recorded."""
    from dataclasses import replace

    from ..cliargs import write_via_temp
    from ..traces import write_trace
    from .robot import compile_for_robot
    port = resolve_port(port)
    if port != "tdm":
        parse_target(port)  # a wrong target is an error before anything is compiled or loaded
    # recorded, the machine starts when the recording does (the go event), so that the trace has its first
    # tick and replay starts where the robot did; else at once, as any Thymio program
    program = compile_for_robot(spec, replace(target, start="go" if trace else "load"))
    rows: list | None = [] if trace else None
    recording = False  # the trace file is written only once a recording began: a failed load keeps an old one
    try:
        if port == "tdm":
            recording = rows is not None
            _on_tdm(program, rows, max_time, say)
        else:
            load(program.source, port)
            say(f"{spec.name} is on the robot ({program.words} words of variables); it runs by itself, and "
                "its centre button stops it")
            if rows is not None:
                time.sleep(0.5)  # the loader's connection is closing: a client too soon is dropped with it
                with connect(port) as link:
                    recording = True
                    link.send_event(1, [0, 0, 0])  # go, from the pose (0, 0, 0)
                    say(f"recording its trace to {trace}; Ctrl-C ends the recording, not the robot's program")
                    record(link, program, rows, max_time=max_time)
    except KeyboardInterrupt:
        pass
    except LinkError as exc:
        say(f"the recording ended: {exc}")
    finally:  # what was recorded is kept, whatever ended it
        if recording:
            write_via_temp(trace, lambda tmp: write_trace(tmp, program.sensors, rows, program.inputs))
            say(f"trace: {trace} ({len(rows)} ticks)")
    return len(rows or [])


def _on_tdm(program, rows, max_time, say) -> None:  # pragma: no cover - needs a Thymio Device Manager
    """Through the Thymio Device Manager that Thymio Suite runs (tdmclient, the [thymio] extra)."""
    try:
        from tdmclient import ClientAsync
    except ImportError:
        raise UsageError("--port tdm needs tdmclient: pip install -e '.[thymio]'") from None
    with ClientAsync() as client:
        async def go():
            with await client.lock() as node:
                say("loading the program through the Thymio Device Manager")
                await through_tdm(client, node, program, rows, max_time=max_time)
        client.run_async_program(go)


# ---------------------------------------------------------------- through the Thymio Device Manager


def trace_row(program, args) -> tuple:
    """One ``trace`` event's parts: (the robot's 16-bit clock, odometry, readings, state, fired, v, w,
    the machine's other inputs); the caller unwraps the clock (``Clock``)."""
    from . import fixed as X
    n = len(program.sensors)
    odom = (args[3 + n] * X.MM, args[4 + n] * X.MM, args[5 + n] * X.BINARY_ANGLE)
    fired = program.labels[args[2]] if args[2] >= 0 else None
    return (int(args[0]) & 0xFFFF, odom, tuple(int(a) for a in args[3:3 + n]), program.states[args[1]], fired,
            args[6 + n] * X.UNIT_SPEED, args[7 + n] * X.UNIT_ANGULAR,
            tuple(int(a) for a in args[8 + n:8 + n + len(program.inputs)]))


class Clock:
    """The robot's 10 ms clock, unwrapped from its 16-bit counter."""

    def __init__(self):
        self.last, self.ticks = None, 0

    def __call__(self, now: int) -> float:
        from . import fixed as X
        if self.last is not None:
            self.ticks += (now - self.last) & 0xFFFF
        self.last = now
        return self.ticks * X.CENTISECOND


def appender(program, rows: list, max_time: float | None):
    """``add(trace event)``: its row appended to ``rows`` (the columns of traces.write_trace, no true
    pose); False, and nothing appended, once the robot's clock passes ``max_time``."""
    clock = Clock()

    def add(args) -> bool:
        now, odom, readings, state, fired, v, w, inputs = trace_row(program, args)
        t = clock(now)
        if max_time is not None and t > max_time:
            return False
        rows.append((t, None, odom, readings, state, fired, v, w, *((inputs,) if program.inputs else ())))
        return True
    return add


def events_of(program) -> list[tuple[str, int]]:
    """The robot program's events, in its .aesl's order (robot.py)."""
    return [("trace", len(program.sensors) + 8 + len(program.inputs)), ("go", 3), ("stop", 0)]


async def through_tdm(client, node, program, rows: list | None, *, max_time: float | None = None,
                      poll: float = 0.05) -> None:
    """Load and run ``program`` on a tdmclient node (a locked ClientAsyncNode, or anything with its
    interface); with ``rows``, start it with ``go`` and append its trace rows until ``max_time``
    seconds of the robot's clock, or Ctrl-C."""
    await node.register_events(events_of(program))
    error = await node.compile(program.code)
    if error is not None:
        raise UsageError(f"the Thymio Device Manager did not take the program: {error}")
    await node.run()
    if rows is None:
        return
    arrived: list = []

    def on_events(node, events):
        if "trace" in events:
            arrived.append(events["trace"])
    node.add_events_received_listener(on_events)
    await node.watch(events=True)
    await node.send_events({"go": [0, 0, 0]})
    add = appender(program, rows, max_time)
    while True:
        await client.sleep(poll)
        while arrived:
            if not add(arrived.pop(0)):
                return


__all__ = ["parse_target", "resolve_port", "load", "connect", "record", "trace_row", "Clock", "appender", "through_tdm",
           "run_untethered"]
