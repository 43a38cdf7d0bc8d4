"""The real Aseba VM, in Aseba Playground, as a test bench for compiled programs.

``Playground`` starts Debian's ``asebaplayground`` headless (``QT_QPA_PLATFORM=offscreen``) in a
folder of its own, with one Thymio on a free port, and ends it (its whole process group) on exit,
on an error and on Ctrl-C. ``load`` puts a program on the robot with ``asebamassloader``.
``run_trace`` sends each observation of a trace to a test-mode program (compile.py) and returns
the VM's decisions; ``agrees`` holds them to the reference backend, tick by tick.

Every wait has a deadline: a Playground that hangs or dies is an error that says so, never a
hung test.
"""
from __future__ import annotations

import atexit
import math
import os
import shutil
import signal
import socket
import struct
import subprocess
import tempfile
import time
import zlib
from dataclasses import dataclass
from xml.sax.saxutils import escape

from ..errors import ThymioFSMError
from . import fixed as X
from . import bus as _bus
from .link import Link

INSTALL = "apt-get install aseba locales && locale-gen en_US.UTF-8 (Debian's Aseba Playground and its VM)"
START_TIMEOUT = 15.0  # s for Playground to open its robot's port
LOAD_TIMEOUT = 20.0  # s for asebamassloader


class VMError(ThymioFSMError):
    """Playground or the loader failed, hung or is missing; the message says which and how to fix it."""


def missing() -> str | None:
    """Why Playground cannot run here, or None."""
    for tool in ("asebaplayground", "asebamassloader"):
        if shutil.which(tool) is None:
            return f"{tool} is not installed: {INSTALL}"
    return None


def _env(home: str) -> dict:
    # a minimal environment: Aseba's tools abort on a locale the machine lacks (std::locale), and
    # Playground wants a private runtime folder and no display
    runtime = os.path.join(home, "xdg")
    os.makedirs(runtime, mode=0o700, exist_ok=True)
    return {"PATH": "/usr/bin:/bin", "HOME": home, "XDG_RUNTIME_DIR": runtime, "QT_QPA_PLATFORM": "offscreen"}


def _png(path: str, grey: int, size: int = 8) -> None:
    rows = b"".join(b"\x00" + bytes([grey, grey, grey] * size) for _ in range(size))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
    with open(path, "wb") as fh:
        fh.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0))
                 + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def _faketime() -> str | None:
    """libfaketime's multi-threaded library (Debian's faketime), or None."""
    for folder in ("/usr/lib/x86_64-linux-gnu/faketime", "/usr/lib/aarch64-linux-gnu/faketime", "/usr/lib/faketime"):
        path = os.path.join(folder, "libfaketimeMT.so.1")
        if os.path.exists(path):
            return path
    return None


def _die_with_parent() -> None:
    """In the child, before exec: on Linux, SIGTERM when the process that started it dies, so a
    killed test run leaves no Playground behind (its own session keeps it from the terminal's ^C)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


_LIVE: set = set()  # the Playgrounds still running, ended at exit whatever happened


@atexit.register
def _end_all() -> None:
    for pg in list(_LIVE):
        pg.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    """Whether a socket listens on ``port`` (Linux's /proc/net/tcp; without it, assume so after a pause)."""
    try:
        with open("/proc/net/tcp") as fh:
            rows = fh.read().splitlines()[1:]
    except OSError:
        time.sleep(1.0)
        return True
    return any(r.split()[1].endswith(f":{port:04X}") and r.split()[3] == "0A" for r in rows)


@dataclass(frozen=True)
class World:
    """A Playground world: its size in cm, its floor (an image file's bytes: PNG or PPM) and where
    the robot starts (cm, rad). Playground has walls at the border, as Enki's world does."""

    width: float = 100.0
    height: float = 100.0
    floor: bytes = b""  # the ground texture; empty: a plain light grey
    floor_name: str = "floor.png"
    x: float = 50.0
    y: float = 50.0
    angle: float = 0.0


class Playground:
    """One headless Playground with one Thymio; a context manager that always ends it. With
    ``bus``, it runs on a private D-Bus (bus.py), and ``pose()`` and ``place()`` give the true pose."""

    def __init__(self, speed_up: float | None = 10.0, world: World = World(), bus: bool = False):
        why = missing() or (_bus.missing() if bus else None)
        if why:
            raise VMError(why)
        self.folder = tempfile.mkdtemp(prefix="thymio_fsm_playground_")
        self.port = _free_port()
        floor = os.path.join(self.folder, os.path.basename(world.floor_name))
        if world.floor:
            with open(floor, "wb") as fh:
                fh.write(world.floor)
        else:
            _png(floor, 200)
        path = os.path.join(self.folder, "world.playground")
        with open(path, "w") as fh:
            fh.write('<!DOCTYPE aseba-playground>\n<aseba-playground>\n'
                     f'<world w="{world.width:.6g}" h="{world.height:.6g}" color="white" '
                     f'groundTexture="{escape(os.path.basename(floor), {chr(34): "&quot;"})}"/>\n'
                     f'<robot type="thymio2" x="{world.x:.6g}" y="{world.y:.6g}" port="{self.port}" '
                     f'angle="{world.angle:.6g}"/>\n</aseba-playground>\n')
        self.env = _env(self.folder)
        run_env = dict(self.env)
        self.bus = None
        _LIVE.add(self)
        self.proc = None
        self.log = open(os.path.join(self.folder, "playground.log"), "wb")
        try:
            if bus:
                self.bus = _bus.Bus(self.folder, self.env, preexec_fn=_die_with_parent)
                run_env["DBUS_SESSION_BUS_ADDRESS"] = self.bus.address
            fake = _faketime()
            if speed_up and fake:  # Playground steps 30 ms a Qt timer tick in real time: under faketime, faster
                run_env.update(LD_PRELOAD=fake, FAKETIME=f"+0 x{speed_up:g}", FAKETIME_DONT_RESET="1")
            self.speed_up = speed_up if speed_up and fake else 1.0
            self.proc = subprocess.Popen(["asebaplayground", path], cwd=self.folder, env=run_env, stdout=self.log,
                                         stderr=subprocess.STDOUT, start_new_session=True,
                                         preexec_fn=_die_with_parent)
            self._wait_port()
            if self.bus is not None:
                self.bus.connect()
        except BaseException:
            self.close()
            raise

    def pose(self) -> tuple[float, float, float]:
        """The robot's true pose (cm, cm, rad), over D-Bus."""
        return self.bus.pose()

    def place(self, x: float, y: float, angle: float) -> None:
        self.bus.place(x, y, angle)

    def _wait_port(self) -> None:
        deadline = time.monotonic() + START_TIMEOUT
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise VMError(f"asebaplayground exited with {self.proc.returncode} before opening its port: "
                              f"{self._log_tail()}")
            if _listening(self.port):  # read from /proc: a probe connection would take the robot's one client slot
                return
            time.sleep(0.05)
        self.close()
        raise VMError(f"asebaplayground did not open port {self.port} within {START_TIMEOUT:g} s")

    def _log_tail(self) -> str:
        self.log.flush()
        with open(self.log.name, "rb") as fh:
            return fh.read()[-400:].decode("utf-8", "replace").strip() or "(no output)"

    def load(self, source: str) -> int:
        """Compile and load an .aesl program onto the robot; the number of bytecode words."""
        path = os.path.join(self.folder, "program.aesl")
        with open(path, "w") as fh:
            fh.write(source)
        text, returncode = _massload(["asebamassloader", "--once", path, f"tcp:127.0.0.1;{self.port}"],
                                     self.folder, self.env)
        if "bytecodes loaded" not in text:
            raise VMError(f"asebamassloader could not load the program (exit {returncode}): {text.strip()[-600:]}"
                          + (f"; {INSTALL}" if "locale" in text else ""))
        time.sleep(0.5)  # the loader's own connection is still closing: a client too soon is dropped with it
        return int(text.split("bytecodes loaded")[0].split()[-1])

    def link(self, timeout: float = 5.0) -> Link:
        return Link("127.0.0.1", self.port, timeout)

    def close(self) -> None:
        _LIVE.discard(self)
        if self.bus is not None:
            self.bus.close()
            self.bus = None
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGTERM)
                self.proc.wait(timeout=5)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                try:
                    os.killpg(self.proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                self.proc.wait(timeout=5)
        if not self.log.closed:
            self.log.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _massload(argv, cwd, env) -> tuple[str, int | None]:
    """Run asebamassloader: (what it said, its exit code). After a compilation error it waits on
    instead of exiting, so it is ended as soon as it has said so, or at LOAD_TIMEOUT."""
    import threading
    proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    said: list[bytes] = []
    reader = threading.Thread(target=lambda: said.extend(iter(proc.stdout.readline, b"")), daemon=True)
    reader.start()
    deadline = time.monotonic() + LOAD_TIMEOUT
    try:
        while proc.poll() is None:
            if b"Compilation error" in b"".join(said) or time.monotonic() > deadline:
                late = time.monotonic() > deadline
                proc.kill()
                proc.wait()
                reader.join(1.0)
                text = b"".join(said).decode("utf-8", "replace").strip()
                if late and "Compilation error" not in text:
                    raise VMError(f"asebamassloader did not load the program within {LOAD_TIMEOUT:g} s"
                                  + (f": {text[-600:]}" if text else ""))
                return text, None
            time.sleep(0.02)
        reader.join(1.0)
        return b"".join(said).decode("utf-8", "replace"), proc.returncode
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()


def on_the_grid(trace):
    """A trace as the VM sees it: times on 10 ms, readings whole, x and y on mm, yaw on binary
    angle units (and wrapped); the reference is given the same, so both decide on one input."""
    from ..runtime import Observation
    out = []
    for obs in trace:
        t = round(float(obs.t) / X.CENTISECOND) * X.CENTISECOND
        ground = tuple(int(round(float(r))) for r in (obs.ground.values() if isinstance(obs.ground, dict)
                                                        else obs.ground))
        x, y, yaw = (float(v) for v in obs.pose)
        yaw = math.remainder(yaw, 2 * math.pi)
        inputs = tuple(int(round(float(v))) for v in (obs.inputs.values() if isinstance(obs.inputs, dict)
                                                       else obs.inputs))
        out.append(Observation(t, ground, (round(x / X.MM) * X.MM, round(y / X.MM) * X.MM,
                                           max(-32768, min(32767, round(yaw / X.BINARY_ANGLE))) * X.BINARY_ANGLE),
                               inputs))
    return out


def run_trace(link: Link, trace) -> list[tuple[int, ...]]:
    """Each observation sent as ``obs`` (its inputs, in ``spec.inputs``' order, last), each ``dec``
    received: (state, row, v in 0.1 mm/s, w mrad/s), then the LED row and the tick's sound where the
    machine has them (compile.dec_outputs)."""
    out, last = [], None
    for obs in trace:
        dt = 0 if last is None else int(round((obs.t - last) / X.CENTISECOND))
        last = obs.t
        x, y, yaw = obs.pose
        t = min(X.INT_MAX, int(round(obs.t / X.CENTISECOND)))  # the VM's clock saturates; see expressions.py
        link.send_event(0, [dt, t, *[int(r) for r in obs.ground], int(round(x / X.MM)), int(round(y / X.MM)),
                            int(round(yaw / X.BINARY_ANGLE)), *[int(i) for i in obs.inputs]])
        out.append(link.wait_event(1))
    return out


__all__ = ["INSTALL", "VMError", "missing", "World", "Playground", "on_the_grid", "run_trace"]
