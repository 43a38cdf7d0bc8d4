"""Issue 25's plot findings: the PNG names every lap (or has a colour bar), says which simulator and
robot made the run, labels its axes in units, and outlines the state trail so red shows on red."""
from __future__ import annotations

import pytest

import thymio_fsm
from sim.view.plot import MAX_LAP_ENTRIES, run_figure
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import load_track
from tests.support import MACHINES


def square_run(laps):
    ctrl = thymio_fsm.load(MACHINES / "square_track.yaml")
    return simulate(ctrl, load_track("square"), load_robot("thymio2_point"), seed=0, laps=laps,
                    max_time=150 * laps)


@pytest.fixture(scope="module")
def three():
    return square_run(3)


def test_the_legend_names_every_lap_and_the_title_the_simulator(three):
    fig, ax = run_figure(three, machine="square_track")
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert [lb.split(":")[0] for lb in labels[:3]] == ["lap 1", "lap 2", "lap 3"]  # it listed the first and last
    assert "thymio2_point, kinematic simulator" in ax.get_title()
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")


def test_more_laps_than_a_legend_holds_get_a_colour_bar():
    run = square_run(MAX_LAP_ENTRIES + 1)
    fig, ax = run_figure(run)
    bars = [a for a in fig.axes if a is not ax]
    assert len(bars) == 1 and bars[0].get_ylabel().startswith("lap (")
    assert not any(t.get_text().startswith("lap ") for t in ax.get_legend().get_texts())


def test_the_state_trail_is_outlined_so_it_shows_on_any_floor(three):
    fig, ax = run_figure(three, by_state=True)
    trails = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 1 and ln.get_linestyle() == "-"]
    assert trails and all(ln.get_path_effects() for ln in trails)


def test_the_sweep_plot_has_units_on_its_axes_and_the_machines_name(tmp_path, monkeypatch):
    from sim.studies import sweep as S
    seen = {}
    real = S.plot

    import matplotlib.figure
    save = matplotlib.figure.Figure.savefig

    def keep(fig, path, *a, **k):
        ax = fig.axes[0]
        seen.update(x=ax.get_xlabel(), y=ax.get_ylabel(), title=ax.get_title())
        return save(fig, path, *a, **k)
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", keep)
    sw = S.Sweep(str(MACHINES / "square_track.yaml"), (("exit_speed", (0.01, 0.02)), ("turn_rate", (0.5, 1.0))), 1, 1)
    summary = [{"good_fraction": 1.0, "low": 0.5, "high": 1.0, "exit_speed": a, "turn_rate": b}
               for a in (0.01, 0.02) for b in (0.5, 1.0)]
    assert real(sw, summary, str(tmp_path / "s.png"))
    assert seen["x"] == "turn_rate (rad/s)" and seen["y"] == "exit_speed (m/s)"
    assert seen["title"].startswith("square_track on square") and ".yaml" not in seen["title"]
