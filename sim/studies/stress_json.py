"""A stress run's saved results (DIR/stress.json), read back and checked for ``stress --replot``:
every profile, case and field the report renders, of its kind, or a located error that says so."""
from __future__ import annotations

import os

from thymio_fsm.toolkit import read_json

MAX_BYTES = 64 * 2**20  # a stress run's stress.json is a few hundred KiB


def read_stress_json(path: str) -> dict:
    """The measurements a stress run saved, checked enough to re-render them."""
    from thymio_fsm.errors import DefinitionError, Location, Problem

    def fail(message):
        raise DefinitionError([Problem(Location(path, 1, 1), message)])
    if not os.path.exists(path):
        fail("no stress.json here: run 'thymio-fsm stress' with this --out first, then --replot re-renders it")
    saved = read_json(path, fail, MAX_BYTES, unreadable="cannot read stress.json: it {why}",
                      too_big="stress.json is over {limit} KiB; a stress run writes a few hundred KiB",
                      not_json="not the JSON a stress run writes: {error}")
    need = {"runs": int, "laps": int, "jobs": int, "wall_s": (int, float), "results": dict}
    if not isinstance(saved, dict):
        fail("not the JSON a stress run writes: expected an object")
    for key, kind in need.items():
        if not isinstance(saved.get(key), kind):
            fail(f"key {key!r} is missing or not a {getattr(kind, '__name__', 'number')}: this is not a stress run's "
                 "stress.json (run 'thymio-fsm stress' again)")
    from sim.studies.stress import PROFILES
    from sim.studies.stress_cases import ALL
    for profile, cases in saved["results"].items():
        run = saved.get("cases") if isinstance(saved.get("cases"), list) else [c.key for c in ALL]
        missing = [k for k in run if k not in cases] if isinstance(cases, dict) else ["all"]
        if missing:
            fail(f"profile {profile!r} lacks case {missing[0]!r}: made by another version; run 'thymio-fsm stress' "
                 "again")
        for key, result in cases.items():
            bad = _result_problem(result)
            if bad:
                fail(f"profile {profile!r}, case {key!r}: {bad}; this is not what a stress run writes (run "
                     "'thymio-fsm stress' again)")
    absent = [p for p in PROFILES if p not in saved["results"]]
    if absent:
        fail(f"results lack profile {absent[0]!r} (a stress run has {', '.join(PROFILES)}): made by another version "
             "or cut; run 'thymio-fsm stress' again")
    return saved


_NUM, _OPT = (int, float), (int, float, type(None))
_RESULT = {"case": str, "estimate": _NUM, "low": _NUM, "high": _NUM, "detail": str, "runs": int,
           "before_first_bad": list, "laps": int, "good_laps": int, "pass": bool, "sim_time_s": _NUM,
           "sim_time_max_s": _NUM, "overshoot_mean_deg": _OPT, "overshoot_max_deg": _OPT,
           "overshoot_true_mean_deg": _OPT, "overshoot_true_sd_deg": _OPT, "overshoot_true_under": _OPT,
           "exit_error_mean_deg": _OPT, "exit_error_p90_deg": _OPT}


def _result_problem(result) -> str | None:
    """What is wrong with one case's saved result, or None: the fields the report renders, of their kinds."""
    import math
    if not isinstance(result, dict):
        return "a result is not an object"
    for key, kind in _RESULT.items():
        value = result.get(key)
        if key not in result or not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            return f"field {key!r} is missing or of the wrong kind"
        if isinstance(value, float) and not math.isfinite(value):
            return f"field {key!r} is not finite"
    if not (0 <= result["good_laps"] <= result["laps"] and result["runs"] >= 1
            and len(result["before_first_bad"]) == result["runs"]
            and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in result["before_first_bad"])):
        return "its counts do not add up (good laps, laps, runs)"
    return None


__all__ = ["read_stress_json"]
