"""Every robot's PCG64 stream drawn in compiled code, bit for bit what numpy's Generator draws.

A batch robot's noise is its own ``np.random.default_rng(seed)`` (sim/body/noise.py), so a refill
was a Python call per robot and part: 10,000 robots cost 2.5 ms a tick in calls alone. Here the
streams are rows of a uint64 array and one compiled pass draws every robot's numbers:

- a row is a PCG64 state: (state high, state low, increment high, increment low) 64-bit words;
- a step is ``state = state * MULTIPLIER + increment`` modulo 2**128 (one LLVM i128 multiply),
  its output the XSL-RR permutation of the new state (the PCG64 of O'Neill's paper, which numpy
  uses);
- ``random()`` is the output's top 53 bits over 2**53; ``standard_normal()`` is numpy's
  256-layer ziggurat, whose tables numba's port of numpy's Generator ships
  (numba.np.random._constants); ``advance`` is the LCG's jump-ahead.

tests/sim/test_streams.py holds every kernel to numpy's Generator on many seeds, rare ziggurat
branches included; sim/body/noise.py falls back to the Generators without numba.
"""
from __future__ import annotations

import numpy as np

from thymio_fsm.toolkit import jit
from thymio_fsm.toolkit import numba

_MASK = (1 << 64) - 1
MULTIPLIER = 0x2360ED051FC65DA44385DF649FCCF645  # PCG's default 128-bit LCG multiplier (numpy's PCG64)


def states(seeds) -> np.ndarray:
    """(robots, 4) uint64: the PCG64 state of ``np.random.default_rng(seed)`` for each seed."""
    out = np.empty((len(seeds), 4), dtype=np.uint64)
    for i, seed in enumerate(seeds):
        s = np.random.PCG64(int(seed)).state["state"]
        out[i] = (s["state"] >> 64, s["state"] & _MASK, s["inc"] >> 64, s["inc"] & _MASK)
    return out


def generator(row) -> np.random.Generator:
    """A numpy Generator in the state that ``row`` (one row of ``states``) holds: for tests."""
    bits = np.random.PCG64()
    hi, lo, ih, il = (int(v) for v in row)
    bits.state = {"bit_generator": "PCG64", "state": {"state": (hi << 64) | lo, "inc": (ih << 64) | il},
                  "has_uint32": 0, "uinteger": 0}
    return np.random.Generator(bits)


_tables = False
if numba is not None:
    try:  # numba's copy of numpy's ziggurat tables is private to numba: without it, the Generators draw
        from numba.np.random._constants import fi_double, ki_double, wi_double, ziggurat_nor_inv_r, ziggurat_nor_r
        _tables = True
    except Exception:  # noqa: BLE001 - any failure there means: no compiled streams
        pass

if _tables:
    import math

    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    _KI = np.array(ki_double, dtype=np.uint64)
    _WI = np.array(wi_double, dtype=np.float64)
    _FI = np.array(fi_double, dtype=np.float64)
    _U64 = np.uint64

    @intrinsic
    def _muladd(typingctx, ah, al, bh, bl, ch, cl):
        """(high, low) words of a * b + c modulo 2**128, each a pair of uint64 words."""
        u64 = types.uint64
        sig = types.UniTuple(u64, 2)(u64, u64, u64, u64, u64, u64)

        def codegen(context, builder, signature, args):
            i128, i64 = ir.IntType(128), ir.IntType(64)

            def join(high, low):
                return builder.or_(builder.shl(builder.zext(high, i128), ir.Constant(i128, 64)),
                                   builder.zext(low, i128))
            r = builder.add(builder.mul(join(args[0], args[1]), join(args[2], args[3])), join(args[4], args[5]))
            low = builder.trunc(r, i64)
            high = builder.trunc(builder.lshr(r, ir.Constant(i128, 64)), i64)
            return context.make_tuple(builder, signature.return_type, (high, low))
        return sig, codegen

    _MH, _ML = _U64(MULTIPLIER >> 64), _U64(MULTIPLIER & _MASK)

    prange = jit.prange  # the robot loops: each robot's stream is its own, threaded or not

    @numba.njit(inline="always")
    def _step(hi, lo, ih, il):
        return _muladd(hi, lo, _MH, _ML, ih, il)

    @numba.njit(inline="always")
    def _output(hi, lo):  # XSL-RR: the two halves xor-ed, rotated right by the top 6 bits
        x = hi ^ lo
        rot = hi >> _U64(58)
        return (x >> rot) | (x << ((_U64(64) - rot) & _U64(63)))

    @numba.njit(inline="always")
    def _double(bits):  # the top 53 bits over 2**53 (below 2**53: exact through int64)
        return np.int64(bits >> _U64(11)) * (1.0 / 9007199254740992.0)

    @numba.njit(inline="always")
    def _normal(hi, lo, ih, il):
        """One standard normal and the state after it, by numpy's ziggurat."""
        while True:
            hi, lo = _step(hi, lo, ih, il)
            r = _output(hi, lo)
            idx = np.intp(r & _U64(0xFF))
            r >>= _U64(8)
            rabs = (r >> _U64(1)) & _U64(0x000FFFFFFFFFFFFF)
            x = np.int64(rabs) * _WI[idx]
            if r & _U64(1):
                x = -x
            if rabs < _KI[idx]:
                return hi, lo, x
            if idx == 0:  # the base layer's tail, beyond r
                while True:
                    hi, lo = _step(hi, lo, ih, il)
                    xx = -ziggurat_nor_inv_r * math.log1p(-_double(_output(hi, lo)))
                    hi, lo = _step(hi, lo, ih, il)
                    yy = -math.log1p(-_double(_output(hi, lo)))
                    if yy + yy > xx * xx:
                        if (rabs >> _U64(8)) & _U64(1):
                            return hi, lo, -(ziggurat_nor_r + xx)
                        return hi, lo, ziggurat_nor_r + xx
            else:
                hi, lo = _step(hi, lo, ih, il)
                if (_FI[idx - 1] - _FI[idx]) * _double(_output(hi, lo)) + _FI[idx] < math.exp(-0.5 * x * x):
                    return hi, lo, x

    @numba.njit(inline="always")
    def _advance(hi, lo, ih, il, delta):
        """The state ``delta`` steps on, in log2(delta) squarings (Brown's LCG jump-ahead)."""
        mh, ml, ph, pl = _MH, _ML, ih, il  # this power's multiplier and increment
        ah, al, bh, bl = _U64(0), _U64(1), _U64(0), _U64(0)  # the accumulated ones
        zero, one = _U64(0), _U64(1)
        while delta > 0:
            if delta & 1:
                ah, al = _muladd(ah, al, mh, ml, zero, zero)
                bh, bl = _muladd(bh, bl, mh, ml, ph, pl)
            qh, ql = _muladd(mh, ml, zero, one, zero, one)  # multiplier + 1
            ph, pl = _muladd(qh, ql, ph, pl, zero, zero)
            mh, ml = _muladd(mh, ml, mh, ml, zero, zero)
            delta >>= 1
        return _muladd(ah, al, hi, lo, bh, bl)

    def _normals(st, out):
        """``standard_normal(out=out[i])`` of each row's stream: out is (robots, ...) contiguous."""
        n = st.shape[0]
        flat = out.reshape(n, -1)
        for i in prange(n):
            hi, lo, ih, il = st[i, 0], st[i, 1], st[i, 2], st[i, 3]
            for k in range(flat.shape[1]):
                hi, lo, flat[i, k] = _normal(hi, lo, ih, il)
            st[i, 0], st[i, 1] = hi, lo

    def _uniforms(st, out, scale, shift):
        """``scale * random(out=out[i]) + shift`` of each row's stream, the product rounded first
        as numpy's in-place ``*=`` then ``+=`` round it."""
        n = st.shape[0]
        flat = out.reshape(n, -1)
        for i in prange(n):
            hi, lo, ih, il = st[i, 0], st[i, 1], st[i, 2], st[i, 3]
            for k in range(flat.shape[1]):
                hi, lo = _step(hi, lo, ih, il)
                flat[i, k] = scale * _double(_output(hi, lo)) + shift
            st[i, 0], st[i, 1] = hi, lo

    def _skip(st, normals, steps):
        """Each row's stream past ``normals`` standard normals, then ``steps`` single draws."""
        for i in prange(st.shape[0]):
            hi, lo, ih, il = st[i, 0], st[i, 1], st[i, 2], st[i, 3]
            for _ in range(normals):
                hi, lo, _x = _normal(hi, lo, ih, il)
            if steps > 0:
                hi, lo = _advance(hi, lo, ih, il, steps)
            st[i, 0], st[i, 1] = hi, lo

    normals, uniforms, skip = (jit.compiled(f) for f in (_normals, _uniforms, _skip))
    threaded_normals, threaded_uniforms, threaded_skip = (jit.threaded(f) for f in (_normals, _uniforms, _skip))
else:  # pragma: no cover - without numba, sim/body/noise.py draws through numpy's Generators
    normals = uniforms = skip = threaded_normals = threaded_uniforms = threaded_skip = None

_usable = None


def usable() -> bool:
    """True when the compiled streams exist and draw what numpy's Generator draws, checked once on
    a sample (normals, uniforms and a jump from two seeds): a numba whose tables or arithmetic
    differ turns them off with a warning, and the batch draws through the Generators instead."""
    global _usable
    if _usable is None:
        _usable = False
        if normals is not None:
            try:
                _usable = _agrees()
            except Exception as exc:  # noqa: BLE001 - a numba that cannot compile them: the Generators draw
                jit.failed("sim/_jit/streams.py's random streams", exc)
            else:
                if not _usable:
                    import warnings
                    warnings.warn("sim/_jit/streams.py's compiled draws differ from numpy's Generator here; the "
                                  "batch draws through the Generators instead, which gives each seed's numbers",
                                  RuntimeWarning, stacklevel=2)
    return _usable


def _agrees() -> bool:
    seeds = [0, 12345]
    st = states(seeds)
    g, u = np.empty((2, 4096)), np.empty((2, 64))
    normals(st, g)
    uniforms(st, u, 2.0, -1.0)
    skip(st, 3, 1000)
    for i, seed in enumerate(seeds):
        rng = np.random.default_rng(seed)
        want_g, want_u = rng.standard_normal(4096), rng.random(64) * 2.0 - 1.0
        rng.standard_normal(3)
        rng.bit_generator.advance(1000)
        if not (np.array_equal(g[i], want_g) and np.array_equal(u[i], want_u)
                and generator(st[i]).random() == rng.random()):
            return False
    return True


__all__ = ["MULTIPLIER", "states", "generator", "usable", "normals", "uniforms", "skip", "threaded_normals",
           "threaded_uniforms", "threaded_skip"]
