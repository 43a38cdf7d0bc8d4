"""Replay a recorded trace through a machine (possibly an edited one) and report where it decides
differently: the regression tool for behaviour edits."""
from __future__ import annotations

from dataclasses import dataclass

from .lang import expr as E
from .runtime import Observation
from .traces import RecordedTick
from .errors import UsageError


@dataclass
class Difference:
    tick: int
    t: float
    recorded: RecordedTick
    state: str
    fired: str | None
    v: float
    w: float


def replay(ctrl, ticks: list[RecordedTick], tolerance: float = 1e-9) -> list[Difference]:
    """Feed the recorded observations to ``ctrl``; every tick whose state, transition or command differs.

    Open loop: the robot's recorded motion is replayed as it was, whatever the new machine decides.
    """
    ctrl.reset()
    out = []
    sensors = ctrl.spec.sensors
    names = [name for name, _ in ctrl.spec.inputs]
    for k, rec in enumerate(ticks):
        try:
            ground = tuple(rec.ground[s] for s in sensors)
        except KeyError as exc:
            raise UsageError(f"the trace has no ground_{exc.args[0]} column, which the machine reads") from None
        missing = [n for n in names if n not in rec.inputs]
        if missing:
            raise UsageError(f"the trace has no input_{missing[0]} column, and the machine reads {missing[0]}: "
                             "record the run again with this version (a trace records every input the machine "
                             "that ran declared), or replay a machine that does not read it")
        cmd = ctrl.step(Observation(rec.t, ground, rec.pose, tuple(rec.inputs[n] for n in names)))
        if (cmd.state != rec.state or cmd.fired != rec.fired or abs(cmd.v - rec.v) > tolerance
                or abs(cmd.w - rec.w) > tolerance):
            out.append(Difference(k, rec.t, rec, cmd.state, cmd.fired, cmd.v, cmd.w))
    return out


def describe(diff: Difference, spec_new, spec_old=None) -> str:
    """One line per side: the state, the transition that fired and its guard, and the command."""
    def guard(spec, label):
        if not label or spec is None:
            return ""
        for tr in spec.all_transitions():
            if tr.label == label:
                return f" when {E.to_text(tr.guard)}"
        return ""
    r = diff.recorded
    return (f"tick {diff.tick} (t={diff.t:.2f} s)\n"
            f"  recorded: {r.state:<14} fired {r.fired or '-'}{guard(spec_old, r.fired)}  v={r.v:.4g} w={r.w:.4g}\n"
            f"  replayed: {diff.state:<14} fired {diff.fired or '-'}{guard(spec_new, diff.fired)}  "
            f"v={diff.v:.4g} w={diff.w:.4g}")


__all__ = ["Difference", "replay", "describe"]
