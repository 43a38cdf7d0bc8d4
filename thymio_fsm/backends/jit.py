"""numba, when it is installed and wanted: the one switch for every compiled kernel.

numba is optional (the ``fast`` extra, which ``dev`` includes). Without it, or with the
environment variable ``THYMIO_FSM_NUMBA=0``, every caller runs its Python or numpy form, which
gives the same numbers. The simulator's kernels (sim/_jit/accel.py) and the numpy backend's batch
kernel (thymio_fsm/backends/kernel.py) read this one switch.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import os
import threading

ENV = "THYMIO_FSM_NUMBA"

try:  # a missing or broken numba is the same as none: the fallback is always complete
    if os.environ.get(ENV, "1") == "0":
        raise ImportError(f"{ENV}=0")
    import numba
except Exception:  # noqa: BLE001 - numba's import can fail in more ways than ImportError (llvmlite)
    numba = None

_on = numba is not None
prange = numba.prange if numba is not None else range  # a kernel's loop over robots: numba's threads share it out


def wanted() -> bool:
    """True when numba imported, was not turned off by THYMIO_FSM_NUMBA=0, and no ``pure()`` block is open."""
    return _on


@contextlib.contextmanager
def pure():
    """Within the block, new simulators and batch controllers use their Python and numpy forms."""
    global _on
    before, _on = _on, False
    try:
        yield
    finally:
        _on = before


_OPTIONS = {"cache": True, "error_model": "numpy"}


def compiled(fn):
    """``fn`` compiled by numba (its on-disk cache), or None without numba. error_model="numpy": no
    zero-division check (the kernels never divide by zero where their Python does not); fastmath
    stays off, so every sum rounds as the Python and numpy forms' do."""
    return numba.njit(**_OPTIONS)(fn) if numba is not None else None


THREADS_MIN = 2048  # robots (or points) a kernel call must cover to be worth starting numba's threads

_threads_on = True


def threads_for(n: int) -> bool:
    """True when a compiled batch kernel over ``n`` independent robots (or points) should run across
    numba's threads (its ``prange`` form): numba is on, ``n`` is at least THREADS_MIN, numba has more
    than one thread (``NUMBA_NUM_THREADS=1`` turns this off), and the call comes from the main thread
    of a process that is not a multiprocessing child. numba's default thread pools are not safe to
    start from two threads at once (Dask's threaded scheduler) or, with GNU OpenMP, in a forked
    worker, so those run the serial form, which gives the same numbers."""
    if not (_on and _threads_on and n >= THREADS_MIN):
        return False
    return (threading.current_thread() is threading.main_thread() and multiprocessing.parent_process() is None
            and numba.get_num_threads() > 1)


def threaded(fn):
    """``compiled(fn)`` with ``parallel=True`` (its ``prange`` loops shared out over numba's threads),
    or None without numba. It is compiled from a twin of ``fn`` with its own qualified name: numba's
    on-disk cache keys a kernel by its function's name and signature, not by ``parallel``, so a
    serial and a threaded form of one function would load each other's code."""
    if numba is None:
        return None
    import types
    twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_threaded", fn.__defaults__, fn.__closure__)
    twin.__qualname__ = fn.__qualname__ + "_threaded"
    twin.__doc__, twin.__module__ = fn.__doc__, fn.__module__
    return numba.njit(parallel=True, **_OPTIONS)(twin)


def threads_off() -> None:
    """Every kernel runs serially from now on (a threaded form that could not be compiled)."""
    global _threads_on
    _threads_on = False


ANNOUNCE_AFTER = 1.0  # s: a compile (or a cache load) taking longer than this is said on a terminal
_announced = []


@contextlib.contextmanager
def announce(what: str):
    """Say on a terminal's stderr, once a process, that ``what`` is compiling when it takes more than
    ANNOUNCE_AFTER: numba's first compile in a new environment takes a minute, which looked like a
    hang (issue 25). Loaded from numba's cache it is over before anything is said; off a terminal
    (a pipe, --json, the tests) nothing is ever said."""
    import sys
    import threading
    if _announced or not getattr(sys.stderr, "isatty", lambda: False)():
        yield
        return

    def say():
        _announced.append(what)
        print(f"thymio-fsm: compiling {what} (once: numba keeps them for later runs) ...", file=sys.stderr, flush=True)
    timer = threading.Timer(ANNOUNCE_AFTER, say)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def failed(what: str, exc: BaseException) -> None:
    """Warn that a kernel could not be compiled, and what runs instead (never a traceback mid-run)."""
    import warnings
    first = str(exc).splitlines()[0] if str(exc) else ""
    warnings.warn(f"numba is installed but could not compile {what} ({type(exc).__name__}: {first}); running the "
                  f"Python and numpy code instead, which gives the same numbers (set {ENV}=0 to skip numba)",
                  RuntimeWarning, stacklevel=3)


__all__ = ["announce", "ENV", "THREADS_MIN", "numba", "prange", "compiled", "wanted", "pure", "failed", "threaded", "threads_for", "threads_off"]
