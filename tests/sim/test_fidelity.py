"""Issue 14's fidelity check: thymio2_enki here and real Enki agree on the rows where they can differ.

Five rows (baseline, no_adjust, exit 0.05, 0.075 and 0.1 m/s) on enki_square, the same machine,
seeds 1..RUNS[row] and start in both worlds. Each run's good fraction over LAPS laps is one sample,
so the standard error of a row's difference is sqrt(var_here / n + var_enki / n); the table
printed gives it per row (about 2 points on the fast exits, near 0 on the slow rows, where both
worlds lap cleanly or fail at once). Each row must agree within 5 points.
Run with ``python -m pytest -m fidelity``; CI runs it after the default tests.
"""
from __future__ import annotations

import pytest

from sim.studies.fidelity import compare, table

LAPS = 10
# runs per row: the slow rows end alike in every run (their standard error is near 0); the fast
# exits vary from run to run, and 150 runs bring their standard error to about 2 points, so a
# 5-point gap would be 2.5 standard errors (measured: exit 0.075 at 200 runs, +0.1 +- 1.8)
RUNS = {"baseline": 20, "no_adjust": 20, "sweep_exit_0.05": 20, "sweep_exit_0.075": 150, "sweep_exit_0.1": 150}


@pytest.mark.fidelity
def test_the_exact_profile_agrees_with_enki():
    from sim.engine.enki import EnkiMissing, import_pyenki
    try:
        import_pyenki()
    except EnkiMissing as exc:
        pytest.skip(str(exc))
    rows = compare(RUNS, LAPS, jobs=2)
    print("\n" + table(rows))
    for r in rows:
        assert abs(r["difference"]) <= 0.05, f"{r['row']}: {table([r])}"
