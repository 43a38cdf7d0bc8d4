"""Command-line values checked before any work starts, and outputs that are never half-written.

Every option type here rejects what would make a command fail late or take the machine down:
non-finite numbers, numbers out of their range, fractions where a count is meant, output files
of a kind nothing can write, folders that do not exist. The messages say what was given and
what would be right; argparse turns them into exit code 2.
"""
from __future__ import annotations

import argparse
import math
import os
import tempfile
from contextlib import contextmanager

EXIT_OK, EXIT_CHECK_FAILED, EXIT_USAGE = 0, 1, 2
EXIT_INTERNAL = 70  # sysexits' EX_SOFTWARE: a bug in thymio-fsm, not the user's mistake


def number(low: float | None = None, high: float | None = None, *, integer: bool = False, open_low: bool = False,
           what: str = "a number"):
    """An argparse type: a finite number (or whole number) in [low, high] (or (low, high])."""
    def parse(text: str):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected a finite {what}, got {text!r}")
        if integer:
            if not value.is_integer():
                raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")
            value = int(value)
        below = low is not None and (value <= low if open_low else value < low)
        if below or (high is not None and value > high):
            lo = "-inf" if low is None else f"{low:g}"
            hi = "inf" if high is None else f"{high:g}"
            bracket = "(" if open_low else "["
            raise argparse.ArgumentTypeError(f"expected {what} in {bracket}{lo}, {hi}], got {text!r}")
        return value
    return parse


def output_file(*suffixes: str, what: str = "file"):
    """An argparse type: a path to write later, checked now: its suffix and that its folder exists."""
    def parse(text: str):
        if not text or text.endswith(os.sep) or "\x00" in text:
            raise argparse.ArgumentTypeError(f"expected a {what} path, got {text!r}")
        ext = os.path.splitext(text)[1].lower()
        if suffixes and ext not in suffixes:
            raise argparse.ArgumentTypeError(f"{text!r}: a {what} must end in {', '.join(suffixes)}")
        folder = os.path.dirname(os.path.abspath(text))
        if not os.path.isdir(folder):
            raise argparse.ArgumentTypeError(f"{text!r}: folder {folder} does not exist")
        if not os.access(folder, os.W_OK):
            raise argparse.ArgumentTypeError(f"{text!r}: folder {folder} is not writable")
        if os.path.isdir(text):
            raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a {what}")
        return OutputPath(text)
    return parse


class OutputPath(str):
    """A path a command will write (the type ``output_file`` gives): ``check_outputs`` holds it to
    the command's inputs."""


def _same(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return os.path.realpath(a) == os.path.realpath(b)


def check_outputs(args) -> None:
    """Refuse a command whose output file is one of its inputs (the same file, links resolved), a
    machine's ``extends`` chain included: writing it would destroy what the command reads."""
    from .errors import UsageError
    from .lang.loader import extends_chain
    values = [(k, v) for k, v in vars(args).items() if k != "func"]
    outputs = [(k, v) for k, v in values if isinstance(v, OutputPath)]
    if not outputs:
        return
    inputs = []  # (option, file, the input given): the file is the input or one it extends
    for key, value in values:
        for v in (value if isinstance(value, list) else [value]):
            if isinstance(v, str) and not isinstance(v, OutputPath) and "\x00" not in v and os.path.isfile(v):
                chain = extends_chain(v) if v.endswith((".yaml", ".yml")) else []
                inputs += [(key, f, v) for f in [v, *chain]]
    for okey, out in outputs:
        if not os.path.exists(out):
            continue
        for ikey, path, given in inputs:
            if _same(out, path):
                via = "" if path == given else f" (which {given} extends)"
                raise UsageError(f"--{okey.replace('_', '-')} {out} is the {ikey.replace('_', ' ')} file {path}"
                                 f"{via}: writing it would destroy an input; write to another file")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _user_mode(path: str) -> None:
    """Give a file made by mkstemp (0600) the mode a plain open() would: 0666 less the umask."""
    os.chmod(path, 0o666 & ~_umask())


@contextmanager
def atomic_write(path: str, mode: str = "w", **kwargs):
    """Write to a temporary file beside ``path`` and move it into place only when writing succeeded:
    a failure leaves no half file, and an existing file is replaced in one step."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.splitext(path)[1], dir=folder)
    os.close(fd)
    try:
        _user_mode(tmp)
        with open(tmp, mode, **kwargs) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_via_temp(path: str, write) -> None:
    """Call ``write(temporary path)``, then move the result to ``path``; on failure leave nothing."""
    tmp, commit = atomic_path(path)
    ok = False
    try:
        write(tmp)
        ok = True
    finally:
        commit(ok)


def atomic_path(path: str):
    """(temporary path, commit) for writers that take a path (matplotlib's savefig)."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.splitext(path)[1], dir=folder)
    os.close(fd)
    _user_mode(tmp)

    def commit(ok: bool):
        if ok:
            os.replace(tmp, path)
        elif os.path.exists(tmp):
            os.unlink(tmp)
    return tmp, commit


def parse_sets(items) -> dict:
    """``['exit_speed=0.1', 'turn_angle=100 deg']`` -> dict; a malformed item is a UsageError."""
    from .errors import UsageError
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise UsageError(f"--set takes NAME=VALUE (like exit_speed=0.1), got {item!r}")
        out[name.strip()] = value.strip()
    return out


__all__ = ["EXIT_INTERNAL", "number", "output_file", "OutputPath", "check_outputs", "atomic_write", "write_via_temp",
           "atomic_path", "parse_sets"]
