"""Speed of the controller and the simulator, beside hand-written baselines, in one run.

    python benchmarks/bench.py --out docs/benchmarks.md   # prints the table and writes it
    python benchmarks/bench.py --quick    # fewer ticks, for a smoke run

Every figure is a ratio against a baseline timed in the same process, minutes apart at most:
the machines are shared and noisy, so absolute times from another day mean little.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

import thymio_fsm  # noqa: E402
from baselines import STATES, PlainController, TransitionsModel, VectorPlain  # noqa: E402
from paths import profile_lines  # noqa: E402
from sim._jit import accel  # noqa: E402
from sim.world.robot import load_robot  # noqa: E402
from sim.engine.run import SimConfig, simulate  # noqa: E402
from sim.world.track import load_track  # noqa: E402
from thymio_fsm import Observation  # noqa: E402
from thymio_fsm.backends import jit  # noqa: E402

MACHINE = os.path.join(ROOT, "machines", "square_track.yaml")
# closed-loop runs whose observations make the benchmark sequence: ordinary laps, plus starts
# and noise that visit the rare states (back-up, fallbacks, safety net)
SEGMENTS = [
    dict(seed=1, start=None, noise=1.0),
    dict(seed=2, start=(0.0, 0.0, 1.0), noise=2.0),
    dict(seed=3, start=(0.5, -0.5, math.radians(200)), noise=3.0),
    dict(seed=4, start=(0.0, -0.5, -math.pi / 2), noise=2.0),
    dict(seed=5, start=(-0.5, 0.1, math.radians(160)), noise=3.0),
]


def record_sequence(n_ticks: int):
    """Observation segments from closed-loop sim runs: [(t, left, right, x, y, yaw), ...] per segment."""
    track, robot = load_track("square"), load_robot("thymio2")
    ctrl = thymio_fsm.load(MACHINE)
    segs, total = [], 0
    per = n_ticks // len(SEGMENTS)
    for seg in SEGMENTS:
        run = simulate(ctrl, track, robot, seed=seg["seed"], start=seg["start"], laps=10_000,
                       max_time=per / 10.0 - 0.1, config=SimConfig(noise=seg["noise"]))
        tr = run.trace
        rows = [(float(tr.t[i]), int(tr.readings[i, 0]), int(tr.readings[i, 1]), *map(float, tr.odom[i]))
                for i in range(len(tr.t))]
        segs.append(rows)
        total += len(rows)
    return segs


def params():
    spec = thymio_fsm.load_spec(MACHINE)
    return {k: p.value for k, p in spec.params.items()}


def run_plain(cls, segs):
    impl = cls(params())
    out = []
    for rows in segs:
        impl.reset()
        for r in rows:
            out.append(impl.step(*r))
    return out


def run_fsm(segs, backend="transitions"):
    ctrl = thymio_fsm.load(MACHINE, backend=backend)
    out = []
    for rows in segs:
        ctrl.reset()
        for t, a, b, x, y, yaw in rows:
            c = ctrl.step(Observation(t, (a, b), (x, y, yaw)))
            out.append((c.state, c.v, c.w))
    return out


def check_same(name, ref, got):
    assert len(ref) == len(got), (name, len(ref), len(got))
    for i, (a, b) in enumerate(zip(ref, got)):
        if a[0] != b[0] or abs(a[1] - b[1]) > 1e-12 or abs(a[2] - b[2]) > 1e-12:
            raise SystemExit(f"{name} differs from the compiled machine at tick {i}: {b} vs {a}")


def _batch_measured(b: dict) -> str:
    """The batch target's measured cell: the median rate, its range, and on how many threads."""
    one = f"; {b['one_thread'] / 1e6:.2f} M on one thread" if "one_thread" in b else ""
    return (f"{b['rate'] / 1e6:.2f} M ({b['low'] / 1e6:.2f} to {b['high'] / 1e6:.2f} M over 3 runs) on "
            f"{b['threads']} thread{'s' if b['threads'] > 1 else ''}{one}")


def _signed(seconds: float) -> str:
    """A per-tick difference in µs, with its sign: '+0.58 µs' slower, '-0.36 µs' faster."""
    return f"{seconds * 1e6:+.2f} µs"


def time_loop(make, segs, repeats):
    """Seconds per tick of impl.step over the whole sequence (inputs pre-built), one repetition."""
    n = sum(len(s) for s in segs)
    step, reset, args = make()
    t0 = time.perf_counter()
    for rows in args:
        reset()
        for a in rows:
            step(*a)
    return (time.perf_counter() - t0) / n


ONE_STATE = "states:\n  go:\n    drive: {v: 0.05, w: 0}\n"
ONE_STATE_NAME = "a one-state machine (constant drive, no transitions)"
CHECKS = "observation checks alone (Backend._read)"


def tick_costs(segs, repeats):
    """Median per-tick cost of each implementation; repetitions interleaved so all share the noise."""
    fsm_obs = [[(Observation(t, (a, b), (x, y, yaw)),) for t, a, b, x, y, yaw in rows] for rows in segs]

    def plain():
        impl = PlainController(params())
        return impl.step, impl.reset, segs

    def handwritten_transitions():
        impl = TransitionsModel(params())
        return impl.step, impl.reset, segs

    def bare():
        def step(*a):
            return None
        return step, (lambda: None), segs

    def ours(backend):
        def make():
            ctrl = thymio_fsm.load(MACHINE, backend=backend)
            return ctrl.step, ctrl.reset, fsm_obs
        return make

    def checks_alone():  # the observation checks of every single-robot backend (Backend._read)
        ctrl = thymio_fsm.load(MACHINE)
        return ctrl._read, ctrl.reset, fsm_obs

    def one_state(backend):  # what a backend does whatever the machine: checks, clocks, fields, Command
        def make():
            ctrl = thymio_fsm.loads(ONE_STATE, backend=backend)
            return ctrl.step, ctrl.reset, fsm_obs
        return make

    makers = {"loop and call only": bare, "plain Python by hand": plain,
              "transitions Machine by hand": handwritten_transitions}
    for backend in thymio_fsm.BACKENDS:
        makers[f"thymio_fsm backend={backend}"] = ours(backend)
    makers[CHECKS] = checks_alone
    for backend in ("transitions", "compiled"):
        makers[f"{ONE_STATE_NAME}, backend={backend}"] = one_state(backend)
    samples = {k: [] for k in makers}
    for _ in range(repeats):
        for name, make in makers.items():
            if name.endswith("numpy") and len(samples[name]) >= 1:
                continue  # one pass is plenty for the slowest; N = 1 is not what it is for
            samples[name].append(time_loop(make, segs, 1))
    return {k: statistics.median(v) for k, v in samples.items()}


def sim_speed(sim_seconds, backend="compiled"):
    """Simulated seconds per wall second for one robot, and the controller's share of the time."""
    track, robot = load_track("square"), load_robot("thymio2")
    ctrl = thymio_fsm.load(MACHINE, backend=backend)
    simulate(ctrl, track, robot, seed=0, laps=1)  # warm: blurred floor cached, code paths loaded
    full = simulate(ctrl, track, robot, seed=7, laps=10_000, max_time=sim_seconds)

    class Replay:  # the same commands with no controller work: the simulator's own cost
        def __init__(self, spec, cmds):
            self.spec, self.cmds, self.i = spec, cmds, 0

        def reset(self):
            self.i = 0

        def step(self, obs):
            c = self.cmds[self.i]
            self.i += 1
            return c

    cmds = [thymio_fsm.Command(v, w, s) for v, w, s in zip(full.trace.v, full.trace.w, full.trace.state)]
    w_full, w_bare = full.summary["wall_time_s"], math.inf
    for _ in range(3):  # alternated, the fastest of each: the machine's speed drifts within a run
        bare = simulate(Replay(ctrl.spec, cmds), track, robot, seed=7, laps=10_000, max_time=sim_seconds)
        assert np.array_equal(bare.trace.x, full.trace.x), "the replay must retrace the same run"
        w_bare = min(w_bare, bare.summary["wall_time_s"])
        again = simulate(ctrl, track, robot, seed=7, laps=10_000, max_time=sim_seconds)
        w_full = min(w_full, again.summary["wall_time_s"])
    return {"sim_s_per_wall_s": full.summary["sim_time_s"] / w_full, "controller_share": 1 - w_bare / w_full,
            "sim_only_s_per_wall_s": bare.summary["sim_time_s"] / w_bare}


ENKI_COLOURS = {"blue": 800, "red": 650, "floor": 938}  # enki_square's readings


def exact_speeds(sim_seconds):
    """Simulated s per wall s on enki_square: the Enki-exact profile here, and real Enki (the C++
    simulator, through Debian's python3-enki2) with the same machine, when it is installed."""
    track, robot = load_track("enki_square"), load_robot("thymio2_enki")
    ctrl = thymio_fsm.load(MACHINE, ENKI_COLOURS)
    simulate(ctrl, track, robot, seed=0, laps=1)  # warm: the grid images cached
    ours = simulate(ctrl, track, robot, seed=7, laps=10_000, max_time=sim_seconds).summary
    out = {"exact": ours["sim_time_s"] / ours["wall_time_s"], "enki": None}
    from sim.engine.enki import available, simulate_enki
    if available():
        enki = simulate_enki(ctrl, track, robot, seed=7, laps=10_000, max_time=sim_seconds).summary
        out["enki"] = enki["sim_time_s"] / enki["wall_time_s"]
    return out


def batch_controller_speed(segs, n: int, ticks: int, kernel: bool) -> float:
    """Robot-ticks per second of the numpy backend alone, n robots fed recorded observations;
    ``kernel``: with its numba loop (thymio_fsm/backends/kernel.py) or its array code."""
    rows = [r for seg in segs for r in seg]
    G = np.array([[a, b] for _, a, b, _, _, _ in rows], dtype=float)
    P = np.array([[x, y, yaw] for _, _, _, x, y, yaw in rows])
    offsets = np.random.default_rng(0).integers(0, len(rows), n)
    batch = thymio_fsm.load_batch(MACHINE, n, kernel=kernel)
    spent = 0.0
    for k in range(ticks):
        idx = (k + offsets) % len(rows)
        g, p = G[idx], P[idx]
        t0 = time.perf_counter()
        batch.step(k * 0.1, g, p)
        spent += time.perf_counter() - t0
    return n * ticks / spent


def vector_pair_speed(segs, n: int, ticks: int) -> dict:
    """Robot-ticks per second of the numpy backend's array code, of its numba loop (when numba is
    installed) and of square_track vectorised by hand, on the same inputs, ticked in turn so all
    share the machine's noise; every tick's states and commands are compared (outside the timing)
    and must agree."""
    rows = [r for seg in segs for r in seg]
    G = np.array([[a, b] for _, a, b, _, _, _ in rows], dtype=float)
    P = np.array([[x, y, yaw] for _, _, _, x, y, yaw in rows])
    offsets = np.random.default_rng(0).integers(0, len(rows), n)
    ours = {"array": thymio_fsm.load_batch(MACHINE, n, kernel=False)}
    loop = thymio_fsm.load_batch(MACHINE, n, kernel=True)
    if loop.kernel:
        ours["loop"] = loop
    hand = VectorPlain(params(), n)
    names = np.array(ours["array"].names)
    order = np.array([list(names).index(s) for s in STATES])  # the hand's state index -> the backend's
    spent = {k: 0.0 for k in (*ours, "hand")}
    for k in range(ticks):
        idx = (k + offsets) % len(rows)
        g, p = G[idx], P[idx]
        t0 = time.perf_counter()
        s2, v2, w2 = hand.step(k * 0.1, g, p)
        spent["hand"] += time.perf_counter() - t0
        for form, batch in ours.items():
            t0 = time.perf_counter()
            v1, w1 = batch.step(k * 0.1, g, p)
            spent[form] += time.perf_counter() - t0
            if (batch.si != order[s2]).any() or not (np.array_equal(v1, v2) and np.array_equal(w1, w2)):
                i = int(np.flatnonzero((batch.si != order[s2]) | (v1 != v2) | (w1 != w2))[0])
                raise SystemExit(f"the hand-vectorised square_track differs from the numpy backend ({form}) at tick "
                                 f"{k}, robot {i}: {STATES[s2[i]]} {v2[i]} {w2[i]} vs {names[batch.si[i]]} {v1[i]} "
                                 f"{w1[i]}")
    return {k: n * ticks / v for k, v in spent.items()}


def stress_row() -> list[str]:
    """The stress target's row: the time docs/stress.json's run took by its own clock (the issue
    times it with its own output), not a figure of this run."""
    path = os.path.join(ROOT, "docs", "stress.json")
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError):
        return []
    wall, jobs = float(doc["wall_s"]), doc.get("jobs")
    return [f"| `thymio-fsm stress --runs {doc['runs']} --laps {doc['laps']} --jobs {jobs}` ≤ 60 s (not measured by "
            f"this run: the time docs/stress.json's run took, copied from it) | {wall:.0f} s | {'yes' if wall <= 60 and (doc['runs'], doc['laps'], jobs) == (20, 20, 2) else 'no'} |"]


def batch_sim_speed(n: int, sim_seconds: float, repeats: int = 3) -> dict:
    """n robots in sim/engine/batch.py, controller included: robot-ticks per second (the median of
    ``repeats`` runs, and their range), peak MiB allocated, and, where numba would share the work
    out over its threads, the median rate with one thread (``threads`` is the count used)."""
    import tracemalloc

    from sim.engine.batch import simulate_batch
    track, robot = load_track("square"), load_robot("thymio2")
    spec = thymio_fsm.load_spec(MACHINE)
    simulate_batch(spec, track, robot, seeds=range(2), laps=1, max_time=1.0)  # warm: floor cached
    rng = np.random.default_rng(1)
    starts = [(track.start[0] + d, track.start[1], track.start[2]) for d in rng.uniform(0, 0.4, n)]

    def rates():
        out = []
        for _ in range(repeats):
            run = simulate_batch(spec, track, robot, seeds=range(n), starts=starts, laps=10**6, max_time=sim_seconds)
            out.append(run.robot_ticks / run.wall_time)
        return out
    threaded = accel.enabled() and accel.threads_for(n)
    got = {"threads": jit.numba.get_num_threads() if threaded else 1}
    many = rates()
    got.update(rate=statistics.median(many), low=min(many), high=max(many))
    if threaded:  # the same batch on one thread: every kernel's serial form
        before = jit.numba.get_num_threads()
        jit.numba.set_num_threads(1)
        try:
            got["one_thread"] = statistics.median(rates())
        finally:
            jit.numba.set_num_threads(before)
    # memory in a second, short run: tracemalloc slows every allocation, so it must not be timed
    tracemalloc.start()
    simulate_batch(spec, track, robot, seeds=range(n), starts=starts, laps=10**6, max_time=1.0)
    got["peak"] = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return got


def machine_facts() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import transitions
    return (f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}, numpy {np.__version__}, transitions {transitions.__version__}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="20,000 ticks instead of 200,000")
    ap.add_argument("--out", default="benchmarks.md",
                    help="where to write the table (default ./benchmarks.md; docs/benchmarks.md was made with --out)")
    args = ap.parse_args(argv)
    n = 20_000 if args.quick else 200_000
    repeats = 3 if args.quick else 5
    print(f"recording {n} ticks of closed-loop observations ...", flush=True)
    segs = record_sequence(n)
    n = sum(len(s) for s in segs)
    # numba compiles square_track's batch loop once, then keeps it on disk (both timed here): first, so
    # that every batch below, and backend=numpy's one robot, ticks with one form from its first tick
    import tempfile

    from thymio_fsm.backends import kernel as K
    os.environ["THYMIO_FSM_CACHE"] = tempfile.mkdtemp(prefix="thymio_fsm_bench_")  # cold: the compile is timed
    began = time.perf_counter()
    has_loop = thymio_fsm.load_batch(MACHINE, 1, kernel=True).kernel
    compile_s = time.perf_counter() - began
    K._compiled.clear()  # as a new process finds it: in numba's cache on disk
    began = time.perf_counter()
    thymio_fsm.load_batch(MACHINE, 1, kernel=True)
    cached_s = time.perf_counter() - began
    ref = run_fsm(segs)
    visited = {s for s, _, _ in ref}
    print(f"{n} ticks, visiting {len(visited)} of {len(thymio_fsm.load_spec(MACHINE).states)} states")
    check_same("plain Python by hand", ref, run_plain(PlainController, segs))
    check_same("transitions Machine by hand", ref, run_plain(TransitionsModel, segs))
    for backend in thymio_fsm.BACKENDS[1:]:
        check_same(f"backend={backend}", ref, run_fsm(segs, backend))
    print("all implementations agree on every tick; timing ...", flush=True)
    costs = tick_costs(segs, repeats)
    checks = costs[CHECKS]
    fixed = {b: costs[f"{ONE_STATE_NAME}, backend={b}"] for b in ("transitions", "compiled")}
    plain, hand_tr = costs["plain Python by hand"], costs["transitions Machine by hand"]
    sim = sim_speed(2000.0 if args.quick else 10000.0)
    sim_tr = sim_speed(2000.0 if args.quick else 10000.0, "transitions")
    exact = exact_speeds(2000.0 if args.quick else 10000.0)
    print("numpy backend and batch simulator ...", flush=True)
    forms = {"array code": False, **({"numba loop": True} if has_loop else {})}
    ctrl_rates = {(n, form): batch_controller_speed(segs, n, t, k) for form, k in forms.items() for n, t in
                  ((1, 300), (100, 300), (10_000, 30 if args.quick else 100))}
    bsim = {n: batch_sim_speed(n, secs) for n, secs in ((100, 20.0), (10_000, 3.0 if args.quick else 10.0))}
    vec = vector_pair_speed(segs, 10_000, 30 if args.quick else 100)
    best = "loop" if has_loop else "array"  # the form a batch ticks with once it has run a while
    best_form = "numba loop" if has_loop else "array code"
    ours_vec, hand_vec = vec[best], vec["hand"]
    lines = [
        "# Benchmarks",
        "",
        f"Produced by `python benchmarks/bench.py{' --quick' if args.quick else ''} --out {args.out}` on {time.strftime('%Y-%m-%d')}: {machine_facts()}.",
        "",
        f"## Controller tick: square_track, {n:,} recorded ticks visiting {len(visited)} states",
        "",
        "All implementations were first checked to give the same state and command on every tick.",
        "",
        "| implementation | µs per tick | × plain Python | × transitions by hand |",
        "|---|---|---|---|",
    ]
    for name, sec in costs.items():
        lines.append(f"| {name} | {sec * 1e6:.2f} | {sec / plain:.2f} | {sec / hand_tr:.2f} |")
    gap_tr = costs["thymio_fsm backend=transitions"] - hand_tr
    gap_c = costs["thymio_fsm backend=compiled"] - plain
    lines += [
        "",
        "backend=numpy is one robot in a batch of one"
        + (", ticking with the batch's numba loop (thymio_fsm/backends/kernel.py)." if has_loop else "."),
        f"The backends take an Observation and check it (types, 0..1023, finite pose, time order) where the "
        f"hand-written ones take six trusted floats: those checks alone cost {checks * 1e6:.2f} µs a tick; the "
        f"backends' differences to the hand-written ones are {_signed(gap_tr)} (transitions) and {_signed(gap_c)} "
        "(compiled). The transitions backend's Machine checks a row's condition by calling it (its "
        "Transition.condition_cls), where transitions' own Condition first offers it to name resolution and "
        "passes it the trigger's arguments, as the hand-written Machine's conditions, given by name, need. "
        "What a backend does whatever the machine (the one-state machine's rows: checks, clocks, public fields, "
        f"the Command) costs {fixed['compiled'] * 1e6:.2f} µs a tick compiled and {fixed['transitions'] * 1e6:.2f} µs "
        "through transitions. Every row of the table was timed in the same interleaved passes.",
    ]
    lines += [
        "",
        "## Simulator: one Thymio, 10 Hz control, 10 ms physics steps, the default profile",
        "",
        "The default robot profile, thymio2: Enki-like sensors and Enki's one-step actuation delay (issue 30).",
        "",
        f"Physics steps {'compiled by numba (sim/_jit/accel.py, the fast extra)' if accel.enabled() else 'in Python (numba is not installed)'}.",
        "",
        "| what | value |",
        "|---|---|",
        f"| simulated s per wall s, with the controller (backend=compiled) | {sim['sim_s_per_wall_s']:,.0f} |",
        f"| simulated s per wall s, with backend=transitions | {sim_tr['sim_s_per_wall_s']:,.0f} |",
        f"| simulated s per wall s, simulator alone (recorded commands replayed) | {sim['sim_only_s_per_wall_s']:,.0f} |",
        f"| share of the time in the controller | {100 * sim['controller_share']:.0f} % |",
        f"| simulated s per wall s, Enki-exact profile (thymio2_enki, enki_square) | {exact['exact']:,.0f} |",
        "| simulated s per wall s, real Enki, same machine and track (python3-enki2) | "
        + (f"{exact['enki']:,.0f} |" if exact["enki"] else "not installed |"),
        "",
        "## Many robots at once",
        "",
        "| what | robot-ticks per s | note |",
        "|---|---|---|",
    ]
    for (n, form), rate in ctrl_rates.items():
        lines.append(f"| numpy backend ({form}), controller only, N = {n:,} | {rate:,.0f} | "
                     f"{1e6 / rate:.3f} µs per robot-tick |")
    beside = "; ".join(f"{form}: {vec[key]:,.0f}, {hand_vec / vec[key]:.2f}× the hand's cost"
                       for form, key in (("array code", "array"), ("numba loop", "loop")) if key in vec)
    lines.append(f"| square_track vectorised by hand with numpy (benchmarks/baselines.py), N = 10,000 | {hand_vec:,.0f} | "
                 f"the numpy backend beside it, same inputs, every tick compared: {beside} |")
    if has_loop:
        lines.append(f"| compiling square_track's numba loop (once per machine file and version) | – | {compile_s:.1f} s; "
                     f"{cached_s:.2f} s to load it again from numba's cache on disk |")
    for n, b in bsim.items():
        threads = f"{b['threads']} threads" if b["threads"] > 1 else "one thread"
        lines.append(f"| batch simulator with the controller, N = {n:,} | {b['rate']:,.0f} | median of 3 runs "
                     f"({b['low']:,.0f} to {b['high']:,.0f}), {threads}; peak {b['peak']:,.0f} MiB allocated |")
        if "one_thread" in b:
            lines.append(f"| the same, numba on one thread | {b['one_thread']:,.0f} | median of 3 runs |")
    lines += [
        "",
        "## Against the targets (ratios from this run)",
        "",
        "| target | measured | met |",
        "|---|---|---|",
        f"| backend=transitions ≤ 1.2× the transitions Machine by hand | "
        f"{costs['thymio_fsm backend=transitions'] / hand_tr:.2f}× | "
        f"{'yes' if costs['thymio_fsm backend=transitions'] / hand_tr <= 1.2 else 'no'} |",
        f"| backend=compiled ≤ 2× plain Python by hand | {costs['thymio_fsm backend=compiled'] / plain:.2f}× | "
        f"{'yes' if costs['thymio_fsm backend=compiled'] / plain <= 2 else 'no'} |",
        f"| numpy backend ({best_form}), N = 10,000, ≥ 10 M robot-ticks/s | {ctrl_rates[10_000, best_form] / 1e6:.1f} M | "
        f"{'yes' if ctrl_rates[10_000, best_form] >= 1e7 else 'no'} |",
        f"| batch sim with the controller ≥ 2 M robot-ticks/s (N = 10,000) | {bsim[10_000]['rate'] / 1e6:.2f} M | "
        f"{'yes' if bsim[10_000]['rate'] >= 2e6 else 'no'} |",
        f"| one-robot sim ≥ 3,000 simulated s per wall s | {sim['sim_s_per_wall_s']:,.0f} | "
        f"{'yes' if sim['sim_s_per_wall_s'] >= 3000 else 'no'} |",
        f"| one-robot sim, Enki-exact profile, ≥ 2,000 simulated s per wall s | {exact['exact']:,.0f} | "
        f"{'yes' if exact['exact'] >= 2000 else 'no'} |",
        "",
        "Round 2's targets (issue 12), from the same run:",
        "",
        "| target | measured | met |",
        "|---|---|---|",
        f"| numpy backend, N = 10,000, ≤ 1.2× the hand-vectorised square_track's cost | array code "
        f"{hand_vec / vec['array']:.2f}×" + (f", numba loop {hand_vec / vec['loop']:.2f}×" if has_loop else "")
        + f" | {'yes' if max(hand_vec / v for k, v in vec.items() if k != 'hand') <= 1.2 else 'no'} |",
        f"| numpy backend ({best_form}), N = 10,000, ≥ 15 M robot-ticks/s | {ours_vec / 1e6:.1f} M | "
        f"{'yes' if ours_vec >= 15e6 else 'no'} |",
        f"| batch sim with the controller, N = 10,000, ≥ 3 M robot-ticks/s | {_batch_measured(bsim[10_000])} | "
        f"{'yes' if bsim[10_000]['rate'] >= 3e6 else 'no'} |",
        f"| batch sim, N = 10,000, peak ≤ 100 MiB | {bsim[10_000]['peak']:,.0f} MiB | "
        f"{'yes' if bsim[10_000]['peak'] <= 100 else 'no'} |",
        f"| one-robot sim with the compiled controller ≥ 10,000 simulated s per wall s | {sim['sim_s_per_wall_s']:,.0f} | "
        f"{'yes' if sim['sim_s_per_wall_s'] >= 10000 else 'no'} |",
        # three decimals: a ratio that rounds to the bound must not read as met when it is not
        f"| backend=compiled ≤ 1.5× plain Python by hand | {costs['thymio_fsm backend=compiled'] / plain:.3f}× | "
        f"{'yes' if costs['thymio_fsm backend=compiled'] / plain <= 1.5 else 'no'} |",
        f"| backend=transitions ≤ 1.05× the transitions Machine by hand | "
        f"{costs['thymio_fsm backend=transitions'] / hand_tr:.3f}× | "
        f"{'yes' if costs['thymio_fsm backend=transitions'] / hand_tr <= 1.05 else 'no'} |",
        *stress_row(),
        "",
        "Anchors (the project's reference figures for other libraries and simulators, same machine kind): plain Python by hand 0.18 µs/tick, transitions by",
        "hand 6.3 µs, sismic 43 µs, python-statemachine 85 µs; plain controller vectorised with numpy, 10,000",
        "robots: 19 M robot-ticks/s; Enki stepped from Python ≈ 2,400 simulated s per wall s; IR-SIM ≈ 12,000",
        "steps/s. The hand-written baselines here implement the whole of square_track (12 states, 26 guarded",
        "transitions, debouncing, snapshots), which is why plain Python costs more than the anchors' 8-state",
        "controller.",
        "",
    ]
    if not args.quick:
        print("where the time goes ...", flush=True)
        lines += profile_lines(MACHINE, sim["sim_s_per_wall_s"], bsim[10_000]["rate"], bsim[10_000]["threads"]) + [""]
    text = "\n".join(lines)
    print(text)
    with open(args.out, "w") as fh:  # --quick too: a smoke run's table is worth keeping, and says it is one
        fh.write(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
