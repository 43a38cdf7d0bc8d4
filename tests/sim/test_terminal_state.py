"""Issue 25, finding 3: a ``terminal: true`` state ends a run, in both simulators, and says so.

Before, a machine that stopped in ``done`` at t = 120 s ran on to 1800 s, and the viewer's chart
was 93 % flat line.
"""
from __future__ import annotations

import os

import pytest

import thymio_fsm
from tests.support import ROOT as _ROOT
from sim.engine.batch import simulate_batch
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import load_track
from thymio_fsm.cli import main

ROOT = str(_ROOT)  # the repository
def stopping_machine(tmp_path, after_s=40.0):
    path = tmp_path / "stops.yaml"
    path.write_text(f"""
extends: {os.path.join(ROOT, "machines", "square_track.yaml")}
name: stops
always:  # a variant's 'always' replaces the base's: square_track's safety net, then the stop
  - to: out_of_bounds
    when: left == floor and right == floor
    do: [snapshot floor_start]
    except: [look_around, seek, out_of_bounds, done]
  - to: done
    when: t >= {after_s}
states:
  done: {{terminal: true}}
""")
    return str(path)


def test_a_run_ends_on_the_tick_its_machine_enters_a_terminal_state(tmp_path):
    machine = stopping_machine(tmp_path)
    run = simulate(thymio_fsm.load(machine), load_track("square"), load_robot("thymio2"), seed=0, laps=10,
                   max_time=600)
    assert run.trace.state[-1] == "done" and "done" not in run.trace.state[:-1]
    assert run.summary["stopped_in"] == "done"
    assert run.summary["sim_time_s"] == pytest.approx(40.0, abs=0.11)


def test_the_batch_simulator_ends_it_on_the_same_tick_with_the_same_laps(tmp_path):
    machine = stopping_machine(tmp_path, after_s=130.0)
    track, robot = load_track("square"), load_robot("thymio2")
    runs = [simulate(thymio_fsm.load(machine), track, robot, seed=s, laps=10, max_time=600) for s in (0, 1)]
    batch = simulate_batch(thymio_fsm.load_spec(machine), track, robot, seeds=[0, 1], laps=10, max_time=600)
    for i, run in enumerate(runs):
        assert batch.good[i] == [lap.good for lap in run.laps]
        assert batch.sim_time[i] == pytest.approx(run.summary["sim_time_s"])


def test_run_says_the_machine_stopped(tmp_path, capsys):
    assert main(["run", stopping_machine(tmp_path), "--laps", "3"]) == 0
    out = capsys.readouterr().out
    assert "stopped in terminal state 'done' at t = 40" in out
