"""The lap judge's compiled kernels (sim/_jit/accel.py compiles and calls them): the projection of
poses on a centre-line (sim.world.centreline.Centreline.project), by a full scan or through the grid of
the stretches near each cell (sim.world.centreline.SearchGrid), and LapJudge.feed's arithmetic
(sim/judge/metrics.py), each with numpy's rules written out so that laps stay identical. Their loops
over robots or points are ``prange``s: each point's work is its own, threaded or not.
"""
from __future__ import annotations

import math

import numpy as np

from thymio_fsm.toolkit import jit

prange = jit.prange


def _judge(s, lat, d, capture, lo, hi, length, max_step, s_prev, on_prev, P0, R0, worst, seen, off,
           P_out, idx_out, lat_out, on_out, ends):
    """sim.judge.metrics.LapJudge.feed's arithmetic for (ticks, robots) projections, robot by robot with
    numpy's rules written out (np.mod, searchsorted, wrap_progress's rint, the sequential sums and
    minima): per tick its progress ``P_out``, stretch ``idx_out``, |lateral| and on-track flag. A
    robot whose chunk holds a lap's end is flagged in ``ends`` and left for LapJudge._feed_one;
    the others' samples are absorbed here, as LapJudge._absorb does."""
    m = s.shape[0]
    for i in prange(s.shape[1]):
        ps, po, p, r, end = s_prev[i], on_prev[i], P0[i], R0[i], False
        for t in range(m):
            st = s[t, i]
            o = d[t, i] <= capture
            if 0.0 < st < length:  # np.mod of a projection, which lies on the line: itself (no fmod call)
                s2 = st
            else:
                s2 = np.fmod(st, length)  # np.mod: the sign of the divisor, and +0.0 for an exact multiple
                if s2 != 0.0:
                    if (s2 < 0.0) != (length < 0.0):
                        s2 += length
                else:
                    s2 = math.copysign(0.0, length)
            k = -1
            for q in range(lo.shape[0]):  # np.searchsorted(lo, s2, side="right") - 1 (a NaN finds none)
                if lo[q] <= s2:
                    k = q
            if s2 != s2:
                k = lo.shape[0] - 1  # numpy sorts NaN last; its stretch test below fails as numpy's does
            ix = k if k >= 0 and s2 <= hi[k] else -1
            ds = st - ps
            ds = ds - length * np.rint(ds / length)  # wrap_progress
            if not (o and po and abs(ds) <= max_step):
                ds = 0.0
            p = p + ds
            r = r if r <= p else p  # np.minimum keeps a NaN, as r != r keeps it here
            if p - r >= length:
                end = True
            P_out[t, i], idx_out[t, i], lat_out[t, i], on_out[t, i] = p, ix, abs(lat[t, i]), o
            ps, po = st, o
        ends[i] = end
        if not end:
            for t in range(m):
                if not on_out[t, i]:
                    off[i] = True
                ix = idx_out[t, i]
                if ix >= 0:
                    w, la = worst[i, ix], lat_out[t, i]
                    if w == w and (la != la or la > w):  # np.maximum: NaN wins
                        worst[i, ix] = la
                    seen[i, ix] = True
            R0[i] = r
        s_prev[i], on_prev[i], P0[i] = ps, po, p


def _scan(x, y, c, s, heading, px, py, dx, dy, seg_len, weight, members, lo, hi, listed, kb, best, rxb, ryb, alb, db):
    """Score one point against stretches lo..hi-1 (or members[lo:hi] when ``listed``), in that
    order, as Centreline.project scores them, and keep the first of the lowest scores, as argmin
    does: the running (kb, best, rx, ry, along, dist), kb = -1 before any. A stretch whose squared
    distance already exceeds (best + 1e-9)^2 is passed over before its distance's square root:
    its distance, and so its score (never below the distance but for rounding, far under 1e-9),
    is above the best, so it could neither win nor tie."""
    limit = (best + 1e-9) * (best + 1e-9)
    for m in range(lo, hi):
        k = members[m] if listed else m
        rx = x - px[k]
        ry = y - py[k]
        along = rx * dx[k] + ry * dy[k]
        along = along if along > 0.0 else 0.0  # np.clip: the maximum, then the minimum
        along = along if along < seg_len[k] else seg_len[k]
        ex, ey = rx - along * dx[k], ry - along * dy[k]
        if kb >= 0 and ex * ex + ey * ey > limit:
            continue
        dist = math.hypot(ex, ey)
        score = dist
        if heading:
            agree = c * dx[k] + s * dy[k]
            score = dist + weight * (1.0 - agree)
        if kb < 0 or score < best:
            best, kb, rxb, ryb, alb, db = score, k, rx, ry, along, dist
            limit = (best + 1e-9) * (best + 1e-9)
    return kb, best, rxb, ryb, alb, db


def _project(xf, yf, yaw, heading, px, py, dx, dy, seg_len, s_vertex, weight, s_out, lat_out, d_out):
    """sim.world.centreline.Centreline.project, point by point: each point's nearest stretch (the first of
    equal scores, as argmin), scored and measured with the same operations in the same order, the
    heading's cosine and sine as np.cos and np.sin give them."""
    none = s_vertex[:0].astype(np.int64)
    for i in prange(xf.shape[0]):
        c, s = (math.cos(yaw[i]), math.sin(yaw[i])) if heading else (0.0, 0.0)
        kb, best, rxb, ryb, alb, db = _scan_jit(xf[i], yf[i], c, s, heading, px, py, dx, dy, seg_len, weight,
                                                none, 0, px.shape[0], False, -1, 0.0, 0.0, 0.0, 0.0, 0.0)
        s_out[i] = s_vertex[kb] + alb
        lat = -rxb * dy[kb] + ryb * dx[kb]
        lat_out[i] = -db if lat < 0 else db
        d_out[i] = db


def _project_grid(xf, yf, yaw, heading, px, py, dx, dy, seg_len, s_vertex, weight, s_out, lat_out, d_out,
                  x0, y0, inv_h, nx, ny, start, members, reach):
    """``_project`` with sim.world.centreline.SearchGrid: a point scores only its cell's stretches, in
    increasing order, which is exact when the best of them scores under ``reach`` less a margin.
    Every stretch left out is farther than the reach, and a score is never below its distance (but
    for rounding, far under the margin), so no stretch left out could score less or tie; a point
    off the grid, or whose cell has nothing that near, scores every stretch as ``_project`` does."""
    bound = reach - 1e-9
    for i in prange(xf.shape[0]):
        x, y = xf[i], yf[i]
        c, s = (math.cos(yaw[i]), math.sin(yaw[i])) if heading else (0.0, 0.0)
        kb, best, rxb, ryb, alb, db = -1, 0.0, 0.0, 0.0, 0.0, 0.0
        fx, fy = (x - x0) * inv_h, (y - y0) * inv_h
        if 0.0 <= fx < nx and 0.0 <= fy < ny:  # False for NaN too
            cell = int(fy) * nx + int(fx)
            kb, best, rxb, ryb, alb, db = _scan_jit(x, y, c, s, heading, px, py, dx, dy, seg_len, weight, members,
                                                    start[cell], start[cell + 1], True, kb, best, rxb, ryb, alb, db)
        if kb < 0 or not best < bound:
            kb, best, rxb, ryb, alb, db = _scan_jit(x, y, c, s, heading, px, py, dx, dy, seg_len, weight, members,
                                                    0, px.shape[0], False, -1, 0.0, 0.0, 0.0, 0.0, 0.0)
        s_out[i] = s_vertex[kb] + alb
        lat = -rxb * dy[kb] + ryb * dx[kb]
        lat_out[i] = -db if lat < 0 else db
        d_out[i] = db


_scan_jit = jit.compiled(_scan)
