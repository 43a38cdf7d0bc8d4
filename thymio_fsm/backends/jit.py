"""numba, when it is installed and wanted: the one switch for every compiled kernel.

numba is optional (the ``fast`` extra, which ``dev`` includes). Without it, or with the
environment variable ``THYMIO_FSM_NUMBA=0``, every caller runs its Python or numpy form, which
gives the same numbers. The simulator's kernels (sim/accel.py) and the numpy backend's batch
kernel (thymio_fsm/backends/kernel.py) read this one switch.
"""
from __future__ import annotations

import contextlib
import os

ENV = "THYMIO_FSM_NUMBA"

try:  # a missing or broken numba is the same as none: the fallback is always complete
    if os.environ.get(ENV, "1") == "0":
        raise ImportError(f"{ENV}=0")
    import numba
except Exception:  # noqa: BLE001 - numba's import can fail in more ways than ImportError (llvmlite)
    numba = None

_on = numba is not None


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


def failed(what: str, exc: BaseException) -> None:
    """Warn that a kernel could not be compiled, and what runs instead (never a traceback mid-run)."""
    import warnings
    first = str(exc).splitlines()[0] if str(exc) else ""
    warnings.warn(f"numba is installed but could not compile {what} ({type(exc).__name__}: {first}); running the "
                  f"Python and numpy code instead, which gives the same numbers (set {ENV}=0 to skip numba)",
                  RuntimeWarning, stacklevel=3)


__all__ = ["ENV", "numba", "wanted", "pure", "failed"]
