"""The robot profiles against real Enki: the same machines, seeds and starts in both worlds.

Issue 14's check: on the rows where the two worlds can disagree (the baseline, no adjustment and
the fast exits), the good-lap fractions of ``thymio2_enki`` in this simulator and of
``--sim enki`` agree within a tolerance, with the standard error of their difference stated.
Issue 30 adds the hairpin's tight curves to those rows, and holds the default profile, ``thymio2``,
to the same tolerance.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

# the rows CI checks: where the two worlds can disagree (stress case keys, sim/studies/stress_cases.py)
CHECKED = ("baseline", "no_adjust", "sweep_exit_0.05", "sweep_exit_0.075", "sweep_exit_0.1", "line_hairpin")


@dataclass(frozen=True)
class Task:
    world: str  # "kinematic" or "enki"
    case: str  # a stress case key
    seed: int
    laps: int
    profile: str = "exact"  # the stress profile (sim/studies/stress.py PROFILES) a kinematic run uses


def run_one(task: Task) -> list[bool]:
    """One run of a stress case, in this simulator under a stress profile or in Enki: its laps' flags.

    Enki runs as the exact profile's world: the report's square in colours Enki reads. A kinematic
    run under another profile gets that profile's track and colours, as the stress table runs it."""
    from sim.studies.stress import (CASES, GIVE_UP_AFTER, LAP_TIME_BUDGET, _controller, _world, case_colours,
                                    case_start, case_track)
    case = CASES[task.case]
    profile = "exact" if task.world == "enki" else task.profile
    # the track (its raster and Enki grid images) and the profile, built once per worker
    track, robot = _world(profile, case_track(case, "square", profile))
    ctrl = _controller(case, case_colours(case, "square", profile))
    from sim.engine.run import SimConfig
    if task.world == "enki":  # with upstream's fixed proximity sensor (Debian's holds stale readings)
        from sim.engine.enki import simulate_enki
        simulate = functools.partial(simulate_enki, proximity="fixed")
    else:
        from sim.engine.run import simulate
    start = case_start(case, track, task.seed) if case.starts else None
    # Enki's world has walls at the texture's border: here too, so that a robot lost outside the
    # square meets the same world in both
    config = SimConfig(walls=task.world != "enki")
    run = simulate(ctrl, track, robot, seed=task.seed, start=start, laps=task.laps, config=config,
                   max_time=task.laps * LAP_TIME_BUDGET + GIVE_UP_AFTER, give_up_after=GIVE_UP_AFTER)
    return [lap.good for lap in run.laps] + [False] * (task.laps - len(run.laps))


def compare(seeds, laps: int, jobs: int = 1, rows=CHECKED, profiles=("exact",)) -> list[dict]:
    """Per row: good fraction in Enki and under each profile here, each difference and its standard error.

    ``seeds``: runs per row, or {row: runs} (rows whose runs all end alike need few; the fast exits,
    where a run's fraction varies, need many for a small standard error). The standard error treats
    each run's good fraction as one sample (laps of one run are not independent), so it is
    sqrt(var_a / n + var_b / n) over the runs' fractions. Enki runs once for every profile.
    A row's ``kinematic``, ``difference`` and ``se`` are the first profile's; ``by_profile`` has each.
    """
    from sim.engine.workers import pool_map
    runs = {key: seeds[key] if isinstance(seeds, dict) else seeds for key in rows}
    worlds = [("kinematic", p) for p in profiles] + [("enki", "exact")]
    tasks = [Task(world, key, seed, laps, profile) for key in rows for world, profile in worlds
             for seed in range(1, runs[key] + 1)]
    results = []
    pool_map(run_one, tasks, jobs, results.append, chunksize=4)
    out, k = [], 0
    for name in rows:
        n = runs[name]
        per = []
        for _ in worlds:
            per.append(np.array([sum(r) / laps for r in results[k:k + n]]))
            k += n
        b = per[-1]
        by = {}
        for p, a in zip(profiles, per):
            se = math.sqrt(a.var(ddof=1) / n + b.var(ddof=1) / n) if n > 1 else math.nan
            by[p] = {"kinematic": float(a.mean()), "difference": float(a.mean() - b.mean()), "se": se}
        out.append({"row": name, **by[profiles[0]], "enki": float(b.mean()), "runs": n, "laps": laps,
                    "by_profile": by})
    return out


def table(rows: list[dict]) -> str:
    """The rows as a Markdown table: each profile's fraction, its difference from Enki and that difference's
    standard error, then Enki's."""
    from sim.studies.stress import CASES, PROFILES
    profiles = list(rows[0]["by_profile"]) if rows else ["exact"]
    head = "| stress case | " + " | ".join(f"`{PROFILES[p]}` here | difference | standard error" for p in profiles)
    lines = [head + " | Enki | runs x laps |", "|---|" + "---|---|---|" * len(profiles) + "---|---|"]
    for r in rows:
        cells = " | ".join(f"{100 * c['kinematic']:.1f} % | {100 * c['difference']:+.1f} | {100 * c['se']:.1f}"
                           for c in (r["by_profile"][p] for p in profiles))
        lines.append(f"| {CASES[r['row']].title} | {cells} | {100 * r['enki']:.1f} % | {r['runs']} x {r['laps']} |")
    return "\n".join(lines)


__all__ = ["CHECKED", "compare", "table", "run_one", "Task"]
