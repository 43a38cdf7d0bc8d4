"""Issue 26's small contracts: a registered backend is not replaced by accident; the version is the
package's; importing the library changes no one's logging; the fuzzed machines use every variable."""
from __future__ import annotations

import pathlib
import subprocess
import sys
from importlib.metadata import version

import pytest
from hypothesis import HealthCheck, given, settings

import thymio_fsm
from thymio_fsm.lang import expr as E
from thymio_fsm.testing import machines


def test_a_registered_backend_is_replaced_only_when_asked():
    with pytest.raises(thymio_fsm.UsageError, match="'transitions' is registered already"):
        thymio_fsm.register_backend("transitions", "my_package.backend:Mine")
    assert thymio_fsm._REGISTRY["transitions"] == "thymio_fsm.backends.transitions:Controller"
    thymio_fsm.register_backend("transitions", "thymio_fsm.backends.transitions:Controller")  # the same: fine
    thymio_fsm.register_backend("spare", "thymio_fsm.backends.compiled:Controller")
    try:
        thymio_fsm.register_backend("spare", "thymio_fsm.backends.transitions:Controller", replace=True)
        assert thymio_fsm._REGISTRY["spare"].endswith("transitions:Controller")
    finally:
        thymio_fsm._REGISTRY.pop("spare")
        thymio_fsm.BACKENDS = tuple(thymio_fsm._REGISTRY)


def test_the_version_is_the_installed_packages():
    assert thymio_fsm.__version__ == version("thymio_fsm")


def test_importing_sets_no_logger_level():
    code = ("import logging, thymio_fsm, thymio_fsm.backends.transitions; "
            "print(logging.getLogger('transitions.core').level)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "0", out.stderr


def test_the_fuzzed_machines_use_every_variable_of_the_language():
    # ticks_in_state was never drawn (Dims.TICKS was not among the drawn dimensions), so a backend
    # without state clocks passed the conformance suite
    seen = set()

    @settings(max_examples=60, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(machines())
    def collect(doc):
        seen.update(v for v in E.VARIABLES if v in doc)
    collect()
    assert seen == set(E.VARIABLES)


def _modules():
    import importlib
    import pkgutil

    import sim
    from sim import _moved
    aliases = {f"sim.{p.stem}" for p in pathlib.Path(sim.__file__).parent.glob("*.py")
               if "alias(__name__" in p.read_text()}  # the flat names of 0.1 (sim/_moved.py): not modules of their own
    assert aliases and _moved.REMOVED_IN
    for pkg in (thymio_fsm, sim):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if info.name in aliases:
                continue
            try:
                yield importlib.import_module(info.name)
            except ImportError:  # an optional extra that is not installed
                continue


def test_every_error_the_library_and_the_simulator_define_is_a_thymio_fsm_error():
    from thymio_fsm.errors import ThymioFSMError
    outside = [f"{m.__name__}.{name}" for m in _modules() for name, obj in vars(m).items()
               if isinstance(obj, type) and issubclass(obj, BaseException) and obj.__module__ == m.__name__
               and not name.startswith("_")  # private control flow, caught where it is raised (yamlio._Abort)
               and not issubclass(obj, ThymioFSMError)]
    assert outside == []  # ExprError, DimensionError, UnitError, SweepError, EnkiMissing were


def test_one_place_prints_an_error_and_picks_its_code():
    import pathlib
    root = pathlib.Path(thymio_fsm.__file__).parent.parent
    printers = [str(p.relative_to(root)) for d in ("thymio_fsm", "sim") for p in (root / d).rglob("*.py")
                if 'print(f"thymio-fsm: error:' in p.read_text() or "print(\"thymio-fsm: error:" in p.read_text()]
    assert printers == ["thymio_fsm/cli.py"]


def test_an_internal_error_has_its_own_exit_code(monkeypatch, capsys):
    from thymio_fsm import cli
    from thymio_fsm.cliargs import EXIT_INTERNAL

    def broken(args):
        raise RuntimeError("a bug")
    real = cli.build_parser

    def parser():
        p = real()
        p._subparsers._group_actions[0].choices["validate"].set_defaults(func=broken)
        return p
    monkeypatch.setattr(cli, "build_parser", parser)
    assert cli.main(["validate", "x.yaml"]) == EXIT_INTERNAL == 70
    assert "internal error: RuntimeError: a bug" in capsys.readouterr().err


def test_a_track_without_a_centre_line_says_so_in_one_way():
    import numpy as np

    from sim.engine.batch import simulate_batch
    from sim.judge.places import sample_starts
    from sim.world.robot import load_robot
    from sim.world.track import NoCentreline, load_track
    from tests.support import MACHINES
    track = load_track("mat")
    track.centreline, track.stretches = None, ()
    spec = thymio_fsm.load_spec(MACHINES / "square_track.yaml")
    for call in (lambda: simulate_batch(spec, track, load_robot("thymio2"), seeds=[0], laps=1),
                 lambda: sample_starts(track, "lane", "any", 1, np.random.default_rng(0))):
        with pytest.raises(NoCentreline, match="has no centre-line, so it cannot"):
            call()


def test_every_function_has_a_loop_form_or_a_reason():
    from thymio_fsm.backends import kernel as K
    from thymio_fsm.lang import functions as F
    assert set(K.FORMS) | set(K.NO_LOOP_FORM) == set(F.TABLE)
    assert not set(K.FORMS) & set(K.NO_LOOP_FORM)
    # the kernel's forms are the table's own: one table, no second one to forget
    assert all(K.FORMS[n] is f.loop for n, f in F.TABLE.items() if callable(f.loop))
    # a function without a loop form (or a reason), or whose loop form parts from its scalar form, is refused
    cube = F.TABLE["abs"]._replace(name="cube", scalar=lambda a: a ** 3, vector=lambda a: a ** 3,
                                   loop=None, reference=lambda a: a ** 3)
    with pytest.raises(RuntimeError, match="'cube' needs a loop form for the batch kernel, or a string saying why"):
        F.add(cube)
    with pytest.raises(RuntimeError, match="'cube' has a loop form giving 0.3 where the scalar form gives 0.0269"):
        F.add(cube._replace(loop=lambda a: a))
    assert "cube" not in F.TABLE and "cube" not in K.FORMS


def test_asking_for_the_loop_of_a_machine_that_cannot_have_one_warns():
    from thymio_fsm.backends import jit
    from thymio_fsm.backends.numpy import BatchController
    if jit.numba is None:
        pytest.skip("numba is not installed: there is no loop to ask for")
    doc = "states:\n  s:\n    drive: {v: 0.01 * tan(0.3), w: 0}\n    terminal: true\n"
    spec = thymio_fsm.loads_spec(doc)
    with pytest.warns(UserWarning, match=r"calls tan, which have no loop form \(numpy's SVML tangent"):
        batch = BatchController(spec, 2, kernel=True)
    assert batch.kernel is False


def test_every_module_says_what_it_exports():
    modules = list(_modules())
    lacking = [m.__name__ for m in modules if not hasattr(m, "__all__") and not m.__name__.endswith("__init__")
               and any(not n.startswith("_") and getattr(v, "__module__", None) == m.__name__
                       for n, v in vars(m).items())]
    assert lacking == []
    undefined = [f"{m.__name__}.{n}" for m in modules for n in getattr(m, "__all__", ()) if not hasattr(m, n)]
    assert undefined == []


@pytest.mark.parametrize("old, new", [("sim.run", "sim.engine.run"), ("sim.track", "sim.world.track"),
                                      ("sim.robot", "sim.world.robot"), ("sim.batch", "sim.engine.batch"),
                                      ("sim.strategies", "sim.judge.strategies"), ("sim.places", "sim.judge.places"),
                                      ("sim.workers", "sim.engine.workers"), ("sim.enki", "sim.engine.enki"),
                                      ("sim.track_kinds", "sim.world.track_kinds")])
def test_the_flat_names_of_0_1_still_work_with_a_warning_and_are_the_new_modules(old, new):
    import importlib
    import sys
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {new} in 0.2; the old name goes in 0.3"):
        module = importlib.import_module(old)
    assert module is importlib.import_module(new)


def test_the_names_most_users_want_are_on_the_sim_package():
    import sim
    from sim.engine.run import simulate
    from sim.world.track import load_track
    assert sim.simulate is simulate and sim.load_track is load_track
    assert set(sim.__all__) >= {"simulate", "simulate_batch", "load_track", "load_robot", "start_poses"}
    with pytest.raises(AttributeError, match="has no attribute 'nothing'"):
        sim.nothing
