"""stress.md and stress.png from a stress run's measurements: tables, the two effects, the sweep."""
from __future__ import annotations

import itertools
import math
import os

from sim.studies.stress_cases import AS_WRITTEN, BEYOND, CRUISE_SPEEDS, EXIT_SPEEDS, LINE_SPEEDS, REPORT, TURN_RATES
from sim.studies.stress import CASES

SENSOR_SPACING = 0.023  # m, between the Thymio's two ground sensors (THYMIO.md)
SENSOR_PERIOD = 0.1  # s, 10 Hz
TURN_RATE = 0.5  # rad/s, square_track's
LANE_TOLERANCE_DEG = math.degrees(math.asin(0.25 / 6 / 0.725))  # heading error that drifts out of the band


def timing(profile: str) -> tuple[float, float]:
    """(control rate in Hz, odometry stamp jitter in s) of a stress profile's robot."""
    from sim.world.robot import load_robot
    from sim.engine.run import SimConfig, for_robot
    from sim.studies.stress import PROFILES
    robot = load_robot(PROFILES[profile])
    return for_robot(SimConfig(), robot).control_rate, robot.odometry_jitter


def overshoot_theory(angle: float, rate: float = TURN_RATE, period: float = SENSOR_PERIOD) -> float:
    """Degrees past ``angle`` where a turn at ``rate``, checked every ``period``, stops (odometry)."""
    step = rate * period
    return math.degrees(math.ceil(angle / step - 1e-12) * step - angle)


def fmt(case, m) -> str:
    if m["estimate"] is None or (isinstance(m["estimate"], float) and math.isnan(m["estimate"])):
        return "n/a"
    pct = case.metric in ("good_fraction", "first_good_within_2", "runs_found", "good_after_found", "collision_free")
    if pct:
        return f"{100 * m['estimate']:.0f} % [{100 * m['low']:.0f}, {100 * m['high']:.0f}]"
    if m["low"] == m["high"]:  # every run alike: a t interval of width 0 says nothing, so say that
        return f"{m['estimate']:.1f} (all {m.get('runs', '?')} runs alike)"
    return f"{m['estimate']:.1f} [{m['low']:.1f}, {m['high']:.1f}]"


def other_speeds(res: dict) -> dict:
    """Test 1's 'any other velocity changes ... don't cause any problems': every sweep point > 90 %."""
    pts = [(f"cruise {v:g}", res[f"sweep_cruise_{v:g}"]) for v in CRUISE_SPEEDS] + \
          [(f"turn {w:g}", res[f"sweep_turn_{w:g}"]) for w in TURN_RATES]
    worst_name, worst = min(pts, key=lambda p: p[1]["estimate"])
    held_cruise = [v for v in CRUISE_SPEEDS if res[f"sweep_cruise_{v:g}"]["estimate"] > 0.9]
    held_turn = [w for w in TURN_RATES if res[f"sweep_turn_{w:g}"]["estimate"] > 0.9]
    return {"estimate": worst["estimate"], "low": worst["low"], "high": worst["high"], "worst": worst_name,
            "pass": all(p[1]["estimate"] > 0.9 for p in pts), "cruise_ok": held_cruise, "turn_ok": held_turn}


LABELS = {"report": "report profile: point sensors, no noise",
          "enki": "Enki-like (the default): footprint, noise σ 10, 10 ms actuation delay",
          "exact": "Enki-exact: Enki's grid and response, 10 ms actuation delay",
          "enki_world": "real Enki (--sim enki), machines as for the exact profile"}
SHORT = {"report": "report (point sensors)", "enki": "Enki-like (footprint)", "exact": "Enki-exact",
         "enki_world": "real Enki"}  # the terminal table's headers, whole
COLOURS = {"report": "#4c72b0", "enki": "#dd8452", "exact": "#55a868", "enki_world": "#c44e52"}


def rows(results: dict, titles=None) -> list[dict]:
    """One row per report or beyond case, both profiles, for the printed table and --json."""
    out, titles = [], titles or {}
    have = next(iter(results.values()), {})
    sweeps_run = all(f"sweep_{k}_{v:g}" in have for k, vs in (("cruise", CRUISE_SPEEDS), ("turn", TURN_RATES))
                     for v in vs)
    for case in REPORT[:4] + (None,) + REPORT[4:] + BEYOND + AS_WRITTEN:
        if case is None and not sweeps_run or case is not None and case.key not in have:
            continue  # a user's machine runs the cases that apply to it (stress_cases.for_machine)
        if case is None:
            row = {"case": "other_speeds", "title": "Test 1: other speeds changed (cruise speed, turn rate)",
                   "claim": "no problems (> 90 % good laps at every speed tried)", "source": "report §VI test 1"}
            for p in results:
                o = other_speeds(results[p])
                row[p] = {"value": f"worst {100 * o['estimate']:.0f} % ({o['worst']})", "pass": o["pass"],
                          "estimate": o["estimate"], "low": o["low"], "high": o["high"]}
        else:
            row = {"case": case.key, "title": titles.get(case.key, case.title), "claim": case.claim, "source": case.source}
            for p in results:
                m = results[p][case.key]
                row[p] = {"value": fmt(case, m), "pass": m["pass"], "estimate": m["estimate"], "low": m["low"],
                          "high": m["high"], "detail": m["detail"]}
        out.append(row)
    return out


def table_text(table: list[dict], profiles) -> str:
    head = f"{'case':<58} " + " ".join(f"{SHORT.get(p, p):<36}" for p in profiles)
    lines = [head, "-" * len(head)]
    for r in table:
        cells = [f"{r[p]['value']} {'PASS' if r[p]['pass'] else 'FAIL'}" for p in profiles]
        lines.append(f"{r['title'][:58]:<58} " + " ".join(f"{c:<36}" for c in cells))
    return "\n".join(lines)


def enki_table(fidelity_md: str) -> list[str]:
    """Both Enki-like profiles beside real Enki on every row: the first table of fidelity.md beside
    stress.md (made by benchmarks/enki_fidelity.py, twenty minutes with Enki); nothing when there is none."""
    if not os.path.exists(fidelity_md):
        return []
    with open(fidelity_md, encoding="utf-8") as fh:
        lines = fh.read().splitlines()
    first = next((i for i, ln in enumerate(lines) if ln.startswith("|")), len(lines))
    table = list(itertools.takewhile(lambda ln: ln.startswith("|"), lines[first:]))
    made = next((ln for ln in lines if ln.startswith("Produced by")), "")
    return ["", "## The Enki-like profiles against real Enki, every row", "",
            f"From [fidelity.md](fidelity.md) ({made[len('Produced by '):].rstrip('.') if made else 'see there'}): "
            "the same machine, seeds and starts in this simulator's `thymio2` (the default) and `thymio2_enki` "
            "profiles and in Enki itself. The fast exits' differences at 150 runs, and the hairpin, are there.", ""] \
        + table


def write_png(results: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    have = next(iter(results.values()), {})
    cases = [c for c in REPORT + BEYOND if c.metric == "good_fraction" and c.key in have]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 5), dpi=110)
    width = 0.8 / len(results)
    colours, labels = COLOURS, LABELS
    for k, p in enumerate(results):
        est = [100 * results[p][c.key]["estimate"] for c in cases]
        lo = [100 * (results[p][c.key]["estimate"] - results[p][c.key]["low"]) for c in cases]
        hi = [100 * (results[p][c.key]["high"] - results[p][c.key]["estimate"]) for c in cases]
        xs = [i + (k - (len(results) - 1) / 2) * width for i in range(len(cases))]
        ax1.bar(xs, est, width, yerr=[lo, hi], capsize=3, color=colours[p], label=labels[p])
    ax1.axhline(90, color="k", ls=":", lw=1, label="90 %: the report's good-lap bar (§I)")
    ax1.set_xticks(range(len(cases)))
    # set at a slant: eleven cases side by side would otherwise run into each other
    ax1.set_xticklabels([c.key.replace("_", " ") for c in cases], fontsize=8, rotation=35, ha="right")
    ax1.set_ylabel("good-quality laps (%) with 95 % interval")
    ax1.set_ylim(0, 105)
    ax1.set_title("good laps per case")
    # below the axes: inside, it covered the bars of the first cases
    ax1.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.24), ncol=2, frameon=False)
    for p in results:
        for group, style in (("sweep_exit", "-o"), ("sweep_fast_exit", "--s")):
            key = "sweep_exit" if group == "sweep_exit" else "sweep_fast_exit"
            if any(f"{key}_{v:g}" not in have for v in EXIT_SPEEDS):
                continue
            ys = [100 * results[p][f"{key}_{v:g}"]["estimate"] for v in EXIT_SPEEDS]
            name = "square_track" if group == "sweep_exit" else "fast_exit"
            ax2.plot(EXIT_SPEEDS, ys, style, color=colours[p], label=f"{name}, {p} profile")
    ax2.axhline(90, color="k", ls=":", lw=1, label="90 %: the report's good-lap bar (§I)")
    ax2.axvline(0.01, color="grey", lw=0.8, label="0.01 m/s: the report's exit speed (§IV)")
    ax2.set_xscale("log")
    ax2.set_xticks(EXIT_SPEEDS)
    ax2.set_xticklabels([f"{v:g}" for v in EXIT_SPEEDS])
    ax2.set_xlabel("exit speed (m/s)")
    ax2.set_ylabel("good-quality laps (%)")
    ax2.set_ylim(0, 105)
    ax2.set_title("exit-speed sweep")
    ax2.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def _effects(results: dict, P: list) -> list[str]:
    """stress.md's section on the turn's stopping error and the exit alignment's resolution."""
    b = {p: results[p]["baseline"] for p in P}
    rate, jitter = timing("report")
    L = ["## The two effects that decide most rows", "",
          "**1. The turn's stopping error.** square_track turns at a fixed rate and stops at the first "
          "tick where cos(yaw − odometry yaw at the snapshot) ≤ cos(turn angle) (report §III, as written). "
          "The odometry has then always turned past the angle, so a turn can end short only if the odometry "
          "runs ahead of the truth. Under the Enki profiles the controller ticks at 10 Hz and its odometry "
          "integrates its commands over exact periods, so the stop comes after exactly ceil(angle / (rate × "
          f"period)) ticks: {overshoot_theory(math.pi / 2):.2f}° past 90° at 0.5 rad/s, every time and always "
          f"counter-clockwise. The report profile ticks at its odometry's rate, {rate:g} Hz, and times each odometry "
          f"interval by stamps with {1000 * jitter:g} ms of jitter, as the ROS Thymio driver does (thymio2_point.yaml): "
          f"its stop is {overshoot_theory(math.pi / 2, period=1 / rate):.2f}° past the angle in odometry and errs either way "
          "in truth. Measured on the baseline's corners:", "",
          "| profile | control rate | odometry past the angle, mean (max) | true error, mean ± sd | short / long of the angle |",
          "|---|---|---|---|---|"]
    for p in P:
        if b[p]["overshoot_mean_deg"] is None:
            continue
        under = b[p].get("overshoot_true_under")
        split = f"{100 * under:.0f} % / {100 * (1 - under):.0f} %" if under is not None else "n/a"
        L.append(f"| {p} | {timing(p)[0]:g} Hz | {b[p]['overshoot_mean_deg']:.2f}° ({b[p]['overshoot_max_deg']:.2f}°) | "
                 f"{b[p]['overshoot_true_mean_deg']:.2f}° ± {b[p]['overshoot_true_sd_deg']:.2f}° | {split} |")
    na = {p: results[p]["no_adjust"] for p in P}
    L += ["", "The true error is taken at the tick that ends the turn. Under the Enki profiles a command acts one "
          "10 ms physics step late (actuation_delay: 1), so the wheels turn one more step after it: about 0.29° at "
          "0.5 rad/s, and the turn ends 1.67° past the angle in truth too (measured at the next tick: 1.61-1.73°).", "",
          f"A lane tolerates about {LANE_TOLERANCE_DEG:.1f}° of heading error (4.2 cm of drift by the far "
          "end of its judged stretch, 0.725 m from the corner). Uncorrected, the Enki profiles' "
          f"{overshoot_theory(math.pi / 2):.2f}° a corner add {4 * overshoot_theory(math.pi / 2):.1f}° a lap and lose "
          "the path within the first lap; the report profile's errors of a few tenths of a degree either way "
          "add up as a slow walk, and the no-adjustment runs keep the path for "
          + "; ".join(f"{p}: {na[p]['estimate']:.1f} good laps on average, {max(na[p].get('before_first_bad') or [0])} at best"
                      for p in P) + " (report §IV: \"no more than 6/7\").", ""]
    L += [
          "**2. The exit alignment's resolution.** At the red-to-blue edge the two sensors, "
          f"{100 * SENSOR_SPACING:.1f} cm apart, cross at points whose distance along the lane is "
          f"{100 * SENSOR_SPACING:.1f} cm × sin(heading error). Between two readings (10 Hz) the robot moves exit "
          "speed × 0.1 s, so the smallest heading error the sensors can tell from zero is about "
          "atan(exit speed × 0.1 s / 2.3 cm). The table gives that bound and the true heading error "
          "measured when the robot leaves each corner for the lane (mean and 90th percentile):", "",
          "| exit speed (m/s) | moved per reading (mm) | resolution bound (°) | "
          + " | ".join(f"{p}: good laps | {p}: heading error mean / p90 (°)" for p in P) + " |",
          "|---|---|---|" + "---|---|" * len(P)]
    for v in EXIT_SPEEDS:
        cells = []
        for p in P:
            m = results[p][f"sweep_exit_{v:g}"]
            e = (f"{m['exit_error_mean_deg']:.1f} / {m['exit_error_p90_deg']:.1f}"
                 if m["exit_error_mean_deg"] is not None else "n/a")
            cells.append(f"{100 * m['estimate']:.0f} % | {e}")
        L.append(f"| {v:g} | {1000 * v * SENSOR_PERIOD:.1f} | "
                 f"{math.degrees(math.atan(v * SENSOR_PERIOD / SENSOR_SPACING)):.1f} | " + " | ".join(cells) + " |")
    L += [""] + exit_sweep_text(results) + [""]
    return L


def _other_speeds(results: dict, P: list) -> list[str]:
    """stress.md's section on other cruise speeds and turn rates (report §VI test 1)."""
    o = {p: other_speeds(results[p]) for p in P}
    L = ["## Other speeds (report §VI test 1: \"no problems\")", "",
          "| | " + " | ".join(f"{v:g}" for v in CRUISE_SPEEDS) + " |", "|---|" + "---|" * len(CRUISE_SPEEDS)]
    for p in P:
        L.append(f"| cruise speed (m/s), {p} | " + " | ".join(
            f"{100 * results[p][f'sweep_cruise_{v:g}']['estimate']:.0f} %" for v in CRUISE_SPEEDS) + " |")
    L += ["", "| | " + " | ".join(f"{w:g}" for w in TURN_RATES) + " |", "|---|" + "---|" * len(TURN_RATES)]
    for p in P:
        L.append(f"| turn rate (rad/s), {p} | " + " | ".join(
            f"{100 * results[p][f'sweep_turn_{w:g}']['estimate']:.0f} %" for w in TURN_RATES) + " |")
    L += ["", "The claim holds (> 90 % good laps) for " + "; ".join(
        f"{p}: cruise speeds {', '.join(f'{v:g}' for v in o[p]['cruise_ok']) or 'none'} m/s and turn rates "
        f"{', '.join(f'{w:g}' for w in o[p]['turn_ok']) or 'none'} rad/s" for p in P) + ". A faster turn "
        "overshoots more (up to turn rate × 0.1 s a corner), and the alignment has to take it out.", ""]
    return L


def write_md(results: dict, table: list[dict], path: str, command: str, runs: int, laps: int, wall: float,
             machine: str) -> None:
    P = list(results)
    if any(c.key not in results[P[0]] for c in REPORT + BEYOND):
        return write_short_md(results, table, path, command, runs, laps, wall, machine)
    L = ["# Stress tests: the report's claims, reproduced and surpassed", "",
         f"Produced by `{command}` in {wall:.0f} s on {machine}: {runs} runs (seeds 0..{runs - 1}) of "
         f"{laps} laps per case and profile. Intervals are 95 %: Wilson score intervals for lap and run "
         f"proportions (laps pooled over runs), t intervals for means over runs. A run is cut off after "
         f"{laps} laps, or when no lap is completed for 400 simulated s.", ""]
    L += ["## The report's claims and ours", "",
          "| case | claim | source | " + " | ".join(f"{LABELS.get(p, p)} | " for p in P) + "|",
          "|---|---|---|" + "---|---|" * len(P)]
    for r in table:
        cells = " | ".join(f"{r[p]['value']} | **{'PASS' if r[p]['pass'] else 'FAIL'}**" for p in P)
        L.append(f"| {r['title']} | {r['claim']} | {r['source']} | {cells} |")
    L += ["", "Details: " + "; ".join(f"{CASES[r['case']].key}: {r[P[0]].get('detail', '')}"
                                      for r in table if r["case"] in CASES), ""]
    L += CALIBRATION
    L += _effects(results, P) + _other_speeds(results, P)
    L += beyond_text(results) + [""] + line_text(results) + [""] + as_written_text(results) + [""]
    L += fail_text(table, results)
    L += enki_table(os.path.join(os.path.dirname(os.path.abspath(path)), "fidelity.md"))
    with open(path, "w") as fh:
        fh.write("\n".join(L) + "\n")


CALIBRATION = [
    "## Calibration: chosen once, then frozen", "",
    "The report does not give every quantity the simulator needs. These were chosen from the report's",
    "own numbers and the Thymio's specifications, checked only against the baseline and no-adjustment",
    "rows, and then frozen; every other row is a prediction.", "",
    "| quantity | value | why |", "|---|---|---|",
    "| lane width, corner squares | 0.25 m | the advance (§III's 0.2 m) is derived as lane_width / 2 + sensor lead = 0.197 m: the axle stops at the corner's centre |",
    "| side (corner centre to corner centre) | 1.0 m | gives 0.75 m of blue lane; not stated in the report |",
    "| sensor rate | 10 Hz | the Thymio's ground sensors update at 10 Hz |",
    "| control rate | 100 Hz (report profile), 10 Hz (Enki profiles) | the report's node acts on the ROS driver's odometry messages, one per 100 Hz motor event; Enki's runs were ticked at the sensor rate |",
    "| turn rate | 0.5 rad/s | not stated; a 90° turn in ~3 s |",
    "| cruise speed | 0.1 m/s | not stated; 60 % of the Thymio's maximum |",
    "| wheel noise | uniform ±2.7 % per wheel per 10 ms step | Enki's Thymio model |",
    "| motor lag | none | the Thymio's PI loop runs at 100 Hz |",
    "| odometry | integrates the commanded wheel speeds, from the true start pose | the report's odometry frame is the scene's |",
    "| odometry stamps (report profile) | Gaussian jitter σ 11 ms on each interval's stamps | the ROS driver times each interval by its messages' stamps; **calibrated on the no-adjustment row** (issue 14), the only number fitted to a row |",
    "| report profile | point sensors, no reading noise | CoppeliaSim's ground sensors read a single ray |",
    "| Enki-like profile (`thymio2`, the default) | Gaussian footprint σ 0.4 cm over 2 × 2 cm, reading noise σ 10, a command acts one 10 ms physics step late | close to Enki's Thymio model, not exact: a linear blur, which reads the report's floor (1023) as painted |",
    "",
    "The Enki-like profile is not Enki's own sensor (issue 14): Enki reads a world-aligned 9 × 9 grid through",
    "a sigmoid, which cannot read a floor painted 1023. The `thymio2_enki` profile models it exactly, and",
    "docs/fidelity.md sets both profiles beside real Enki (`--sim enki`) on every row of this table.", "",
    "**Which profile is the default, and why (issue 30).** A user who asks how a machine will do gets the",
    "answer of `thymio2`, so it must not be the optimistic one. Until issue 30 it applied a command at",
    "once, and on the fast exits it was more than 5 points better than Enki: 150 seeds x 10 laps, exit",
    "0.075 m/s 86.9 % against Enki's 80.3 %, exit 0.1 m/s 53.3 % against 46.6 %. Enki's one step of",
    "actuation delay (a new wheel target acts from the next 10 ms physics step on) closes the gap: 78.9 %",
    "and 42.7 % with it, the same seeds, within 5 points as the exact profile is (79.1 %, 48.2 %).",
    "`thymio2` now has that delay and stays the default. The Enki-exact profile cannot be: its sensor",
    "reads 60..944 only, so on the report's square, painted in the report's colours (floor 1023), every",
    "machine would need other colours, and the README's first command would run a machine that misreads",
    "its floor. docs/fidelity.md sets both profiles beside Enki on every row; CI holds the default within",
    "5 points on the rows where they can differ (`-m fidelity`). One place it is not: on tight line curves",
    "(the hairpin, not a stress row) its linear sensor makes it about 19 points pessimistic (docs/fidelity.md).",
    "The delay moves two rows of this table, and no verdict: under the Enki-like profile the exit at",
    "0.075 m/s keeps 72 % of its laps where it kept 86 %, and the exit at 0.1 m/s 39 % where it kept 55 %",
    "(20 seeds x 20 laps each, the table above being the delayed profile's); the as-written rows move by",
    "at most 5 points, within their intervals. The recovery envelope (docs/recovery.md) loses one start",
    "of 2,000 for square_track, a start beside a corner whose safety net then needs 12.5 s of the 10 s",
    "it is allowed (explained there); lost_robot still recovers from every start.",
    "",
    "One machine choice matters as much as any of these: square_track turns by the report's own stop",
    "rule (§III), without landing the turn. Both negative claims (no adjustment, exit at 0.1 m/s) come",
    "from the turn error that rule leaves. This choice was made while the exit-speed row was already",
    "in view, so that row is not a blind prediction; it is the report's rule, not a tuned value.", "",
    "**What issue 14 changed, and why.** Round 1's report profile ticked at 10 Hz with exact odometry, so",
    "every turn stopped 1.67° long, counter-clockwise, and the no-adjustment row lost the path within a lap",
    "(0.05 good laps on average), where the report (§IV) says its turns erred \"a little less or a little",
    "more\" and its best runs reached 6 or 7 good laps. A stop rule checked on odometry that tracks the truth",
    "can only end a turn late (tests/sim/test_turn_error.py), so the report's robot must have had odometry that",
    "could run ahead. Its stack had it: the ROS Thymio driver (ros-aseba `thymio_driver`) integrates each",
    "wheel-speed message over the time since the last one, taken from the messages' stamps, and publishes",
    "odometry on every motor event (100 Hz); a node that acts in its callbacks, as the report's does",
    "(§II: \"handled as an Event to which we subscribe\"), checks the stop at that rate. The report profile",
    "now models both: 100 Hz control, and stamps with Gaussian jitter (one number, 11 ms, calibrated on the",
    "no-adjustment row; a simulator that delivers the 100 Hz events in bursts per 50 ms step, as CoppeliaSim's",
    "default step does, jitters stamps by about that much). The baseline stays above 90 %. Every other row is",
    "a prediction again, and one of them now fails: with turn errors of a few tenths of a degree either way,",
    "a fast exit that cannot see them still keeps about half its laps (exit 0.1 m/s), where the report saw at",
    "most 10 %. No timing we could justify gives both the report's 6-7 uncorrected laps and its failing fast exit",
    "with this machine, whose alignment stops on the edge and turns in proportion to the readings'",
    "difference; the report's rotates at a fixed rate until both sensors read blue (§IV), and its fast",
    "exit may have failed for that reason rather than for its turn errors.", "",
    "Tuned in round 2 (issue 10), on the 2.5 x 1.2 m rectangle, not on these rows: the exit alignment holds",
    "its gain for 4 s, then lets it fall as 1 / (1 + t / 1.5 s) until 12 s, averaging the reading noise so",
    "that the rectangle's 2.25 m lanes stay in the band (5 seeds x 20 laps there: 98 % good, against 70-95 %",
    "with the 4 s constant-gain alignment). The laps are now counted by progress along the centre-line,",
    "from the start (docs/tracks.md), where round 1 counted them from corner to corner.", "",
]


def exit_sweep_text(results) -> list[str]:
    P = list(results)
    breaks = {}
    for p in P:
        ok = [v for v in EXIT_SPEEDS if results[p][f"sweep_exit_{v:g}"]["estimate"] > 0.9]
        bad = [v for v in EXIT_SPEEDS if v > max(ok, default=0)]
        breaks[p] = (max(ok, default=None), min(bad, default=None))
    parts = [f"{p} profile: > 90 % good laps up to {b[0]:g} m/s, below from {b[1]:g} m/s" if b[0] and b[1]
             else f"{p} profile: see the table" for p, b in breaks.items()]
    return ["**Where the exit breaks, and why.** " + "; ".join(parts) + ". With point sensors a reading "
            "is red or blue and nothing between, so the alignment learns only which sensor crossed first. When "
            "the first blue reading arrives, the leading sensor is up to exit speed × 0.1 s past the edge; if "
            "the heading error puts the other sensor less than that behind it (2.3 cm × sin error), both read "
            "blue, the alignment sees no difference and the error stays, to add to the next corner's. The "
            "resolution bound in the table is where 2.3 cm × sin(error) equals the distance moved per reading. "
            "Under the Enki profiles every turn adds 1.67° the same way, so an error the exit cannot see grows "
            f"past the {LANE_TOLERANCE_DEG:.1f}° a lane tolerates within a lap; the report profile's turns err "
            "by a few tenths of a degree either way, so its unseen errors wander and grow slowly, the exit "
            "loses laps only where the bound is several degrees, and the curve breaks at 0.05-0.075 m/s "
            "rather than just above the report's 0.01 m/s. The Enki footprint "
            "(σ 0.4 cm over 2 cm) blurs each edge over about a centimetre, so the raw readings of two "
            "footprints near the edge still differ in proportion to the heading error even when both read "
            "blue, and the proportional alignment uses that: the Enki curves break late too"
            + (f" (between {breaks['enki'][0]:g} and {breaks['enki'][1]:g} m/s)" if "enki" in breaks and all(breaks["enki"])
               else "") + " and falls less far. fast_exit keeps both curves flat: it lands its turns, so there is "
            "no steady error to accumulate, and backs onto the edge at 0.01 m/s before aligning."]


def beyond_text(results) -> list[str]:
    P = list(results)
    lr = {p: results[p]["lost_robot"] for p in P}
    fe = {p: results[p]["fast_exit"] for p in P}
    return ["## Beyond the report", "",
            "**Lost robot** (machines/lost_robot.yaml). §VII's idea made concrete: when one turn in place "
            "at start-up shows no track, or after 3 s with both sensors on the floor in the safety net, drive "
            "an Archimedean spiral from where the robot stands, its arms 15 cm apart (less than a lane's "
            "width), so every point around is swept until a sensor sees the track. Started outside the square: " + "; ".join(f"{p}: {lr[p]['detail']}" for p in P)
            + ". square_track from the same starts never completes a lap (row 'start outside the square').", "",
            "**Fast exit** (machines/fast_exit.yaml). Two sensors, 10 Hz, exit at 0.1 m/s: " + "; ".join(
                f"{p}: {100 * fe[p]['estimate']:.0f} % good laps" for p in P) + ". It works because it removes "
            "what the slow exit was compensating for. (1) The turn is landed: the last tick turns only what is "
            "left, so the error the alignment must find falls from 1.67° (always the same way, at 10 Hz) to the wheel "
            "noise. (2) After crossing the edge at speed, the robot backs up at 0.01 m/s until one sensor "
            "leaves blue: the two sensors then straddle the edge and the alignment servo works as it does "
            "after a slow exit. The only slow motion is the last centimetre.", ""]


def line_text(results) -> list[str]:
    P = list(results)
    L = ["## A second behaviour: the line follower", "",
         "machines/line_follower.yaml is the classic two-sensor Thymio line follower: it steers towards the "
         "darker sensor in proportion to the difference of the readings, remembers which sensor last saw the "
         "line darker, and turns that way when both lose it. The tracks are 3 cm black lines on white "
         "(sim/tracks/oval.yaml, figure8.yaml); a lap is good while the robot's centre stays within 3 cm of "
         "the line's middle (docs/tracks.md). Speed sweep on the oval:", "",
         "| | " + " | ".join(f"{v:g} m/s" for v in LINE_SPEEDS) + " |", "|---|" + "---|" * len(LINE_SPEEDS)]
    for p in P:
        L.append(f"| {p} | " + " | ".join(f"{fmt(CASES[f'sweep_line_{v:g}'], results[p][f'sweep_line_{v:g}'])}"
                                          for v in LINE_SPEEDS) + " |")
    return L + [""]


def as_written_text(results) -> list[str]:
    """Issue 30, item 5: the report's algorithm as written on the report's two negative claims."""
    P = list(results)
    if "written_no_adjust" not in results[P[0]]:
        return []
    na = {p: results[p]["written_no_adjust"] for p in P}
    fast = {p: results[p]["written_exit_0.1"] for p in P}
    base = {p: results[p]["written_baseline"] for p in P}
    both = [p for p in P if na[p]["pass"] and fast[p]["pass"]]
    L = ["## The report as written", "",
         "machines/report_as_written.yaml is §III-§V taken literally: the 0.2 m advance measured 'with respect to x "
         "or y', the turn while cos(z - zc) >= 0, the exit at 0.01 m/s with a rotation at a fixed rate towards the "
         "side whose sensor disagrees until both read blue, the 20° turn where a sensor reaches the floor, and the "
         "0.3 rad safety net, armed everywhere. Each choice where the report is silent is a comment in the file "
         "(the rotation's rate, 0.1 rad/s, and what a fallback is). machines/report_no_adjust.yaml removes its "
         "rotation and fallback. Its rows are in the table above, beside square_track's.", "",
         "| profile | baseline | no adjustment (best run) | exit 0.1 m/s |", "|---|---|---|---|"]
    for p in P:
        best = max(na[p]["before_first_bad"], default=0)
        L.append(f"| {LABELS.get(p, p)} | {fmt(CASES['written_baseline'], base[p])} | "
                 f"{fmt(CASES['written_no_adjust'], na[p])} (best {best}) | {fmt(CASES['written_exit_0.1'], fast[p])} |")
    L.append("")
    if "report" in both:
        L.append("**Under the report's own profile, the report's algorithm reproduces both of the report's negative "
                 "claims**: at most 6-7 good laps without the adjustment, and at most 10 % good laps with a 0.1 m/s "
                 "exit, while square_track, whose proportional alignment sees errors that a fixed-rate rotation "
                 "started by one disagreeing reading cannot, keeps about half its laps at 0.1 m/s. The hypothesis of "
                 "'Failing rows' below is measured: the failing exit row is square_track's alignment, not the "
                 "simulator.")
    else:
        L.append("The report's algorithm does not reproduce both negative claims under the report's profile: "
                 + "; ".join(f"{p}: no adjustment {'holds' if na[p]['pass'] else 'fails'}, exit 0.1 m/s "
                             f"{'holds' if fast[p]['pass'] else 'fails'}" for p in P) + ". "
                 "What it would take is measured in 'Failing rows' below: the exit row fails by less than "
                 "square_track's, so the proportional alignment is part of the cause, and the rest is the turn "
                 "error, which no timing we could justify makes both small enough for 6-7 uncorrected laps and "
                 "one-signed enough to sink a fast exit.")
    noisy = [p for p in P if p != "report" and not base[p]["pass"]]
    if noisy:
        L.append("")
        L.append("With reading noise (" + ", ".join(noisy) + "), the literal rotation fails even the baseline: one "
                 "noisy reading that differs from the other starts a rotation the wrong way, which is why "
                 "square_track's alignment departs from the report (its align state's comment).")
    return L + [""]


def fail_text(table, results) -> list[str]:
    fails = [(r, p) for r in table for p in results if not r[p]["pass"]]
    if not fails:
        return ["## Failing rows", "", "None.", ""]
    L = ["## Failing rows", ""]
    for r, p in fails:
        L.append(f"- **{r['title']}**, {p} profile: measured {r[p]['value']} against the claim "
                 f"'{r['claim']}'. " + EXPLAIN.get((r["case"], p), EXPLAIN.get(r["case"], "")))
    return L + [""]


# Explanations for rows that fail, from the experiments described; each names the smallest change.
_WRITTEN_NOISE = (
    "The literal rotation starts on one tick where the two sensors read different colours, and stops when "
    "both read blue. With reading noise (σ 10) near the red-to-blue edge, one noisy reading starts a rotation, "
    "and another ends it, whichever way the robot faces, so the exit heading is left to the noise. Under the "
    "report's noiseless point sensors the same machine makes 100 % good laps. This is the failure that "
    "square_track's alignment was written to avoid (its align state's comment), and the reason it departs "
    "from §IV.")
EXPLAIN = {
    ("written_exit_0.1", "report"): (
        "Measured with the batch simulator, 20 seeds x 20 laps. The report's own algorithm keeps 36 % of its "
        "laps at a 0.1 m/s exit, where square_track keeps 54 %. So the proportional alignment accounts for part "
        "of square_track's failing row, not all of it: the hypothesis of issue 30 is half right. The rest is the "
        "turn error. Under round 1's timing (10 Hz control, exact odometry: every turn 1.67° long, the same "
        "way) the literal algorithm gives 4 % at 0.1 m/s, the report's result. But its uncorrected twin "
        "(report_no_adjust) then makes no more than 1 good lap before the first bad one, where the report's best "
        "runs made 6-7; under the report profile it makes 6 at best, the report's number. What both claims need "
        "is a turn error one-signed enough to pile up within a lap or two when the exit cannot see it, yet "
        "small enough that an uncorrected robot keeps 6-7 laps: a bias of a few tenths of a degree a turn, "
        "smaller than round 1's 1.67° and larger than the ROS odometry's, which errs either way. Nothing in the "
        "report gives it, so it is not fitted."),
    ("written_strange_start", "report"): (
        "The four strange starts on the floor inside the square never find the track. The safety net (§V) turns "
        "0.3 rad whenever both sensors read 1023, again and again, and nothing in §III-§V drives the robot "
        "forward between the turns, so a robot that sees only floor turns in place for ever. The four starts on "
        "the track (a lane facing out, a corner) recover as the report says: their first lap is bad, every "
        "later one good. The report's own Test 3 start must have been one from which a sensor saw the track "
        "(its screenshot is not in the text); square_track adds a first turn and a straight search for this."),
    "written_strange_start": _WRITTEN_NOISE,
    "written_baseline": _WRITTEN_NOISE,
    "written_turn_100": _WRITTEN_NOISE,
    ("exit_0.1", "report"): (
        "A prediction that fails since issue 14. Experiment: the same machine and seeds under round 1's "
        "report profile (10 Hz control, exact odometry: commit 2681e17) give 3 % [2, 5], the report's "
        "result, because every turn then errs 1.67° the same way and an exit that cannot see the error lets "
        "it add up within a lap. With the report's ROS odometry the turn errors are a few tenths of a degree "
        "either way, and unseen they add up slowly (the exit-speed table). The smallest change that makes "
        "the row pass is round 1's timing, which fails the report's own description of the no-adjustment "
        "row (0.05 good laps instead of its best runs' 6-7): the two claims cannot both hold for this "
        "machine's exit alignment (see 'What issue 14 changed')."),
    "exit_0.1": (
        "Experiment: the same machine and seeds with point sensors, no reading noise, 10 Hz control and exact "
        "odometry (round 1's report profile, commit 2681e17) give the report's 3 %. The difference is the "
        "footprint: it blurs the edge over ~1 cm, so two footprints that both read blue still read "
        "differently in proportion to the heading error, and the proportional alignment removes part of "
        "the error even at 0.1 m/s (see the exit-speed table). Smallest change that makes the row pass: "
        "point ground sensors. A real Thymio, whose sensors have a footprint, should do better at 0.1 m/s "
        "than the report found, though still far below 90 %."),
}


def write_short_md(results: dict, table: list[dict], path: str, command: str, runs: int, laps: int, wall: float,
                   machine: str) -> None:
    """stress.md for a user's machine: the rows that apply to it, without the report's own analysis
    (which is about square_track)."""
    P = list(results)
    L = ["# Stress tests of a user's machine", "",
         f"Produced by `{command}` in {wall:.0f} s on {machine}: {runs} runs (seeds 0..{runs - 1}) of {laps} laps "
         "per case and profile, 95 % intervals as in docs/stress.md. The cases are those of the report's stress "
         "tests that apply to this machine: square_track's, and Test 1's and Test 2's params.", "",
         "| case | claim | source | " + " | ".join(f"{LABELS.get(p, p)} | " for p in P) + "|",
         "|---|---|---|" + "---|---|" * len(P)]
    for r in table:
        cells = " | ".join(f"{r[p]['value']} | **{'PASS' if r[p]['pass'] else 'FAIL'}**" for p in P)
        L.append(f"| {r['title']} | {r['claim']} | {r['source']} | {cells} |")
    L += ["", "Details: " + "; ".join(f"{r['case']}: {r[P[0]].get('detail', '')}" for r in table if "detail" in r[P[0]]),
          ""]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(L) + "\n")


__all__ = ["SENSOR_SPACING", "SENSOR_PERIOD", "TURN_RATE", "LANE_TOLERANCE_DEG", "timing", "overshoot_theory", "fmt",
           "other_speeds", "LABELS", "SHORT", "COLOURS", "rows", "table_text", "enki_table", "write_png",
           "write_md", "CALIBRATION", "exit_sweep_text", "beyond_text", "line_text", "fail_text", "EXPLAIN",
           "write_short_md"]
