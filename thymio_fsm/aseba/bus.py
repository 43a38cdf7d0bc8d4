"""Playground's true pose, over D-Bus: a private ``dbus-daemon --session`` and jeepney (extra ``[aseba]``).

Aseba Playground registers ``ch.epfl.mobots.AsebaPlayground`` on the session bus. Its ``/world``
object (``ch.epfl.mobots.EnkiWorld``) lists the physical objects by type, and each one
(``ch.epfl.mobots.EnkiPhysicalObject``) has the properties ``x``, ``y`` (cm) and ``angle`` (rad),
readable and writable. That is what a run needs that Aseba does not give: the true pose, to judge
laps by, and a way to put the robot at its start. jeepney is pure Python, so a venv needs no
dbus-python build.
"""
from __future__ import annotations

import os
import subprocess
import time

from ..errors import ThymioFSMError

SERVICE = "ch.epfl.mobots.AsebaPlayground"
OBJECT = "ch.epfl.mobots.EnkiPhysicalObject"
INSTALL = "apt-get install dbus-daemon, and pip install jeepney (in the extra [aseba])"
TIMEOUT = 10.0  # s for the bus, and for Playground to appear on it


class BusError(ThymioFSMError):
    """The private bus, or Playground on it, is missing or does not answer."""


def missing() -> str | None:
    """Why the true pose cannot be read here, or None."""
    from shutil import which
    if which("dbus-daemon") is None:
        return f"dbus-daemon is not installed: {INSTALL}"
    from importlib.util import find_spec
    if find_spec("jeepney") is None:
        return f"jeepney is not installed: {INSTALL}"
    return None


class Bus:
    """A private session bus in ``folder``, its daemon ended with ``close``."""

    def __init__(self, folder: str, env: dict, preexec_fn=None):
        why = missing()
        if why:
            raise BusError(why)
        self.proc = subprocess.Popen(["dbus-daemon", "--session", "--nofork", "--print-address=1",
                                      f"--address=unix:path={os.path.join(folder, 'bus')}"],
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env,
                                     start_new_session=True, preexec_fn=preexec_fn)
        line = _readline(self.proc, TIMEOUT)
        if not line:
            self.close()
            raise BusError(f"dbus-daemon gave no address within {TIMEOUT:g} s")
        self.address = line
        self.conn = None
        self.robot = None

    def connect(self, robot_type: str = "Thymio2") -> None:
        """Connect, and find the robot (Playground registers on the bus once its world is built)."""
        from jeepney import DBusAddress, new_method_call
        from jeepney.io.blocking import open_dbus_connection
        self.conn = open_dbus_connection(bus=self.address)
        world = DBusAddress("/world", bus_name=SERVICE, interface="ch.epfl.mobots.EnkiWorld")
        deadline = time.monotonic() + TIMEOUT
        while True:
            reply = self.conn.send_and_get_reply(new_method_call(world, "PhysicalObjectsByType", "s", (robot_type,)),
                                                 timeout=TIMEOUT)
            if reply.header.message_type.name == "method_return" and reply.body[0]:
                break
            if time.monotonic() > deadline:
                raise BusError(f"Playground did not show a {robot_type} on its bus within {TIMEOUT:g} s")
            time.sleep(0.05)
        path = self.conn.send_and_get_reply(new_method_call(world, "PhysicalObject", "s", (reply.body[0][0],)),
                                            timeout=TIMEOUT).body[0]
        self.robot = DBusAddress(path, bus_name=SERVICE, interface="org.freedesktop.DBus.Properties")

    def pose(self) -> tuple[float, float, float]:
        """The robot's true pose: x, y in cm and the angle in rad, in Playground's world frame."""
        from jeepney import new_method_call
        reply = self.conn.send_and_get_reply(new_method_call(self.robot, "GetAll", "s", (OBJECT,)), timeout=TIMEOUT)
        if reply.header.message_type.name != "method_return":
            raise BusError(f"Playground did not give the robot's pose: {reply.body}")
        got = reply.body[0]
        return got["x"][1], got["y"][1], got["angle"][1]

    def place(self, x: float, y: float, angle: float) -> None:
        from jeepney import new_method_call
        for name, value in (("x", x), ("y", y), ("angle", angle)):
            reply = self.conn.send_and_get_reply(new_method_call(self.robot, "Set", "ssv", (OBJECT, name,
                                                                                           ("d", float(value)))),
                                                 timeout=TIMEOUT)
            if reply.header.message_type.name != "method_return":
                raise BusError(f"Playground did not set the robot's {name}: {reply.body}")

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
            self.conn = None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        if self.proc.stdout:
            self.proc.stdout.close()


def _readline(proc, timeout: float) -> str:
    """The first line a process prints, within ``timeout`` seconds ('' when it gives none)."""
    import select
    deadline = time.monotonic() + timeout
    out = b""
    while time.monotonic() < deadline and not out.endswith(b"\n"):
        ready, _, _ = select.select([proc.stdout], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            break
        chunk = os.read(proc.stdout.fileno(), 4096)
        if not chunk:
            break
        out += chunk
    return out.decode("ascii", "replace").strip()


__all__ = ["Bus", "BusError", "missing", "INSTALL", "SERVICE"]
