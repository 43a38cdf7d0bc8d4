"""The run viewer (``--html``), driven in headless Chromium: it loads without console errors and
without a single network request, and shows the robot's pose and state at the tick it is sent to.

Chromium is Debian's package (apt-get install chromium; .ci/run installs it); without it the
browser tests are skipped, and the page's own checks below still run.
"""
from __future__ import annotations

import math
import re
import shutil
import subprocess

import pytest

import thymio_fsm
from sim.view.html import png_data_url, render, run_data, write_html
from sim.world.robot import load_robot
from sim.engine.run import simulate
from sim.world.track import load_track
from tests.support import MACHINES

CHROMIUM = next((p for p in (shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome")) if p), None)
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")


@pytest.fixture(scope="module")
def run():
    ctrl = thymio_fsm.load(MACHINES / "square_track.yaml")
    return simulate(ctrl, load_track("square"), load_robot("thymio2"), seed=3, laps=2, max_time=400)


@pytest.fixture(scope="module")
def page(run, tmp_path_factory):
    path = tmp_path_factory.mktemp("viewer") / "run.html"
    write_html(run, str(path), machine="square_track", overrides={"exit_speed": 0.01})
    return path


def browse(path, tick: int | None = None, zoom: str | None = None):
    """(DOM after load, Chromium's log) for the page, sent to ``tick`` (and its chart zoomed) by its URL."""
    url = path.resolve().as_uri() + (f"#tick={tick}" if tick is not None else "") + (f"&zoom={zoom}" if zoom else "")
    out = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr",
                          "--v=0", "--virtual-time-budget=3000", "--dump-dom", url],
                         capture_output=True, text=True, timeout=120)
    return out.stdout, out.stderr


def shown(dom: str, key: str) -> str:
    m = re.search(rf'<b id="{key}">([^<]*)</b>', dom)
    assert m, f"the page shows no {key}"
    return m.group(1)


def console_problems(log: str) -> list[str]:
    """Console messages and blocked requests in Chromium's log (its own dbus noise is not the page's)."""
    return [ln for ln in log.splitlines() if "CONSOLE" in ln or "Refused to" in ln or "net::ERR" in ln]


@needs_chromium
def test_the_page_shows_the_pose_and_state_of_the_tick_it_is_sent_to(run, page):
    k = 437  # after two corners: the unwrapped yaw is past 180 deg, and the page shows it wrapped
    dom, log = browse(page, k)
    assert console_problems(log) == []
    assert re.search(r'<div id="errors">\s*</div>', dom), "the page reported an error"
    assert shown(dom, "tick") == str(k)
    assert shown(dom, "state") == run.trace.state[k]
    assert float(shown(dom, "x")) == pytest.approx(run.trace.x[k], abs=6e-4)
    assert float(shown(dom, "y")) == pytest.approx(run.trace.y[k], abs=6e-4)
    wrapped = (math.degrees(run.trace.yaw[k]) + 180) % 360 - 180
    assert float(shown(dom, "yaw")) == pytest.approx(wrapped, abs=0.06) and -180 <= wrapped < 180
    assert shown(dom, "time") == f"{run.trace.t[k]:.2f}"
    rows = re.findall(r'<tr class="(good|bad)">', dom)
    assert rows == ["good" if lap.good else "bad" for lap in run.laps], "one row per lap"


@needs_chromium
def test_the_chart_zooms_to_a_window_of_time_and_keeps_it_inside_the_run(run, page):
    # issue 25: a 10-lap run was squashed into 600 px with no way to zoom
    dom, log = browse(page, 5, zoom="100,150")
    assert console_problems(log) == [] and re.search(r'<div id="errors">\s*</div>', dom)
    assert re.search(r'<span id="window">100.0 to 150.0</span>', dom)
    end = run.trace.t[-1]
    dom, _ = browse(page, 5, zoom=f"{end - 5},{end + 100}")  # past the end: the window slides back in
    lo, hi = map(float, re.search(r'<span id="window">([\d.]+) to ([\d.]+)</span>', dom).groups())
    assert hi == pytest.approx(end, abs=0.05) and lo >= 0 and hi - lo >= 1


def test_the_page_draws_the_robot_to_scale_and_the_machines_colours(run):
    from sim.view.html import run_data
    from sim.world.robot import THYMIO_HULL
    data = run_data(run, "square_track", colours={"blue": 800, "red": 650, "floor": 938})
    assert data["outline"] == [list(p) for p in THYMIO_HULL]  # thymio2 gives none: the Thymio II's hull
    assert data["sensor_xy"] == [[pytest.approx(0.072), pytest.approx(0.0115)], [pytest.approx(0.072), pytest.approx(-0.0115)]]
    assert data["colours"] == {"blue": 800, "red": 650, "floor": 938}
    assert data["colours_from"] == "machine square_track's colours"
    assert run_data(run)["colours_from"] == "track square's colours"
    assert data["title"].endswith("thymio2, kinematic simulator")


@pytest.fixture(scope="module")
def lit(tmp_path_factory):
    """A run of the firmware's line follower, whose LEDs change as it steers, and its page."""
    ctrl = thymio_fsm.load(MACHINES / "firmware_line.yaml", backend="compiled")
    run = simulate(ctrl, load_track("oval"), load_robot("thymio2"), seed=1, laps=1, max_time=60)
    path = tmp_path_factory.mktemp("lit") / "run.html"
    write_html(run, str(path), machine="firmware_line")
    return run, path


@needs_chromium
def test_the_page_shows_the_leds_of_the_tick_it_is_sent_to(lit):
    run, path = lit
    circles = [tuple(row[9:]) for row in run.trace.leds.tolist()]
    k = next(i for i in range(200, len(circles)) if circles[i] != circles[200])  # the circle has just changed
    dom, log = browse(path, k)
    assert console_problems(log) == [] and re.search(r'<div id="errors">\s*</div>', dom)
    row = run.trace.leds[k].tolist()
    assert shown(dom, "leds") == (f"top {','.join(map(str, row[:3]))} \u00b7 bottom {','.join(map(str, row[3:6]))} / "
                                  f"{','.join(map(str, row[6:9]))} \u00b7 circle {','.join(map(str, row[9:]))}")


def test_the_data_keeps_the_leds_where_they_change_and_every_sound(lit):
    run, _ = lit
    data = run_data(run, "firmware_line")
    changes = data["leds"]
    assert changes[0][0] == 0 and all(a[1] != b[1] for a, b in zip(changes, changes[1:]))
    at = {k: row for k, row in changes}
    last = None
    for k, row in enumerate(run.trace.leds.tolist()):  # every tick's row is the last change at or before it
        last = at.get(k, last)
        assert last == row, k
    assert data["sounds"] is None  # the firmware's line follower plays none
    beep = thymio_fsm.loads("states:\n  go:\n    drive: {v: 0.05}\n    on_enter: [sound system 3]\n"
                            "    leds: {top: [0, 0, 32]}\n")
    run2 = simulate(beep, load_track("square"), load_robot("thymio2"), seed=0, laps=None, max_time=1)
    assert run_data(run2)["sounds"] == [[0, "system 3"]] and run_data(run2)["leds"] == [[0, [0, 0, 32] + [0] * 14]]


@needs_chromium
def test_a_page_that_asks_for_anything_from_the_network_is_caught(page, tmp_path):
    # the check above can fail: the same page with one remote image in it is reported
    bad = tmp_path / "bad.html"
    bad.write_text(page.read_text().replace("</body>", '<img src="http://192.0.2.1/x.png"></body>'))
    _, log = browse(bad)
    assert any("Refused to" in ln or "CONSOLE" in ln for ln in console_problems(log)), log[-2000:]


def test_the_page_is_one_file_that_names_no_address(page):
    text = page.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text), "nothing is fetched"
    assert "default-src 'none'" in text, "and the browser is told to refuse any request"
    assert "<script src" not in text and "<link" not in text


def test_the_data_holds_every_tick_and_closes_no_script_early(run):
    data = run_data(run, "square_track")
    n = len(run.trace.t)
    assert all(len(data[k]) == n for k in ("t", "x", "y", "yaw", "ox", "oy", "oyaw", "state", "v", "w"))
    assert [s["name"] for s in data["states"]][:1] == [run.trace.state[0]]
    data["title"] = "</script><b>x */ /*SCRIPT*/ <!-- &amp;"
    html = render(data)
    # the page's two script elements close, and nothing else does: the title is escaped as HTML in
    # <title> and <h1>, spelt with \\u003c inside the JSON, and a placeholder in it stays text
    assert html.count("</script>") == 2 and "&lt;/script&gt;" in html and "\\u003c/script\\u003e" in html
    import json
    import re
    blob = re.search(r'<script id="run-data" type="application/json">(.*?)</script>', html, re.S).group(1)
    assert json.loads(blob)["title"] == data["title"] and "<" not in blob
    assert html.count("function") == render(run_data(run, "square_track")).count("function")  # the script once


def test_png_data_url_is_a_png_of_the_right_size():
    import base64
    import struct

    import numpy as np
    url = png_data_url(np.zeros((3, 5, 3)))
    raw = base64.b64decode(url.split(",", 1)[1])
    assert raw[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", raw[16:24]) == (5, 3)


def test_run_html_from_the_command_line(tmp_path):
    from thymio_fsm.cli import main
    out = tmp_path / "run.html"
    assert main(["run", str(MACHINES / "square_track.yaml"), "--laps", "1", "--html", str(out)]) == 0
    assert out.stat().st_size > 10_000 and "square_track on square" in out.read_text()
    if CHROMIUM:  # the page the command wrote, driven in the browser
        dom, log = browse(out, 50)
        assert console_problems(log) == [] and shown(dom, "tick") == "50" and shown(dom, "state")
    assert main(["run", str(MACHINES / "square_track.yaml"), "--laps", "1", "--html", str(tmp_path / "x.htm")]) == 2


def test_replay_html_shows_both_decisions_where_they_differ(tmp_path):
    from thymio_fsm.cli import main
    trace, page = tmp_path / "run.csv", tmp_path / "replay.html"
    assert main(["run", str(MACHINES / "square_track.yaml"), "--laps", "1", "--trace", str(trace)]) == 0
    assert main(["replay", str(MACHINES / "square_track.yaml"), str(trace), "--set", "exit_speed=0.02",
                 "--html", str(page)]) == 1, "an edit that decides differently exits 1"
    import json
    data = json.loads(re.search(r'<script id="run-data" type="application/json">(.*?)</script>',
                                page.read_text(), re.S).group(1).replace("<\\/", "</"))
    first = data["differences"][0]
    assert "v=0.01" in first["recorded"] and "v=0.02" in first["replayed"]
    if CHROMIUM:
        dom, log = browse(page, first["tick"])
        assert console_problems(log) == []
        assert shown(dom, "tick") == str(first["tick"])
        assert re.search(r'class="diff-new">[^<]*v=0\.02', dom), "the replayed decision is on the page"


@pytest.fixture(scope="module")
def boxed(tmp_path_factory):
    """square_obstacles going round square_box's box, and its page."""
    ctrl = thymio_fsm.load(MACHINES / "square_obstacles.yaml", backend="compiled")
    run = simulate(ctrl, load_track("square_box"), load_robot("thymio2"), seed=0, laps=1, max_time=120)
    path = tmp_path_factory.mktemp("boxed") / "run.html"
    write_html(run, str(path), machine="square_obstacles")
    return run, path


def test_the_data_has_the_obstacles_and_every_tick_of_the_proximity_sensors_read(boxed):
    run, _ = boxed
    data = run_data(run, "square_obstacles")
    assert len(data["obstacles"]["polygons"]) == 1 and data["obstacles"]["cylinders"] == []
    assert data["prox"]["names"] == ["front_left", "front_centre_left", "front_centre", "front_centre_right",
                                     "front_right"]
    assert data["prox"]["sensors"][2] == [0.0795, 0.0, 0.0]  # front_centre: 7.95 cm ahead, straight on
    assert all(len(col) == len(run.trace) for col in data["prox"]["values"])
    k = run.trace.state.index("blocked")
    assert max(col[k] for col in data["prox"]["values"]) > 40  # what stopped it


@needs_chromium
def test_the_page_shows_the_proximity_readings_of_the_tick_it_is_sent_to(boxed):
    run, path = boxed
    k = run.trace.state.index("blocked")
    dom, log = browse(path, k)
    assert console_problems(log) == [] and re.search(r'<div id="errors">\s*</div>', dom)
    values = [int(round(v)) for v in run.trace.input_values[k]]
    assert shown(dom, "prox") == " \u00b7 ".join(f"{n} {v}" for n, v in zip(run.trace.inputs, values))


@needs_chromium
def test_a_scene_page_draws_every_robot(tmp_path):
    from sim.cli.scene import members_of
    from sim.engine.scene import simulate_scene
    from sim.view.html import scene_data
    from sim.world.scene import load_scene
    scene = load_scene("two_on_square")
    track = load_track(scene.track)
    members = members_of(scene, 0, track)
    runs = simulate_scene(members, track, laps=None, max_time=30)
    data = scene_data(runs, [m.ctrl.spec.name for m in members], scene.name)
    assert [r["name"] for r in data["robots"]] == ["robot 2, square_follower"]
    assert len(data["robots"][0]["x"]) == len(runs[1].trace)
    path = tmp_path / "scene.html"
    write_html(runs[0], str(path), data=data)
    dom, log = browse(path, 100)
    assert console_problems(log) == [] and re.search(r'<div id="errors">\s*</div>', dom)
    assert "two_on_square: 2 robots on square" in dom


@needs_chromium
def test_the_page_shows_how_many_collisions_and_where_each_began(tmp_path):
    # square_track reads no proximity sensor: it drives into square_box's box once, and stays there
    ctrl = thymio_fsm.load(MACHINES / "square_track.yaml", backend="compiled")
    run = simulate(ctrl, load_track("square_box"), load_robot("thymio2"), seed=0, laps=None, max_time=120)
    data = run_data(run, "square_track")
    assert data["collisions"] == 1 and len(data["contacts"]) == 1
    k = data["contacts"][0]
    assert abs(run.trace.y[k] - (-0.06 - 0.08)) < 0.011  # its nose at the box's face
    path = tmp_path / "run.html"
    write_html(run, str(path), machine="square_track")
    dom, log = browse(path, k)
    assert console_problems(log) == [] and shown(dom, "collisions") == "1"
