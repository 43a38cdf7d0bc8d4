"""The default (thymio2) and Enki-exact (thymio2_enki) profiles against real Enki on every stress row: docs/fidelity.md.

    python benchmarks/enki_fidelity.py --runs 40 --laps 10 --out docs/fidelity.md

Needs Debian's python3-enki2. Each row runs the same machine, seeds 1..RUNS and starts in both
worlds; the lane cases run on enki_square (the report's square in colours Enki can read).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from docfile import write_keeping_hand_written  # noqa: E402
from sim.engine.enki import available, import_pyenki, INSTALL  # noqa: E402
from sim.studies import proximity_fidelity  # noqa: E402
from sim.studies.fidelity import CHECKED, compare, table  # noqa: E402
from sim.studies.stress_cases import AS_WRITTEN, BEYOND, FIDELITY, REPORT, sweeps  # noqa: E402


# issue 30's measurements behind the default profile's delay and the hairpin row (2026-12-18), each
# through sim.studies.fidelity.compare with the same seeds in every world; the variants are the
# shipped profiles with one line changed
ISSUE_30 = """## The default profile, and tight curves (issue 30)

**The default's actuation delay.** Until issue 30 `thymio2` applied a command at once. On the two
rows where the worlds differ most, 150 runs x 10 laps, seeds 1..150:

| row | `thymio2` (one step of delay) | `thymio2` without it | `thymio2_enki` | Enki |
|---|---|---|---|---|
| square_track, exit 0.075 m/s | 78.9 % (-1.3 +- 2.1) | 86.9 % (+6.6 +- 1.9) | 79.1 % (-1.1 +- 2.1) | 80.3 % |
| square_track, exit 0.1 m/s | 42.7 % (-3.9 +- 2.2) | 53.3 % (+6.7 +- 2.2) | 48.2 % (+1.6 +- 2.3) | 46.6 % |

Without the delay the default was the optimistic profile, more than 5 points above Enki on both; with
it, it is within 5 on both, as the exact profile is. The delay is Enki's (a new wheel target acts
from the next 10 ms physics step on), so `thymio2` has it and stays the default (docs/stress.md says
why the exact profile cannot be the default).

**The hairpin.** line_follower on sim/tracks/hairpin.yaml (a 3 cm line with a 5 cm and a 6 cm
half-circle), judged at the nose. The exact profile agrees with Enki there: 29.5 % against 31.1 %
(150 runs x 5 laps, -1.6 +- 2.4), and judged at the axle (the same track with `judged_at: axle`,
60 runs x 5 laps) 13.3 % against 13.0 %. The gap issue 30 reported (Enki 10 %, this profile 28 %,
10 runs x 5 laps on a track with one 5 cm arc, judged at the axle) is not there on this track at 60
to 150 runs; the code before the footprint read between pixel centres gives the same numbers, as that
read does not change Enki's grid. What matters at these curvatures is the actuation delay: 60 runs
x 10 laps,

| profile | good laps | difference from Enki (30.5 %) |
|---|---|---|
| `thymio2_enki` | 29.3 % | -1.2 +- 2.4 |
| `thymio2_enki` without its actuation delay | 13.5 % | -17.0 +- 2.1 |
| `thymio2` (linear footprint, the delay) | 11.7 % | -18.8 +- 2.1 |
| `thymio2` without the delay | 5.0 % | -25.5 +- 1.9 |
| `thymio2` with a footprint sigma of 0.17 cm, the delay | 15.5 % | -15.0 +- 2.1 |

So the default profile is pessimistic on tight line curves, by about 19 points, and the cause is its
sensor: both profiles have the same delay, and what differs is a linear blur against Enki's sigmoid over
its grid. The blur's width is not it (a blur sharp enough to match the sigmoid's slope at the edge
closes a fifth of the gap). Enki's sigmoid cannot read the report's floor (1023), so it cannot simply
become the default's; a response that keeps painted colours as painted and has Enki's shape is left open. It is not a stress row, and the stress rows' lines (the oval, the figure-8) agree;
CI keeps the hairpin under `thymio2` as an expected failure, so a change that closes the gap is
seen. For a line follower on tight curves use `--robot thymio2_enki`, on a track in Enki's colours."""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--laps", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="fidelity.md")
    args = ap.parse_args(argv)
    if not available():
        print(INSTALL, file=sys.stderr)
        return 2
    # the lap rows: a case run for a time (the explorer's arena) has its own test (tests/sim/test_obstacles.py)
    keys = ([c.key for c in REPORT + BEYOND + AS_WRITTEN if c.run_for is None]
            + [c.key for c in sweeps() if c.group == "sweep_exit"] + [c.key for c in FIDELITY])
    t0 = time.time()
    rows = compare(args.runs, args.laps, args.jobs, rows=tuple(keys), profiles=("enki", "exact"))
    text = "\n".join([
        "# The robot profiles against real Enki", "",
        f"Produced by `python benchmarks/enki_fidelity.py --runs {args.runs} --laps {args.laps} --out {args.out}` "
        f"on {time.strftime('%Y-%m-%d')} in {time.time() - t0:.0f} s.", "",
        "Every stress case, run with the same machine, seeds 1..N and starts in Enki itself (`--sim enki`,",
        "Debian's python3-enki2) and in this simulator under two profiles: `thymio2`, the default (a linear",
        "Gaussian footprint, one physics step of actuation delay), and `thymio2_enki`, Enki exactly",
        "(sim/physics/enki_sensor.py's grid and response, the same delay). In Enki and under `thymio2_enki`",
        "the lane cases run on `enki_square`, the report's square painted in colours Enki reads (blue 800,",
        "red 650, floor 938), with the machines given those colours; under `thymio2` they run on the",
        "report's own square, as `thymio-fsm stress` runs them. Each cell is the good-lap fraction over all",
        "laps asked for (a run that stops early counts its missing laps as bad). The standard error is that",
        "of the difference from Enki and treats each run's fraction as one sample.",
        f"CI checks the rows {', '.join(CHECKED)} within 5 points under `thymio2_enki`, and the same rows but",
        "the hairpin under `thymio2` (tests/sim/test_fidelity.py), with 150 runs on the fast exits and the hairpin,",
        "where a run's fraction varies from run to run: at the runs of this table their standard error is about",
        "5 points, so differences of 5 to 8 points here are within noise (see below for 150 runs).", "",
        table(rows), "",
        "Both worlds have walls at the track raster's border (this simulator's `--walls`): it matters only",
        "to the runs that start outside the square, and there the body's collision is resolved differently",
        "(here the body is moved back once per control tick; Enki resolves it in its physics step).", "",
        ISSUE_30, "",
        proximity_fidelity.section(import_pyenki())])
    # the sections measured by their own tests (the explorer's runs, the raster's resolution) follow
    # a marker line, and a new table keeps them
    text = write_keeping_hand_written(args.out, text, "enki_fidelity.py")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
