"""The numpy backend's compiled loop (thymio_fsm/backends/kernel.py) is its array code, to the last bit.

A batch ticks with either form and may switch at any tick, so every number of the loop (states,
fired transitions, commands, snapshots, state clocks, debounce counters, faults) must equal the
array code's, on random machines, on the shipped ones and across a switch mid-run.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import example, given, strategies as st

import thymio_fsm
from thymio_fsm.backends import jit, kernel as K
from thymio_fsm.backends.numpy import BatchController
from thymio_fsm.errors import ThymioFSMError
from thymio_fsm.lang import functions as F
from thymio_fsm.testing import machines, sensor_traces
from tests.support.budget import budget
from tests.support import MACHINES

pytestmark = pytest.mark.skipif(jit.numba is None, reason="numba is not installed (the fast extra)")
SHIPPED = {p.name: thymio_fsm.load_spec(p) for p in sorted(MACHINES.glob("*.yaml"))}


def memory(b: BatchController):
    return (b.si.copy(), b.fired.copy(), b.fires, b.snap.copy(), b.held.copy(), b.entered_t.copy(),
            b.entered_tick.copy(), list(b.faults))


def run(spec, traces, kernel, switch_at=None):
    """Every tick's (v, w, memory) for robots fed ``traces`` (one per robot), or where it raised."""
    n = len(traces)
    b = BatchController(spec, n, kernel=kernel if switch_at is None else False)
    out = []
    for k in range(len(traces[0])):
        if k == switch_at:
            b._kernel = K.build(b.plan)
        ground = np.array([tr[k].ground for tr in traces], dtype=float)
        pose = np.array([tr[k].pose for tr in traces])
        inputs = np.array([tr[k].inputs for tr in traces], dtype=float) if spec.inputs else None
        try:
            v, w = b.step(traces[0][k].t, ground, pose, inputs)
        except ThymioFSMError as exc:
            out.append(("raised", str(exc)))
            break
        out.append((v.copy(), w.copy(), *memory(b)))
    return out, b


def equal(a, b) -> bool:
    """Bit for bit, signed zeros included; a NaN equals a NaN whatever its sign bit (x86 makes
    invalid operations' NaNs negative, Python's float('nan') is positive: neither is observable)."""
    if not isinstance(a, np.ndarray):
        return a == b
    if a.dtype.kind != "f":
        return a.dtype == b.dtype and np.array_equal(a, b)
    num = ~np.isnan(a)
    return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True) and \
        np.array_equal(np.signbit(a[num]), np.signbit(b[num]))


def agree(spec, traces, switch_at=None):
    slow, _ = run(spec, traces, False)
    fast, b = run(spec, traces, True, switch_at)
    assert b.kernel == K.loopable(b.plan), "the loop was compiled, unless the machine calls tan or atan2 or lights LEDs"
    assert len(slow) == len(fast)
    for k, (s, f) in enumerate(zip(slow, fast)):
        assert len(s) == len(f) and all(equal(x, y) for x, y in zip(s, f)), f"tick {k}: {s} vs {f}"


@pytest.mark.conformance  # 10 s of numba compiling: in the conformance run (CI), out of the default one
@budget(ci=5, dev=40, soak=400)  # each new machine costs numba 1 to 4 s to compile
@given(st.data())
@pytest.mark.filterwarnings("ignore:machine .* which have no loop form")  # a drawn machine may call tan
def test_the_loop_is_the_array_code_on_random_machines(data):
    spec = thymio_fsm.loads_spec(data.draw(machines(max_states=4, outputs=False)))
    traces = [data.draw(sensor_traces(spec, length=60)) for _ in range(3)]
    agree(spec, traces)


# a numba compile of every shipped machine (about 30 s): with the conformance suite (-m conformance,
# which CI runs), out of the default run's 10 minutes; the random machines' test below stays in it
@pytest.mark.conformance
@budget(ci=25, dev=150, soak=1500)
@given(st.sampled_from(sorted(SHIPPED)), st.data(), st.integers(0, 199))  # a tick of the 200
def test_the_loop_is_the_array_code_on_the_shipped_machines_even_switched_mid_run(name, data, switch_at):
    spec = SHIPPED[name]
    traces = [data.draw(sensor_traces(spec, length=200)) for _ in range(3)]
    agree(spec, traces, switch_at=switch_at)


# each form of the one table, on the values where forms part: NaN, infinities, signed zeros, the edges
EDGES = [0.0, -0.0, 1.0, -1.0, 0.5, -2.5, math.pi, -math.pi, 3 * math.pi, 1e300, -1e-300, math.inf, -math.inf,
         math.nan, 1023.0, 7.0]


@pytest.mark.parametrize("name", sorted(K.FORMS))
def test_each_function_with_a_loop_form_equals_its_array_form(name):
    f = F.TABLE[name]
    fn = K._helpers()[F.helper(name)]
    args = np.array(np.meshgrid(*[EDGES] * len(f.args))).reshape(len(f.args), -1)
    with np.errstate(all="ignore"):
        want = np.asarray(f.vector(*args), dtype=float)
    got = np.array([fn(*col) for col in args.T], dtype=float)
    assert equal(got, want), [(tuple(args[:, i]), got[i], want[i]) for i in np.flatnonzero(~((got == want) | (
        np.isnan(got) & np.isnan(want))))][:5]


@pytest.mark.parametrize("op,array", [("_div", np.divide), ("_mod", np.fmod), ("_wrap", F.wrap_np),
                                      ("_hypot", np.hypot)])
def test_the_operators_loop_forms_equal_their_array_forms(op, array):
    fn = K._helpers()[op]
    n_args = 1 if op == "_wrap" else 2
    args = np.array(np.meshgrid(*[EDGES] * n_args)).reshape(n_args, -1)
    with np.errstate(all="ignore"):
        want = np.asarray(array(*args), dtype=float)
    got = np.array([fn(*col) for col in args.T], dtype=float)
    assert equal(got, want)


def test_a_shared_param_and_a_per_robot_one_reach_the_loop():
    spec = SHIPPED["square_track.yaml"]
    speeds = [0.005, 0.01, 0.02, 0.05]
    b = BatchController(spec, 4, {"exit_speed": speeds}, kernel=True)
    assert b.kernel and np.array_equal(b._P[list(spec.params).index("exit_speed")], speeds)
    a = BatchController(spec, 4, {"exit_speed": speeds}, kernel=False)
    rng = np.random.default_rng(0)
    for k in range(300):
        ground = rng.choice([862.0, 730.0, 1023.0], size=(4, 2))
        pose = rng.normal(0, 0.3, size=(4, 3))
        assert all(np.array_equal(x, y) for x, y in zip(a.step(k * 0.1, ground, pose), b.step(k * 0.1, ground, pose)))
        assert np.array_equal(a.si, b.si)


def test_auto_compiles_once_the_batch_has_spent_its_time_in_the_array_code(monkeypatch, tmp_path):
    monkeypatch.setenv("THYMIO_FSM_CACHE", str(tmp_path))  # a cache folder no process has used
    spec = SHIPPED["line_follower.yaml"]
    source = K.generate(BatchController(spec, 1, kernel=False).plan)
    K._compiled.pop(source, None)
    b = BatchController(spec, 2)
    assert not b.kernel, "a fresh machine starts with the array code"
    monkeypatch.setattr(BatchController, "JIT_AFTER", 0.0)
    b.step(0.0, np.full((2, 2), 862.0), np.zeros((2, 3)))
    assert b.kernel, "and compiles once it has spent JIT_AFTER seconds there"
    assert BatchController(spec, 3).kernel, "a machine this process compiled starts compiled"
    K._compiled.pop(source)  # as for a later process: only the cache folder remembers it
    assert K.on_disk(b.plan) and BatchController(spec, 3).kernel, "one an earlier process compiled, too"
    monkeypatch.setenv("THYMIO_FSM_CACHE", str(tmp_path / "other"))
    K._compiled.pop(source)
    assert not K.on_disk(b.plan) and not BatchController(spec, 3).kernel


def test_without_numba_a_batch_keeps_its_array_code():
    with jit.pure():
        b = BatchController(SHIPPED["square_track.yaml"], 2, kernel=True)
    assert not b.kernel
    v, w = b.step(0.0, np.full((2, 2), 862.0), np.zeros((2, 3)))
    assert v.shape == (2,) and np.isfinite(v).all()


def test_a_failed_compile_warns_and_keeps_the_array_code(monkeypatch):
    spec = thymio_fsm.loads_spec("states:\n  q0:\n    drive: {v: 0.05, w: 0.25}\n")
    def broken(**kw):
        raise RuntimeError("no LLVM here")
    monkeypatch.setattr(jit.numba, "njit", broken)
    with pytest.warns(RuntimeWarning, match="could not compile the batch kernel of machine"):
        b = BatchController(spec, 2, kernel=True)
    assert not b.kernel
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v, w = b.step(0.0, np.full((2, 2), 862.0), np.zeros((2, 3)))
    assert np.array_equal(v, [0.05, 0.05]) and np.array_equal(w, [0.25, 0.25])


@pytest.mark.parametrize("name", sorted(set(F.TABLE) - set(K.FORMS)))
def test_a_machine_calling_a_function_without_a_loop_form_keeps_the_array_code(name):
    """tan and atan2: numpy's array forms part from libm's in the last bit on AVX-512 CPUs."""
    call = f"{name}(yaw)" if len(F.TABLE[name].args) == 1 else f"{name}(y, x)"
    spec = thymio_fsm.loads_spec(f"states:\n  q0:\n    drive: {{v: 0.05, w: 0}}\n    transitions:\n"
                                 f"      - {{to: q0, when: \"{call} > 0.5\"}}\n")
    with pytest.warns(UserWarning, match=f"calls {name}, which have no loop form"):  # asked for, and said why not
        assert not BatchController(spec, 2, kernel=True).kernel
    assert set(K.FORMS) < set(F.TABLE) and {"cos", "sin", "hypot", "wrap_angle"} <= set(K.FORMS)


_LOAD = """
import thymio_fsm
b = thymio_fsm.load_batch({path!r}, 2, kernel=True)
print(b.kernel, len(b._kernel.stats.cache_hits))
"""


def test_a_machine_compiles_once_and_later_processes_load_it_from_the_cache(tmp_path):
    """The loop is kept in THYMIO_FSM_CACHE (numba's cache, keyed by the source, this module and the
    versions): the first process compiles it, the next finds it there."""
    import os
    import subprocess
    import sys
    env = {**os.environ, "THYMIO_FSM_CACHE": str(tmp_path)}
    code = _LOAD.format(path=str(MACHINES / "line_follower.yaml"))
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    second = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert first.stdout.split() == ["True", "0"], first.stderr
    assert second.stdout.split() == ["True", "1"], second.stderr
    (loop,) = (tmp_path / "kernels").glob("loop_*.py")
    assert loop.read_text().startswith("# generated by thymio_fsm/backends/kernel.py")


def test_a_cache_that_cannot_be_written_compiles_in_memory(tmp_path, monkeypatch):
    blocked = tmp_path / "a_file"
    blocked.write_text("not a folder")
    monkeypatch.setenv("THYMIO_FSM_CACHE", str(blocked))
    assert K.cache_dir() is None
    spec = thymio_fsm.loads_spec("states:\n  q0:\n    drive: {v: 0.04, w: 0.5}\n")
    b = BatchController(spec, 2, kernel=True)
    assert b.kernel
    v, w = b.step(0.0, np.full((2, 2), 862.0), np.zeros((2, 3)))
    assert np.array_equal(v, [0.04, 0.04]) and np.array_equal(w, [0.5, 0.5])


def test_a_cached_module_that_was_changed_is_rewritten_before_it_is_loaded(tmp_path, monkeypatch):
    """The cache folder is not trusted: a loop's module is loaded only when its text is exactly what
    this process generates."""
    monkeypatch.setenv("THYMIO_FSM_CACHE", str(tmp_path))
    spec = thymio_fsm.loads_spec("states:\n  q0:\n    drive: {v: 0.03, w: 0.2}\n")
    plan = BatchController(spec, 1, kernel=False).plan
    source = K.generate(plan)
    K._from_disk(source, str(tmp_path))
    (loop,) = tmp_path.glob("loop_*.py")
    good = loop.read_text()
    loop.write_text(good.replace("V[i] = v", "V[i] = 9.0 * v"))
    fn = K._from_disk(source, str(tmp_path))
    assert loop.read_text() == good
    V, W = np.zeros(1), np.zeros(1)
    fn(0.0, 0.0, 1, np.zeros((1, 3)), np.full((1, 2), 862.0), np.zeros(1024, dtype=np.int64), np.empty((0, 1)),
       np.zeros((0, 4, 1)), np.empty((0, 1)), np.empty((0, 1)), np.zeros((1, 1)), np.empty((0, 1)), np.zeros(1, dtype=np.int64),
       np.zeros(1), np.zeros(1, dtype=np.int64),
       np.zeros(1, dtype=np.int64), V, W, 1.0, 1.0)
    assert V[0] == 0.03 and W[0] == 0.2


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -1e-300, 1023.0000000000001, -0.5])
def test_the_compiled_observation_check_is_the_predicates(bad):
    """Every robot's readings in 0..1023 and pose finite, or not, as observe.readings_ok and finite
    say, on the edges: then the check that names the field and the robots runs as before."""
    from thymio_fsm.observe import finite, readings_ok
    ok = K.observation_check()
    ground, pose = np.full((4, 2), 1023.0), np.zeros((4, 3))
    ground[0] = [0.0, -0.0]
    assert ok(ground, pose) and readings_ok(ground).all() and finite(pose).all()
    for where in ("ground", "pose"):
        g, p = ground.copy(), pose.copy()
        (g if where == "ground" else p)[2, 1] = bad
        with np.errstate(invalid="ignore"):
            want = bool(readings_ok(g).all() and finite(p).all())
        assert ok(g, p) is want and ok(g[:, ::-1], p[::-1]) is want  # any layout
        b = BatchController(SHIPPED["square_track.yaml"], 4, kernel=True)
        if want:
            b.step(0.0, g, p)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # a bad value is an error naming it, and no numpy warning
                with pytest.raises(ThymioFSMError, match=r"robots \[2\]"):
                    b.step(0.0, g, p)
