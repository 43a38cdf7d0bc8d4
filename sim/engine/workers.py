"""Worker processes that always end with their run: on success, failure, Ctrl-C, SIGTERM or SIGKILL.

A stress (or sweep) run fans its batches out to worker processes. If the run fails or is
interrupted, its workers are terminated before the error goes on; if the run's process is killed
outright, each worker notices within half a second that its parent is gone and exits.
"""
from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

PARENT_CHECK_S = 0.5


def _watch_parent(parent: int) -> None:
    def watch():
        while True:
            time.sleep(PARENT_CHECK_S)
            if os.getppid() != parent:  # re-parented: the run that started us is gone
                os._exit(1)
    threading.Thread(target=watch, daemon=True, name="watch-parent").start()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the run, which ends the workers
    # a forked worker inherits the run's SIGTERM handler, which raises SystemExit wherever the worker
    # is; inside a C callback (numba compiling a kernel) that is printed and ignored, and the worker
    # goes on until it is killed. Terminated, a worker just ends.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _terminate(ex: ProcessPoolExecutor) -> None:
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(2.0)
        if p.is_alive():
            p.kill()


def pool_map(fn, tasks, jobs: int, on_result, chunksize: int = 1, ordered: bool = True) -> None:
    """``on_result(fn(task))`` for every task, over ``jobs`` processes: in the tasks' order, or with
    ``ordered=False`` as each finishes (a progress bar then moves with the work, not with the
    slowest first task)."""
    ex = ProcessPoolExecutor(jobs, initializer=_watch_parent, initargs=(os.getpid(),))
    previous = signal.getsignal(signal.SIGTERM)

    def on_term(signum, frame):
        raise SystemExit(128 + signum)
    in_main = threading.current_thread() is threading.main_thread()
    if in_main:
        signal.signal(signal.SIGTERM, on_term)
    try:
        if ordered:
            for out in ex.map(fn, tasks, chunksize=chunksize):
                on_result(out)
        else:
            from concurrent.futures import as_completed
            for future in as_completed([ex.submit(fn, t) for t in tasks]):
                on_result(future.result())
    except BaseException:
        _terminate(ex)
        raise
    else:
        ex.shutdown()
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)


__all__ = ["PARENT_CHECK_S", "pool_map"]
