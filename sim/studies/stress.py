"""``thymio-fsm stress``: every case over R seeds, under both sensor profiles, in J processes."""
from __future__ import annotations

import math
import os

import numpy as np

from sim.studies.stress_cases import ALL, FIDELITY, Case, starts_on
from sim.judge.metrics import corner_events, exit_error_deg, overshoot_deg
from sim.engine.workers import pool_map
from sim.world.files import SIM_DIR

MACHINES_DIR = os.path.join(os.path.dirname(SIM_DIR), "machines")
# The sensor profiles stress.md puts side by side (see sim/robots/):
PROFILES = {
    "report": "thymio2_point",  # as the report ran it in CoppeliaSim: point sensors, no reading noise
    "enki": "thymio2",          # Enki-like: Gaussian footprint, reading noise sigma 10
    "exact": "thymio2_enki",    # Enki's own sensor and actuation (sim/physics/enki_sensor.py), checked against Enki
}
# Enki's sensor reads 60..944 only, so the report's floor (1023) cannot be painted for it: the exact
# profile runs the lane cases on the report's square in colours it reads, and the machines get them
EXACT_SQUARE, EXACT_COLOURS = "enki_square", {"blue": 800, "red": 650, "floor": 938}
LAP_TIME_BUDGET = 150.0  # simulated s per lap before a run is cut off (a slow-exit lap takes ~75 s)
LAP_TIME_PER_METRE = 30.0  # ...or this per metre of a longer track's lap (square_box's 6 m lap round a box: ~175 s)
GIVE_UP_AFTER = 400.0  # no lap for this long: the robot is lost, stop the run


# ---------------------------------------------------------------- one run (in a worker)
_CACHE: dict = {}


def _track(name: str):
    """A track, loaded (and its raster painted) once per worker."""
    from sim.world.track import load_track
    if ("track", name) not in _CACHE:
        _CACHE[("track", name)] = load_track(name)
    return _CACHE[("track", name)]


def _world(profile: str, track: str):
    from sim.world.robot import load_robot
    key = ("robot", profile)
    if key not in _CACHE:
        _CACHE[key] = load_robot(PROFILES[profile])
    return _track(track), _CACHE[key]


def case_track(case: Case, lane_track: str, profile: str = "report") -> str:
    """The track a case runs on: the lane cases on the chosen lane track, the others on their own."""
    if case.track != "square":
        return case.track
    return EXACT_SQUARE if profile == "exact" and lane_track == "square" else lane_track


def case_colours(case: Case, lane_track: str, profile: str, sets=None) -> dict:
    """The overrides a case's machine gets under a profile, before the case's own: the user's
    ``--set`` (on the lane cases, which follow ``--track``), then the colours the profile's sensor reads where the machine would misread the
    painted ones. Enki's sensor reads 60..944 only, so a floor painted 1023 reads ~944 through
    it: the exact profile's machines are given that reading (on the report's square, the square
    painted in colours it reads, EXACT_SQUARE)."""
    base = dict(sets or {}) if case.track == "square" else {}  # --set, like --track, is for the lane cases
    if profile == "exact" and case.track == "square" and lane_track == "square":
        return {**base, **EXACT_COLOURS}
    from sim.judge.floorcheck import read_as
    track, robot = _world(profile, case_track(case, lane_track, profile))
    spec = _spec(case.machine, base)
    for name, painted in track.colours.items():
        seen = read_as(robot, painted)
        if seen != painted and name in spec.colours and spec.classify(seen) != name:
            base[name] = seen
    return base


def _variant(machine: str) -> dict:
    from sim.studies.stress_cases import variant_params
    key = ("variant", machine)
    if key not in _CACHE:
        # a user's machine (an absolute path, stress_cases.for_machine) has its params in its overrides
        _CACHE[key] = (variant_params(machine, MACHINES_DIR) if not os.path.isabs(machine) else None) or {}
    return _CACHE[key]


def _spec(machine: str, sets: dict):
    import thymio_fsm
    key = ("spec", machine, tuple(sorted(sets.items())))
    if key not in _CACHE:
        _CACHE[key] = thymio_fsm.load_spec(os.path.join(MACHINES_DIR, machine), overrides=sets)
    return _CACHE[key]


def case_start(case: Case, track, index: int):
    """Run ``index``'s start pose: the track's own, or one of the case's starts (drawn once per track)."""
    if not case.starts:
        return track.start
    key = ("starts", track.name, case.starts)
    if key not in _CACHE:
        _CACHE[key] = starts_on(track, case.starts)
    pool = _CACHE[key]
    return pool[index % len(pool)]


def _controller(case: Case, colours: dict):
    import thymio_fsm
    overrides = {**colours, **case.overrides}
    key = ("ctrl", case.machine, tuple(sorted(overrides.items())))
    if key not in _CACHE:
        _CACHE[key] = thymio_fsm.load(os.path.join(MACHINES_DIR, case.machine), overrides=overrides)
    return _CACHE[key]


def corner_stats(trace, turn_angle: float, spec) -> dict:
    """The two effects that decide most rows, measured on a run's corners (found by the state tags).

    ``overshoot``: how far each turn went past its angle (odometry), degrees.
    ``exit_error``: the true heading error when the robot leaves the corner for the lane, degrees.
    """
    events = corner_events(spec)
    over, over_true, err = [], [], []
    start = None
    for i, f in enumerate(trace.fired):
        if f is None:
            continue
        begins, ends, exits = events[f]
        if begins:
            start = i
        elif ends and start is not None:
            over.append(overshoot_deg(trace.odom[i, 2] - trace.odom[start, 2], turn_angle))
            over_true.append(overshoot_deg(trace.yaw[i] - trace.yaw[start], turn_angle))
            start = None
        if exits:
            err.append(exit_error_deg(trace.yaw[i]))
    return {"overshoot": over, "overshoot_true": over_true, "exit_error": err}


def run_task(task) -> dict:
    profile, case, index, laps, lane_track, world, sets = task
    if world == "enki":
        from sim.engine.enki import simulate_enki as simulate
    else:
        from sim.engine.run import simulate
    track, robot = _world(profile, case_track(case, lane_track, profile))
    ctrl = _controller(case, case_colours(case, lane_track, profile, dict(sets)))
    start = case_start(case, track, index) if case.starts else None
    run = simulate(ctrl, track, robot, seed=index, start=start, **run_length(case, laps))
    turn_angle = ctrl.spec.params["turn_angle"].value if "turn_angle" in ctrl.spec.params else math.pi / 2
    out = {"profile": profile, "case": case.key, "index": index, "start": start,
           "good": [lap.good for lap in run.laps], "sim_time": run.summary["sim_time_s"],
           **corner_stats(run.trace, turn_angle, ctrl.spec)}
    if "collisions" in run.summary:  # a track with obstacles
        out["collisions"] = int(run.summary["collisions"])
    return out


CASES = {c.key: c for c in ALL + FIDELITY}


def run_length(case: Case, laps: int) -> dict:
    """How long a case's run is: ``laps`` laps (cut off as LAP_TIME_BUDGET and GIVE_UP_AFTER say), or
    the case's own ``run_for`` seconds where it has no laps; with the case's walls."""
    from sim.engine.run import SimConfig
    if case.run_for is not None:
        return {"laps": None, "max_time": case.run_for, "config": SimConfig(walls=case.walls)}
    return {"laps": laps, "max_time": laps * lap_budget(case) + GIVE_UP_AFTER, "give_up_after": GIVE_UP_AFTER,
            "config": SimConfig(walls=case.walls)}


def lap_budget(case: Case) -> float:
    """Simulated seconds a lap of the case may take before its run is cut off: LAP_TIME_BUDGET, or
    LAP_TIME_PER_METRE of a longer track's centre-line (measured on the case's own track)."""
    key = ("lap_budget", case.track)
    if key not in _CACHE:
        track = _track(case.track)  # the one _world loads, not a second copy of its raster
        length = track.centreline.length if track.centreline is not None else 0.0
        _CACHE[key] = max(LAP_TIME_BUDGET, LAP_TIME_PER_METRE * length)
    return _CACHE[key]


def run_group(task) -> list[dict]:
    """Every run of every case that shares a machine file, as one batch: one robot per run."""
    import thymio_fsm

    from sim.engine.batch import simulate_batch
    profile, machine, track_name, members, laps, colours = task
    track, robot = _world(profile, track_name)
    spec = thymio_fsm.load_spec(os.path.join(MACHINES_DIR, machine), overrides=dict(colours))
    keys = sorted({k for case, _ in members for k in case.overrides})
    overrides = {k: [c.overrides.get(k, spec.params[k].value) for c, _ in members] for k in keys}
    starts = [case_start(c, track, i) for c, i in members]
    run = simulate_batch(spec, track, robot, seeds=[i for _, i in members], starts=starts, overrides=overrides,
                         **run_length(members[0][0], laps))
    return [{"profile": profile, "case": c.key, "index": i, "start": starts[r], "good": run.good[r],
             "sim_time": float(run.sim_time[r]), "overshoot": run.overshoot[r],
             "overshoot_true": run.overshoot_true[r], "exit_error": run.exit_error[r],
             **({"collisions": int(run.collisions[r])} if run.collisions is not None else {})}
            for r, (c, i) in enumerate(members)]


# ---------------------------------------------------------------- statistics
def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion (well behaved at 0 and 1)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    # exact at the ends (rounding left 1 - 1e-16 above 1.0 = k/n), and always around the estimate
    low = 0.0 if k == 0 else min(p, max(0.0, centre - half))
    high = 1.0 if k == n else max(p, min(1.0, centre + half))
    return low, high


def mean_interval(values) -> tuple[float, float, float]:
    """Mean and its 95 % t interval over runs."""
    from statistics import mean, stdev
    v = list(values)
    if not v:
        return (math.nan, math.nan, math.nan)
    m = mean(v)
    if len(v) < 2:
        return (m, m, m)
    t = {2: 12.71, 3: 4.30, 4: 3.18, 5: 2.78, 6: 2.57, 8: 2.36, 10: 2.26, 15: 2.14, 20: 2.09, 30: 2.05}
    tv = next((t[k] for k in sorted(t) if k >= len(v)), 1.96)
    h = tv * stdev(v) / math.sqrt(len(v))
    return (m, m - h, m + h)


def good_before_first_bad(flags) -> int:
    n = 0
    for g in flags:
        if not g:
            break
        n += 1
    return n


def measure(case: Case, results: list[dict]) -> dict:
    """The case's metric over its runs: estimate, 95 % interval, and what went into it."""
    runs = len(results)
    laps = sum(len(r["good"]) for r in results)
    good = sum(sum(r["good"]) for r in results)
    per_run = [good_before_first_bad(r["good"]) for r in results]
    if case.metric == "good_fraction":
        est = good / laps if laps else 0.0
        lo, hi = wilson(good, laps)
        detail = f"{good}/{laps} laps"
    elif case.metric == "good_before_first_bad":
        est, lo, hi = mean_interval(per_run)
        lo = max(0.0, lo)  # a count cannot be negative
        # report §IV: "no more than 6/7 good quality laps": its best runs, so the max is shown too
        detail = f"mean over {runs} runs of the good laps before the first bad one (best run {max(per_run, default=0)})"
    elif case.metric == "first_good_within_2":
        k = sum(1 for r in results if any(r["good"][:2]))
        est, (lo, hi) = k / runs, wilson(k, runs)
        detail = f"{k}/{runs} runs with a good lap among their first 2"
    elif case.metric == "runs_found":
        k = sum(1 for r in results if r["good"])
        est, (lo, hi) = k / runs, wilson(k, runs)
        detail = f"{k}/{runs} runs completed a lap"
    elif case.metric == "collision_free":
        k = sum(1 for r in results if r.get("collisions", 0) == 0)
        est, (lo, hi) = k / runs, wilson(k, runs)
        detail = f"{k}/{runs} runs without a collision"
    elif case.metric == "good_after_found":
        found = sum(1 for r in results if r["good"])
        g = sum(sum(r["good"][1:]) for r in results)
        n = sum(len(r["good"][1:]) for r in results)
        est = g / n if n and found == runs else 0.0
        lo, hi = wilson(g, n) if found == runs else (0.0, 0.0)
        detail = f"{found}/{runs} runs found the track; {g}/{n} later laps good"
    else:  # pragma: no cover - every built-in case names one of the metrics above
        raise AssertionError(f"unknown metric {case.metric!r}")
    collisions = None
    if any("collisions" in r for r in results):  # on a track with obstacles: how often one stopped a robot
        collisions = sum(r.get("collisions", 0) for r in results)
        detail += f"; {collisions} collision{'s' if collisions != 1 else ''}"
    over = [o for r in results for o in r["overshoot"]]
    over_true = [o for r in results for o in r["overshoot_true"]]
    err = [e for r in results for e in r["exit_error"]]
    return {"case": case.key, "estimate": est, "low": lo, "high": hi, "detail": detail, "runs": runs,
            "before_first_bad": per_run,
            "laps": laps, "good_laps": good, "pass": case.passes(est), "collisions": collisions,
            "overshoot_mean_deg": float(np.mean(over)) if over else None,
            "overshoot_max_deg": float(np.max(over)) if over else None,
            "overshoot_true_mean_deg": float(np.mean(over_true)) if over_true else None,
            "overshoot_true_sd_deg": float(np.std(over_true)) if over_true else None,
            # the sign split the report describes (§IV: "a little less or a little more")
            "overshoot_true_under": float(np.mean(np.asarray(over_true) < 0)) if over_true else None,
            "exit_error_mean_deg": float(np.mean(err)) if err else None,
            "exit_error_p90_deg": float(np.percentile(err, 90)) if err else None,
            "sim_time_s": sum(r["sim_time"] for r in results),
            "sim_time_max_s": max((r["sim_time"] for r in results), default=0.0)}


# ---------------------------------------------------------------- the whole table
def check_worlds(cases, lane_track: str, profiles=tuple(PROFILES), sets=None) -> list[str]:
    """Check every (machine, track) pair's floor before the runs start; return the warnings."""
    import thymio_fsm

    from sim.judge.floorcheck import check_floor
    warnings = []
    for case in cases:
        for profile in profiles:
            track, robot = _world(profile, case_track(case, lane_track, profile))
            overrides = {**case_colours(case, lane_track, profile, sets), **case.overrides}
            spec = thymio_fsm.load_spec(os.path.join(MACHINES_DIR, case.machine), overrides=overrides)
            # the params a case sets on purpose (Test 2's 100 deg turn) are not warned about
            deliberate = set(case.overrides) | set(_variant(case.machine))
            for w in check_floor(spec, track, robot, deliberate):
                if w not in warnings:
                    warnings.append(w)
    return warnings


def run_all(runs: int, laps: int, jobs: int = 1, cases=None, profiles=tuple(PROFILES), progress=True,
            batch: bool = True, track: str = "square", world: str = "kinematic", sets=None) -> dict:
    """{profile: {case key: measurement}} for every case, R runs each.

    batch=True runs every (profile, machine file) group as one vectorised batch (sim/engine/batch.py);
    batch=False runs each run on its own through sim/engine/run.py. Both give the same numbers.
    world="enki" runs every run in real Enki (sim/engine/enki.py), one at a time.
    """
    if world == "enki":
        batch = False
    cases = list(cases or ALL)
    results: dict = {p: {c.key: [] for c in cases} for p in profiles}
    if batch:
        groups: dict = {}
        for p in profiles:
            for c in cases:
                colours = tuple(sorted(case_colours(c, track, p, sets).items()))
                # one batch per length of run too: a case without laps runs for its time, with its walls
                groups.setdefault((p, c.machine, case_track(c, track, p), colours, c.run_for, c.walls), []).extend(
                    (c, i) for i in range(runs))
        tasks = [(p, m, tr, members, laps, colours) for (p, m, tr, colours, _, _), members in groups.items()]
        tasks.sort(key=lambda t: -len(t[3]))  # the biggest batches first, so the workers finish together
        fn = run_group
    else:
        sets = tuple(sorted((sets or {}).items()))
        tasks = [(p, c, i, laps, track, world, sets) for p in profiles for c in cases for i in range(runs)]
        fn = run_task
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), unit="batch" if batch else "run", desc="stress", leave=False)

    def collect(out):
        for r in (out if batch else [out]):
            results[r["profile"]][r["case"]].append(r)
        if bar is not None:
            bar.update(1)
    try:
        if jobs > 1:
            pool_map(fn, tasks, jobs, collect, ordered=False)  # each run's results are sorted by index below
        else:
            for t in tasks:
                collect(fn(t))
    finally:
        if bar is not None:
            bar.close()
    return {p: {c.key: measure(c, sorted(results[p][c.key], key=lambda r: r["index"])) for c in cases}
            for p in profiles}


__all__ = ["MACHINES_DIR", "PROFILES", "LAP_TIME_BUDGET", "GIVE_UP_AFTER", "case_track", "case_colours", "case_start",
           "corner_stats", "run_task", "CASES", "run_group", "wilson", "mean_interval",
           "good_before_first_bad", "measure", "check_worlds", "run_all"]
