"""Issues 14 and 30's fidelity check: the profiles here and real Enki agree on the rows where they can differ.

Six rows (baseline, no_adjust, exit 0.05, 0.075 and 0.1 m/s on enki_square, line_follower on the
hairpin's 5 and 6 cm arcs), under thymio2_enki (Enki exactly) and thymio2 (the default), the same
machine, seeds 1..RUNS[row] and start in both worlds. Each run's good fraction over LAPS laps is one
sample, so the standard error of a row's difference is sqrt(var_here / n + var_enki / n); the table
printed gives it per row (about 2 points on the fast exits and the hairpin, near 0 on the slow rows,
where both worlds lap cleanly or fail at once). A row agrees when it is within 5 points.
Run with ``python -m pytest -m fidelity``; CI runs it after the default tests.
"""
from __future__ import annotations

import pytest

from sim.studies.fidelity import compare, table
from sim.studies.stress_cases import FIDELITY

pytestmark = pytest.mark.fidelity
LAPS = 10
# runs per row: the slow rows end alike in every run (their standard error is near 0); the fast
# exits and the hairpin vary from run to run, and 150 runs bring their standard error to about 2
# points, so a 5-point gap would be 2.5 standard errors (measured: exit 0.075 at 200 runs, +0.1 +- 1.8)
RUNS = {"baseline": 20, "no_adjust": 20, "sweep_exit_0.05": 20, "sweep_exit_0.075": 150, "sweep_exit_0.1": 150,
        "line_hairpin": 150}
STRESS_ROWS = [k for k in RUNS if k not in {c.key for c in FIDELITY}]


@pytest.fixture(scope="module")
def rows():
    from sim.engine.enki import EnkiMissing, import_pyenki
    try:
        import_pyenki()
    except EnkiMissing as exc:
        pytest.skip(str(exc))
    out = {r["row"]: r for r in compare(RUNS, LAPS, jobs=2, profiles=("exact", "enki"))}
    print("\n" + table(list(out.values())))
    return out


@pytest.mark.parametrize("row", list(RUNS))
def test_the_exact_profile_agrees_with_enki(rows, row):
    cell = rows[row]["by_profile"]["exact"]
    assert abs(cell["difference"]) <= 0.05, table([rows[row]])


@pytest.mark.parametrize("row", STRESS_ROWS)
def test_the_default_profile_agrees_with_enki_on_the_stress_rows(rows, row):
    # issue 30, item 4: thymio2 with Enki's one-step actuation delay (without it, +6.6 and +6.7
    # points on the fast exits at 150 runs: docs/fidelity.md)
    cell = rows[row]["by_profile"]["enki"]
    assert abs(cell["difference"]) <= 0.05, table([rows[row]])


@pytest.mark.xfail(strict=True, reason="thymio2's linear footprint follows a 5 cm arc worse than Enki's sigmoid "
                   "sensor: 11.7 % of good laps against Enki's 30.5 % (60 runs x 10 laps, docs/fidelity.md)")
def test_the_default_profile_agrees_with_enki_on_the_hairpin(rows):
    cell = rows["line_hairpin"]["by_profile"]["enki"]
    assert abs(cell["difference"]) <= 0.05, table([rows["line_hairpin"]])
