"""Where square_track and lost_robot recover: start poses swept over the track and the floor near it.

    python benchmarks/recovery_envelope.py --starts 2000 --out docs/recovery.md [--track square]

"Recovers" is the property of tests/sim/test_prop_sim.py: the robot's centre back on the track within
60 s, and never more than 10 s with both sensors on the floor after that. Starts are drawn from a
seeded numpy Generator (seed 2026): uniformly over the band within 10 cm of the track, any heading.
"""
from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

from docfile import write_keeping_hand_written  # noqa: E402


def classify(track, x, y):
    from sim.judge.places import band_distance, where_is
    where = where_is(track, x, y)
    if where == "on the track":
        return where
    return where + (", 0-5 cm" if band_distance(track, x, y) <= 0.05 else ", 5-10 cm")


def one(args):
    machine, start, seed, track = args
    sys.path.insert(0, ROOT)
    from tests.sim.test_prop_sim import recovery
    back, longest = recovery(os.path.join(ROOT, "machines", machine), start, seed, track=track)
    return back <= 60.0 and longest <= 10.0


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--starts", type=int, default=2000)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--track", default="square", help="any track (default square)")
    ap.add_argument("--out", default="recovery.md",
                    help="where to write the table (default ./recovery.md; docs/recovery.md was made with --out)")
    args = ap.parse_args(argv)
    from sim.judge.places import sample_starts
    from sim.world.track import load_track
    track = load_track(args.track)
    starts = sample_starts(track, "near_track", "any", args.starts, np.random.default_rng(2026), near=0.10)
    groups = [classify(track, x, y) for x, y, _ in starts]
    lines = ["# Recovery envelope", "",
             f"`python benchmarks/recovery_envelope.py --starts {args.starts}"
             + (f" --track {args.track}" if args.track != "square" else "")
             + f"`: {args.starts} start poses on track {track.name} or within "
             "10 cm of the track (seeded), any heading, Enki-like robot. Recovered = the robot's centre back on "
             "the track within 60 s, then never more than 10 s with both sensors on the floor.", "",
             "| where the robot starts | starts | square_track recovers | lost_robot recovers |", "|---|---|---|---|"]
    from sim.engine.workers import pool_map
    res = {}
    for m in ("square_track.yaml", "lost_robot.yaml"):
        res[m] = []
        pool_map(one, [(m, s, i, args.track) for i, s in enumerate(starts)], args.jobs, res[m].append, chunksize=20)
    for g in sorted(set(groups)):
        idx = [i for i, gg in enumerate(groups) if gg == g]
        cells = [f"{100 * np.mean([res[m][i] for i in idx]):.2f} %" for m in res]
        lines.append(f"| {g} | {len(idx)} | {cells[0]} | {cells[1]} |")
    tot = [f"{100 * np.mean(res[m]):.2f} % ({sum(res[m])}/{len(starts)})" for m in res]
    lines.append(f"| all | {len(starts)} | {tot[0]} | {tot[1]} |")
    fails = {m: [starts[i] for i, ok in enumerate(res[m]) if not ok] for m in res}
    lines += ["", f"lost_robot failed from {len(fails['lost_robot.yaml'])} starts"
              + (": " + "; ".join(f"({x:.3f}, {y:.3f}, {math.degrees(a):.0f}°)" for x, y, a in fails['lost_robot.yaml'][:10])
                 if fails['lost_robot.yaml'] else "") + ".", ""]
    text = "\n".join(lines) + "\n"
    print(text)
    # what was found by hand about a table's changes follows a marker line, and a new table keeps it
    write_keeping_hand_written(args.out, text, "recovery_envelope.py")


if __name__ == "__main__":
    main()
