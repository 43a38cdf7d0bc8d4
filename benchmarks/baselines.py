"""Hand-written versions of machines/square_track.yaml: the baselines the benchmarks compare with.

Both implement the YAML's behaviour by hand, tick for tick: the same colour classification,
guards in the same order, the same debouncing and snapshots, the same drive formulas. The
benchmark checks that they produce the same states and commands as the compiled machine on
the whole recorded sequence before it times anything.
"""
from __future__ import annotations

import math

import numpy as np
from transitions import Machine

BLUE, RED, FLOOR, UNKNOWN = 0, 1, 2, -1


def classify_table(colours=(862, 730, 1023), tolerance=50.0):  # square_track's colours, in its order
    table = []
    for raw in range(1024):
        best, best_d = UNKNOWN, None
        for i, v in enumerate(colours):
            d = abs(raw - v)
            if d <= tolerance and (best_d is None or d < best_d):
                best, best_d = i, d
        table.append(best)
    return table


def wrap(a):
    r = math.fmod(a + math.pi, 2.0 * math.pi)
    if r <= 0.0:
        r += 2.0 * math.pi
    return r - math.pi


def clamp(v, lo, hi):
    return min(max(v, lo), hi)


class PlainController:
    """square_track as a plain if/elif chain."""

    def __init__(self, p: dict):
        self.p = p
        self.table = classify_table()
        self.cos_stop = math.cos(p["turn_angle"])
        self.look_time = 6.283185307179586 / p["floor_turn_rate"]
        self.reset()

    def reset(self):
        self.state = "look_around"
        self.started = False
        self.ticks = 0
        self.entered_t = 0.0
        self.entered_tick = 0
        self.lane_end = self.turn_start = self.fallback_start = self.floor_start = self.back_start = None
        self.held_back_up = None  # time the back-up guard started holding
        self.held_leave_fwd = None  # ticks the leave->forward guard has held
        self.held_leave_align = None

    def _enter(self, state, t):
        self.state = state
        self.entered_t = t
        self.entered_tick = self.ticks
        if state == "back_up":
            self.held_back_up = None
        elif state == "leave":
            self.held_leave_fwd = self.held_leave_align = None

    def step(self, t, raw_left, raw_right, x, y, yaw):
        p = self.p
        self.ticks += 1
        pose = (x, y, yaw, t)
        if not self.started:
            self.started = True
            self.lane_end = self.turn_start = self.fallback_start = self.floor_start = self.back_start = pose
            self.entered_t, self.entered_tick = t, self.ticks
        L = self.table[int(raw_left + 0.5)]
        R = self.table[int(raw_right + 0.5)]
        tis = t - self.entered_t
        kis = self.ticks - self.entered_tick
        s = self.state
        dest = None
        if s != "look_around" and s != "seek" and s != "out_of_bounds" and L == FLOOR and R == FLOOR:
            dest, self.floor_start = "out_of_bounds", pose
        elif s == "look_around":
            if L == RED or R == RED:
                dest, self.lane_end = "advance", pose
            elif L == BLUE or R == BLUE:
                dest = "forward"
            elif tis >= self.look_time:
                dest = "seek"
        elif s == "seek":
            if L == RED or R == RED:
                dest, self.lane_end = "advance", pose
            elif L == BLUE or R == BLUE:
                dest = "forward"
        elif s == "forward":
            if L == RED or R == RED:
                dest = "advance"
        elif s == "advance":
            if math.hypot(x - self.lane_end[0], y - self.lane_end[1]) >= p["advance"]:
                dest, self.turn_start = "turn", pose
        elif s == "turn":
            if math.cos(yaw - self.turn_start[2]) <= self.cos_stop:
                dest = "exit"
        elif s == "exit":
            if kis <= 1 and (L == BLUE or R == BLUE):
                dest, self.back_start = "back_up", pose
            elif p["edge_reading"] <= raw_left <= p["blue_top"] or p["edge_reading"] <= raw_right <= p["blue_top"]:
                dest = "align"
            elif L == FLOOR:
                dest, self.fallback_start = "fallback_cw", pose
            elif R == FLOOR:
                dest, self.fallback_start = "fallback_ccw", pose
        elif s == "back_up":
            if L == RED and R == RED:
                if self.held_back_up is None:
                    self.held_back_up = t
                if t - self.held_back_up >= 1.0 - 1e-9:
                    dest = "exit"
            else:
                self.held_back_up = None
            if dest is None and (math.hypot(x - self.back_start[0], y - self.back_start[1]) >= p["back_up_limit"]
                                 or L == FLOOR or R == FLOOR):
                dest = "leave"
        elif s == "align":
            if tis >= p["align_time"]:
                dest = "leave"
            elif L == FLOOR:
                dest, self.fallback_start = "fallback_cw", pose
            elif R == FLOOR:
                dest, self.fallback_start = "fallback_ccw", pose
        elif s == "leave":
            if L == BLUE and R == BLUE:
                self.held_leave_fwd = (self.held_leave_fwd or 0) + 1
            else:
                self.held_leave_fwd = None
            if self.held_leave_fwd and self.held_leave_fwd >= 2:
                dest = "forward"
            else:
                if (L == BLUE and R == RED) or (L == RED and R == BLUE):
                    self.held_leave_align = (self.held_leave_align or 0) + 1
                else:
                    self.held_leave_align = None
                if self.held_leave_align and self.held_leave_align >= 2:
                    dest = "align"
                elif L == FLOOR:
                    dest, self.fallback_start = "fallback_cw", pose
                elif R == FLOOR:
                    dest, self.fallback_start = "fallback_ccw", pose
        elif s == "fallback_ccw":
            if wrap(yaw - self.fallback_start[2]) >= p["fallback_turn"]:
                dest = "exit"
        elif s == "fallback_cw":
            if wrap(yaw - self.fallback_start[2]) <= -p["fallback_turn"]:
                dest = "exit"
        elif s == "out_of_bounds":
            turned = wrap(yaw - self.floor_start[2])
            if turned >= p["floor_turn"] and L == FLOOR and R == FLOOR:
                dest, self.floor_start = "out_of_bounds", pose
            elif turned >= p["floor_turn"]:
                dest = "forward"
        if dest is not None:
            self._enter(dest, t)
            s = dest
        if s == "forward":
            self.lane_end = pose
        return s, *self.drive(s, raw_left, raw_right, yaw, t)

    def drive(self, s, raw_left, raw_right, yaw, t):
        p = self.p
        if s in ("seek", "forward", "advance"):
            return p["cruise_speed"], 0.0
        if s == "turn":
            return 0.0, p["turn_rate"]
        if s in ("exit", "leave"):
            return p["exit_speed"], 0.0
        if s == "back_up":
            return -p["exit_speed"], 0.0
        if s == "align":
            falling = 1.0 + max(0.0, t - self.entered_t - p["align_hold"]) / p["align_settle"]
            return p["align_creep"], clamp(p["align_gain"] * (raw_left - raw_right) / falling, -p["align_rate"],
                                           p["align_rate"])
        if s == "fallback_ccw":
            return 0.0, p["turn_rate"]
        if s == "fallback_cw":
            return 0.0, -p["turn_rate"]
        return 0.0, p["floor_turn_rate"]  # out_of_bounds, look_around


class TransitionsModel:
    """square_track as a hand-written transitions Machine: one 'tick' trigger, conditions by name."""

    STATES = ["look_around", "seek", "forward", "advance", "turn", "exit", "back_up", "align", "leave", "fallback_ccw",
              "fallback_cw", "out_of_bounds"]

    def __init__(self, p: dict):
        self.p = p
        self.table = classify_table()
        self.cos_stop = math.cos(p["turn_angle"])
        self.look_time = 6.283185307179586 / p["floor_turn_rate"]
        exits = ["forward", "advance", "turn", "exit", "back_up", "align", "leave", "fallback_ccw", "fallback_cw"]
        T = []
        for s in exits:
            T.append(dict(trigger="tick", source=s, dest="out_of_bounds", conditions="both_floor",
                          before="snap_floor_start"))
            T.extend(self._own(s))
        T.extend(self._own("look_around"))
        T.extend(self._own("seek"))
        T.extend(self._own("out_of_bounds"))
        self.machine = Machine(model=self, states=self.STATES, transitions=T, initial="look_around",
                               auto_transitions=False, after_state_change="entered")
        self.reset()

    @staticmethod
    def _own(s):
        t = lambda dest, cond, before=None: dict(trigger="tick", source=s, dest=dest, conditions=cond,
                                                 **({"before": before} if before else {}))
        return {
            "look_around": [t("advance", "any_red", "snap_lane_end"), t("forward", "any_blue"),
                            t("seek", "looked_around")],
            "seek": [t("advance", "any_red", "snap_lane_end"), t("forward", "any_blue")],
            "forward": [t("advance", "any_red")],
            "advance": [t("turn", "advanced", "snap_turn_start")],
            "turn": [t("exit", "turned_enough")],
            "exit": [t("back_up", "blue_at_start", "snap_back_start"), t("align", "at_edge"),
                     t("fallback_cw", "left_floor", "snap_fallback_start"),
                     t("fallback_ccw", "right_floor", "snap_fallback_start")],
            "back_up": [t("exit", "both_red_1s"), t("leave", "backed_up_enough")],
            "align": [t("leave", "aligned_long_enough"), t("fallback_cw", "left_floor", "snap_fallback_start"),
                      t("fallback_ccw", "right_floor", "snap_fallback_start")],
            "leave": [t("forward", "both_blue_2"), t("align", "disagree_2"),
                      t("fallback_cw", "left_floor", "snap_fallback_start"),
                      t("fallback_ccw", "right_floor", "snap_fallback_start")],
            "fallback_ccw": [t("exit", "fallback_ccw_done")],
            "fallback_cw": [t("exit", "fallback_cw_done")],
            "out_of_bounds": [t("out_of_bounds", "floor_turn_still_off", "snap_floor_start"),
                              t("forward", "floor_turn_done")],
        }[s]

    def reset(self):
        self.machine.set_state("look_around", model=self)
        self.started = False
        self.ticks = 0
        self.entered_t = 0.0
        self.entered_tick = 0
        self.h_back_up = self.h_fwd = self.h_align = None

    def entered(self):
        self.entered_t, self.entered_tick = self.t, self.ticks
        self.h_back_up = self.h_fwd = self.h_align = None

    # snapshots
    def snap_lane_end(self): self.lane_end = self.pose
    def snap_turn_start(self): self.turn_start = self.pose
    def snap_fallback_start(self): self.fallback_start = self.pose
    def snap_floor_start(self): self.floor_start = self.pose
    def snap_back_start(self): self.back_start = self.pose

    # conditions
    def both_floor(self): return self.L == FLOOR and self.R == FLOOR
    def any_red(self): return self.L == RED or self.R == RED
    def any_blue(self): return self.L == BLUE or self.R == BLUE
    def advanced(self):
        return math.hypot(self.x - self.lane_end[0], self.y - self.lane_end[1]) >= self.p["advance"]
    def turned_enough(self): return math.cos(self.yaw - self.turn_start[2]) <= self.cos_stop
    def blue_at_start(self): return self.kis <= 1 and (self.L == BLUE or self.R == BLUE)
    def left_floor(self): return self.L == FLOOR
    def right_floor(self): return self.R == FLOOR
    def aligned_long_enough(self): return self.tis >= self.p["align_time"]
    def looked_around(self): return self.tis >= self.look_time

    def at_edge(self):
        lo, hi = self.p["edge_reading"], self.p["blue_top"]
        return lo <= self.raw_left <= hi or lo <= self.raw_right <= hi

    def backed_up_enough(self):
        return (math.hypot(self.x - self.back_start[0], self.y - self.back_start[1]) >= self.p["back_up_limit"]
                or self.L == FLOOR or self.R == FLOOR)

    def both_red_1s(self):
        if self.L == RED and self.R == RED:
            if self.h_back_up is None:
                self.h_back_up = self.t
            return self.t - self.h_back_up >= 1.0 - 1e-9
        self.h_back_up = None
        return False

    def both_blue_2(self):
        if self.L == BLUE and self.R == BLUE:
            self.h_fwd = (self.h_fwd or 0) + 1
            return self.h_fwd >= 2
        self.h_fwd = None
        return False

    def disagree_2(self):
        if (self.L == BLUE and self.R == RED) or (self.L == RED and self.R == BLUE):
            self.h_align = (self.h_align or 0) + 1
            return self.h_align >= 2
        self.h_align = None
        return False

    def fallback_ccw_done(self): return wrap(self.yaw - self.fallback_start[2]) >= self.p["fallback_turn"]
    def fallback_cw_done(self): return wrap(self.yaw - self.fallback_start[2]) <= -self.p["fallback_turn"]
    def floor_turn_done(self): return wrap(self.yaw - self.floor_start[2]) >= self.p["floor_turn"]
    def floor_turn_still_off(self): return self.floor_turn_done() and self.both_floor()

    def step(self, t, raw_left, raw_right, x, y, yaw):
        self.ticks += 1
        self.t, self.x, self.y, self.yaw = t, x, y, yaw
        self.pose = (x, y, yaw, t)
        if not self.started:
            self.started = True
            self.lane_end = self.turn_start = self.fallback_start = self.floor_start = self.back_start = self.pose
            self.entered_t, self.entered_tick = t, self.ticks
        self.raw_left, self.raw_right = raw_left, raw_right
        self.L = self.table[int(raw_left + 0.5)]
        self.R = self.table[int(raw_right + 0.5)]
        self.tis = t - self.entered_t
        self.kis = self.ticks - self.entered_tick
        self.tick()
        s = self.state
        if s == "forward":
            self.lane_end = self.pose
        return s, *PlainController.drive(self, s, raw_left, raw_right, yaw, t)


# ---------------------------------------------------------------- square_track vectorised by hand
STATES = ("look_around", "seek", "forward", "advance", "turn", "exit", "back_up", "align", "leave",
          "fallback_ccw", "fallback_cw", "out_of_bounds")
(LOOK, SEEK, FWD, ADV, TURN, EXIT, BACK, ALIGN, LEAVE, FB_CCW, FB_CW, OOB) = range(len(STATES))


class VectorPlain:
    """PlainController over N robots with numpy, written by hand: the best this machine can do in
    numpy without a compiler, the numpy backend's baseline. The same rules in the same order; each
    rule fires only where no earlier one did (``free``)."""

    def __init__(self, p: dict, n: int):
        self.p, self.n = p, n
        self.table = np.array(classify_table(), dtype=np.int64)
        self.cos_stop = math.cos(p["turn_angle"])
        self.look_time = 6.283185307179586 / p["floor_turn_rate"]
        v = np.zeros(len(STATES))
        v[[SEEK, FWD, ADV]] = p["cruise_speed"]
        v[[EXIT, LEAVE]] = p["exit_speed"]
        v[BACK] = -p["exit_speed"]
        v[ALIGN] = p["align_creep"]
        w = np.zeros(len(STATES))
        w[[TURN, FB_CCW]] = p["turn_rate"]
        w[FB_CW] = -p["turn_rate"]
        w[[OOB, LOOK]] = p["floor_turn_rate"]
        self.v_of, self.w_of = v, w
        self.reset()

    def reset(self):
        n = self.n
        self.state = np.full(n, LOOK)
        self.started = False
        self.ticks = 0
        self.entered_t = np.zeros(n)
        self.entered_tick = np.zeros(n, dtype=np.int64)
        self.snap = {k: np.zeros((4, n)) for k in ("lane_end", "turn_start", "fallback_start", "floor_start",
                                                   "back_start")}
        self.held_back = np.full(n, np.nan)
        self.held_fwd = np.zeros(n, dtype=np.int64)
        self.held_align = np.zeros(n, dtype=np.int64)

    def step(self, t, G, P):
        """(state index, v, w) arrays for readings G (n, 2) and odometry poses P (n, 3)."""
        p, n = self.p, self.n
        self.ticks += 1
        x, y, yaw = P[:, 0], P[:, 1], P[:, 2]
        pose = np.stack([x, y, yaw, np.full(n, t)])
        if not self.started:
            self.started = True
            for k in self.snap:
                self.snap[k][:] = pose
            self.entered_t[:] = t
            self.entered_tick[:] = self.ticks
        rl, rr = G[:, 0], G[:, 1]
        L = self.table[(rl + 0.5).astype(np.int64)]
        R = self.table[(rr + 0.5).astype(np.int64)]
        s = self.state
        tis, kis = t - self.entered_t, self.ticks - self.entered_tick
        dest = np.full(n, -1)
        snap = self.snap

        def fire(mask, to, keep=None):
            nonlocal free
            m = mask & free
            dest[m] = to
            if keep is not None:
                snap[keep][:, m] = pose[:, m]
            free &= ~m
            return m
        both_floor = (L == FLOOR) & (R == FLOOR)
        free = np.ones(n, dtype=bool)
        fire(both_floor & (s != LOOK) & (s != SEEK) & (s != OOB), OOB, "floor_start")
        any_red, any_blue = (L == RED) | (R == RED), (L == BLUE) | (R == BLUE)
        start = (s == LOOK) | (s == SEEK)
        fire(start & any_red, ADV, "lane_end")
        fire(start & any_blue, FWD)
        fire((s == LOOK) & (tis >= self.look_time), SEEK)
        fire((s == FWD) & any_red, ADV)
        le, ts, bs, fs, os_ = snap["lane_end"], snap["turn_start"], snap["back_start"], snap["fallback_start"], \
            snap["floor_start"]
        fire((s == ADV) & (np.hypot(x - le[0], y - le[1]) >= p["advance"]), TURN, "turn_start")
        fire((s == TURN) & (np.cos(yaw - ts[2]) <= self.cos_stop), EXIT)
        e = s == EXIT
        fire(e & (kis <= 1) & any_blue, BACK, "back_start")
        edge = ((p["edge_reading"] <= rl) & (rl <= p["blue_top"])) | ((p["edge_reading"] <= rr) & (rr <= p["blue_top"]))
        fire(e & edge, ALIGN)
        fire(e & (L == FLOOR), FB_CW, "fallback_start")
        fire(e & (R == FLOOR), FB_CCW, "fallback_start")
        b = (s == BACK) & free  # the debounce counts only where the state's own rules run
        both_red = (L == RED) & (R == RED)
        self.held_back[b & ~both_red] = np.nan
        started_holding = b & both_red & np.isnan(self.held_back)
        self.held_back[started_holding] = t
        fire(b & both_red & (t - self.held_back >= 1.0 - 1e-9), EXIT)
        fire(b & ((np.hypot(x - bs[0], y - bs[1]) >= p["back_up_limit"]) | (L == FLOOR) | (R == FLOOR)), LEAVE)
        a = s == ALIGN
        fire(a & (tis >= p["align_time"]), LEAVE)
        fire(a & (L == FLOOR), FB_CW, "fallback_start")
        fire(a & (R == FLOOR), FB_CCW, "fallback_start")
        lv = (s == LEAVE) & free
        both_blue = (L == BLUE) & (R == BLUE)
        self.held_fwd[lv] = np.where(both_blue[lv], self.held_fwd[lv] + 1, 0)
        fire(lv & (self.held_fwd >= 2), FWD)
        lv2 = lv & free  # the align debounce runs only where leave->forward did not fire
        disagree = ((L == BLUE) & (R == RED)) | ((L == RED) & (R == BLUE))
        self.held_align[lv2] = np.where(disagree[lv2], self.held_align[lv2] + 1, 0)
        fire(lv2 & (self.held_align >= 2), ALIGN)
        fire(lv2 & (L == FLOOR), FB_CW, "fallback_start")
        fire(lv2 & (R == FLOOR), FB_CCW, "fallback_start")
        fire((s == FB_CCW) & (wrap_array(yaw - fs[2]) >= p["fallback_turn"]), EXIT)
        fire((s == FB_CW) & (wrap_array(yaw - fs[2]) <= -p["fallback_turn"]), EXIT)
        o = s == OOB
        turned = wrap_array(yaw - os_[2]) >= p["floor_turn"]
        fire(o & turned & both_floor, OOB, "floor_start")
        fire(o & turned, FWD)
        moved = dest >= 0
        s = np.where(moved, dest, s)
        self.state = s
        self.entered_t[moved] = t
        self.entered_tick[moved] = self.ticks
        self.held_back[moved & (s == BACK)] = np.nan
        ml = moved & (s == LEAVE)
        self.held_fwd[ml] = 0
        self.held_align[ml] = 0
        fw = s == FWD
        snap["lane_end"][:, fw] = pose[:, fw]
        v, w = self.v_of[s], self.w_of[s]
        al = s == ALIGN
        if al.any():
            falling = 1.0 + np.maximum(0.0, t - self.entered_t[al] - p["align_hold"]) / p["align_settle"]
            w = w.copy()
            w[al] = np.clip(p["align_gain"] * (rl[al] - rr[al]) / falling, -p["align_rate"], p["align_rate"])
        return s, v, w


def wrap_array(a):
    """``wrap`` over an array, with the same fmod steps."""
    r = np.fmod(a + math.pi, 2.0 * math.pi)
    r = np.where(r <= 0.0, r + 2.0 * math.pi, r)
    return r - math.pi
