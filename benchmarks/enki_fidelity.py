"""The Enki-exact profile (thymio2_enki) against real Enki on every stress row: docs/fidelity.md.

    python benchmarks/enki_fidelity.py --runs 40 --laps 10 --out docs/fidelity.md

Needs Debian's python3-enki2. Each row runs the same machine, seeds 1..RUNS and starts in both
worlds; the lane cases run on enki_square (the report's square in colours Enki can read).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim.engine.enki import available, import_pyenki, INSTALL  # noqa: E402
from sim.studies import proximity_fidelity  # noqa: E402
from sim.studies.fidelity import CHECKED, compare, table  # noqa: E402
from sim.studies.stress_cases import BEYOND, REPORT, sweeps  # noqa: E402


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
    keys = [c.key for c in REPORT + BEYOND if c.run_for is None] + [c.key for c in sweeps() if c.group == "sweep_exit"]
    t0 = time.time()
    rows = compare(args.runs, args.laps, args.jobs, rows=tuple(keys))
    text = "\n".join([
        "# The Enki-exact profile against real Enki", "",
        f"Produced by `python benchmarks/enki_fidelity.py --runs {args.runs} --laps {args.laps} --out {args.out}` "
        f"on {time.strftime('%Y-%m-%d')} in {time.time() - t0:.0f} s.", "",
        "Every stress case, run with the same machine, seeds 1..N and starts in this simulator with the",
        "`thymio2_enki` profile (sim/physics/enki_sensor.py, one physics step of actuation delay) and in Enki",
        "itself (`--sim enki`, Debian's python3-enki2). The lane cases run on `enki_square`, the report's",
        "square painted in colours Enki reads (blue 800, red 650, floor 938), with the machines given those",
        "colours. Each cell is the good-lap fraction over all laps asked for (a run that stops early counts",
        "its missing laps as bad). The standard error treats each run's fraction as one sample.",
        f"CI checks the rows {', '.join(CHECKED)} within 5 points (tests/sim/test_fidelity.py), with 150",
        "runs on the fast exits, where a run's fraction varies from run to run: at the runs of this table their",
        "standard error is about 5 points, so their differences here are within noise.", "",
        table(rows), "",
        "Both worlds have walls at the track raster's border (this simulator's `--walls`): it matters only",
        "to the runs that start outside the square, and there the body's collision is resolved differently",
        "(here the body is moved back once per control tick; Enki resolves it in its physics step).", "",
        proximity_fidelity.section(import_pyenki())])
    Path(args.out).write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
