"""The Enki-exact profile against real Enki: the same machines, seeds and starts in both worlds.

Issue 14's check: on the rows where the two worlds can disagree (the baseline, no adjustment and
the fast exits), the good-lap fractions of ``thymio2_enki`` in this simulator and of
``--sim enki`` agree within a tolerance, with the standard error of their difference stated.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

# the rows CI checks: where the two worlds can disagree (stress case keys, sim/studies/stress_cases.py)
CHECKED = ("baseline", "no_adjust", "sweep_exit_0.05", "sweep_exit_0.075", "sweep_exit_0.1")


@dataclass(frozen=True)
class Task:
    world: str  # "kinematic" or "enki"
    case: str  # a stress case key
    seed: int
    laps: int


@functools.lru_cache(maxsize=None)
def _world(track: str):
    """The track (its raster and Enki grid images) and the profile, built once per worker."""
    from sim.world.robot import load_robot
    from sim.world.track import load_track
    return load_track(track), load_robot("thymio2_enki")


def run_one(task: Task) -> list[bool]:
    """One run of a stress case with the exact profile, in this simulator or in Enki: its laps' flags."""
    from sim.studies.stress import CASES, GIVE_UP_AFTER, LAP_TIME_BUDGET, _controller, case_colours, case_start, case_track
    case = CASES[task.case]
    track, robot = _world(case_track(case, "square", "exact"))
    # the report's square in colours Enki reads, as the stress table's exact profile runs it
    ctrl = _controller(case, case_colours(case, "square", "exact"))
    from sim.engine.run import SimConfig
    if task.world == "enki":  # with upstream's fixed proximity sensor (Debian's holds stale readings)
        import functools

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


def compare(seeds, laps: int, jobs: int = 1, rows=CHECKED) -> list[dict]:
    """Per row: good fraction in each world, their difference and its standard error.

    ``seeds``: runs per row, or {row: runs} (rows whose runs all end alike need few; the fast exits,
    where a run's fraction varies, need many for a small standard error). The standard error treats
    each run's good fraction as one sample (laps of one run are not independent), so it is
    sqrt(var_a / n + var_b / n) over the runs' fractions.
    """
    from sim.engine.workers import pool_map
    runs = {key: seeds[key] if isinstance(seeds, dict) else seeds for key in rows}
    tasks = [Task(world, key, seed, laps) for key in rows for world in ("kinematic", "enki")
             for seed in range(1, runs[key] + 1)]
    results = []
    pool_map(run_one, tasks, jobs, results.append, chunksize=4)
    out, k = [], 0
    for name in rows:
        n = runs[name]
        per = {}
        for world in ("kinematic", "enki"):
            per[world] = np.array([sum(r) / laps for r in results[k:k + n]])
            k += n
        a, b = per["kinematic"], per["enki"]
        se = math.sqrt(a.var(ddof=1) / n + b.var(ddof=1) / n) if n > 1 else math.nan
        out.append({"row": name, "kinematic": float(a.mean()), "enki": float(b.mean()),
                    "difference": float(a.mean() - b.mean()), "se": se, "runs": n, "laps": laps})
    return out


def table(rows: list[dict]) -> str:
    from sim.studies.stress import CASES
    lines = ["| stress case | thymio2_enki here | Enki | difference | standard error | runs x laps |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {CASES[r['row']].title} | {100 * r['kinematic']:.1f} % | {100 * r['enki']:.1f} % | "
                     f"{100 * r['difference']:+.1f} | {100 * r['se']:.1f} | {r['runs']} x {r['laps']} |")
    return "\n".join(lines)


__all__ = ["CHECKED", "compare", "table", "run_one", "Task"]
