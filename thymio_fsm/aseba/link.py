"""A small client of the Aseba protocol over TCP: user events out and in, nothing more.

An Aseba message is a little-endian header of three 16-bit words (payload bytes, source node,
type) and its payload; a user event's type is its number in the program's event list and its
payload the event's 16-bit arguments. That is all the conformance harness needs, so this is ours
rather than thymiodirect: thymiodirect's reader thread never wakes the asyncio loop, its
discovery makes a concurrent asebamassloader hang, and behind asebaswitch it appends a second
copy of the variable list, so its writes land on the wrong variable (docs/aseba.md).
"""
from __future__ import annotations

import socket
import struct
import time

from ..errors import ThymioFSMError

VM_ERRORS = {0x9006: "an array index out of bounds", 0x9007: "a division by zero",
             0x9008: "an event killed for running too long", 0x9009: "a node-specific error"}  # Aseba's consts.h
MAX_PAYLOAD = 512  # bytes: an Aseba message is small; a longer one means the stream is not Aseba


class LinkError(ThymioFSMError):
    """The robot or the simulator went away, or answered what no Aseba node says."""


class Link:
    """A TCP connection to an Aseba node (Playground's robot, or asebaswitch)."""

    def __init__(self, host: str, port: int, timeout: float = 5.0):
        try:
            self.sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise LinkError(f"cannot connect to the Aseba node at {host}:{port}: {exc}") from None
        self.timeout = timeout
        self._buf = b""

    def close(self) -> None:
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send_event(self, event: int, args) -> None:
        words = [int(a) for a in args]
        if any(not -32768 <= a <= 32767 for a in words):
            raise LinkError(f"event {event}: an argument outside 16 bits: {words}")
        payload = struct.pack(f"<{len(words)}h", *words)
        self.sock.sendall(struct.pack("<HHH", len(payload), 0, event) + payload)

    def _read(self, n: int, deadline: float) -> bytes:
        while len(self._buf) < n:
            left = deadline - time.monotonic()
            if left <= 0:
                raise LinkError(f"no answer from the Aseba node within {self.timeout:g} s")
            self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(4096)
            except socket.timeout:
                continue
            except OSError as exc:
                raise LinkError(f"the Aseba node's connection failed: {exc}") from None
            if not chunk:
                raise LinkError("the Aseba node closed the connection")
            self._buf += chunk
        out, self._buf = self._buf[:n], self._buf[n:]
        return out

    def receive(self, deadline: float | None = None) -> tuple[int, int, bytes]:
        """The next message: (source, type, payload)."""
        deadline = time.monotonic() + self.timeout if deadline is None else deadline
        size, source, kind = struct.unpack("<HHH", self._read(6, deadline))
        if size > MAX_PAYLOAD:
            raise LinkError(f"a message of {size} bytes: this is not an Aseba stream")
        return source, kind, self._read(size, deadline)

    def ready(self) -> bool:
        """Whether a whole message has arrived already (read without waiting)."""
        import select
        while True:
            if len(self._buf) >= 6:
                size = struct.unpack("<H", self._buf[:2])[0]
                if len(self._buf) >= 6 + size:
                    return True
            if not select.select([self.sock], [], [], 0)[0]:
                return False
            chunk = self.sock.recv(4096)
            if not chunk:
                raise LinkError("the Aseba node closed the connection")
            self._buf += chunk

    def events(self, event: int) -> list[tuple[int, ...]]:
        """The next user event ``event``, and every later one that has already arrived, in order."""
        out = [self.wait_event(event)]
        while self.ready():
            _, kind, payload = self.receive()
            if kind == event:
                out.append(struct.unpack(f"<{len(payload) // 2}h", payload))
            elif kind in VM_ERRORS:
                raise LinkError(f"the program stopped on the VM: {VM_ERRORS[kind]}")
        return out

    def wait_event(self, event: int) -> tuple[int, ...]:
        """The arguments of the next user event ``event`` (other messages are skipped; one saying the
        program stopped on the VM is a LinkError that says why)."""
        deadline = time.monotonic() + self.timeout
        while True:
            _, kind, payload = self.receive(deadline)
            if kind == event:
                return struct.unpack(f"<{len(payload) // 2}h", payload)
            if kind in VM_ERRORS:
                pc = struct.unpack("<H", payload[2:4])[0] if len(payload) >= 4 else -1
                raise LinkError(f"the program stopped on the VM: {VM_ERRORS[kind]} (at bytecode address {pc})")


__all__ = ["VM_ERRORS", "MAX_PAYLOAD", "LinkError", "Link"]
