"""What a file given as input must be before it is opened: a regular file.

A named pipe blocks ``open`` until a writer comes (forever, given by mistake), and a device such as
/dev/zero never ends: neither is a machine, a track, a profile or a trace, so each is refused by
name, with the path, before anything reads it.
"""
from __future__ import annotations

import json
import os
import stat

_KINDS = ((stat.S_ISFIFO, "a named pipe (FIFO)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def not_a_file(path) -> str | None:
    """Why ``path`` cannot be read as an input file, or None (a missing path is left to ``open`` to report)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError, TypeError):
        return None
    if stat.S_ISDIR(mode):
        return "is a folder, not a file"
    for test, kind in _KINDS:
        if test(mode):
            return f"is {kind}, not a file: give the path of a file (reading this would block or never end)"
    return None if stat.S_ISREG(mode) else "is not a regular file"


def size_of(path) -> int:
    try:
        return os.stat(path).st_size
    except (OSError, ValueError, TypeError):
        return 0



def read_json(path, fail, max_bytes: int, unreadable: str, too_big: str, not_json: str):
    """The JSON of an input file, read as every input is: refused unless a regular file, bounded in
    size before it is read, and a decode error said. ``fail(message)`` raises; the messages are the
    caller's, with ``{why}``, ``{limit}`` (KiB) and ``{error}`` filled in."""
    why = not_a_file(path)
    if why:
        fail(unreadable.format(why=why))
    if size_of(path) > max_bytes:
        fail(too_big.format(limit=max_bytes // 1024))
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        fail(not_json.format(error=exc))

__all__ = ["read_json", "not_a_file", "size_of"]
