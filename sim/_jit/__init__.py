"""The simulator's compiled kernels (numba), in one package: one switch (THYMIO_FSM_NUMBA, ``pure()``),
one warm-up that compiles every kernel at first use (so forked workers inherit them all) and one
numba cache. Each kernel repeats its Python fallback's operations in order (tests/sim/test_accel.py).
They sit here, not beside each fallback, because the fallbacks span three layers (physics, world,
judge) and the kernels share their switch: beside each, the layers would import each other.
"""
__all__: list[str] = []
