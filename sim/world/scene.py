"""A scene: several robots in one world, each with its own machine, start, seed and robot profile.

    # sim/scenes/two_on_square.yaml
    track: square
    robots:
      - {machine: square_track, start: [0.1 m, -0.5 m, 0 deg]}
      - {machine: square_follower, start: [-0.2 m, -0.5 m, 0 deg], set: {cruise_speed: 0.08 m/s}}

A robot's ``machine`` is a path relative to the scene file, or the name of a machine in the
project's machines/ folder; ``robot`` a profile (default thymio2); ``seed`` the offset of its seed
from the run's (default its place in the list, from 0: robot 1 of seed S runs with seed S, as a
single run of seed S); ``set`` its machine's params. A scene file is untrusted input: it is read
as a track is (sim/world/files.py), every problem with its place, and it may hold MAX_ROBOTS robots.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

from thymio_fsm.errors import Location, Problem, did_you_mean
from thymio_fsm.toolkit import YMap, YScalar, YSeq, describe

from sim.world.files import SIM_DIR, builtin_names, load_builtin
from sim.world.track_model import TRACKS_DIR, TrackReader

SCENES_DIR = os.path.join(SIM_DIR, "scenes")
MACHINES_DIR = os.path.join(os.path.dirname(SIM_DIR), "machines")
MAX_ROBOTS = 8
KEYS = ("name", "description", "track", "robots")
ROBOT_KEYS = ("machine", "start", "seed", "robot", "set")


@dataclass(frozen=True)
class SceneRobot:
    machine: str  # a path
    start: tuple | None  # None: the track's start (robot 1 only: two robots cannot start in one place)
    seed: int  # added to the run's seed
    robot: str = "thymio2"
    overrides: dict = field(default_factory=dict)
    loc: Location | None = None  # where the scene file lists it


@dataclass(frozen=True)
class Scene:
    name: str
    path: str
    track: str
    robots: tuple


def load_scene(name_or_path: str) -> Scene:
    """A scene by name (``two_on_square``) or path; a DefinitionError with every problem's place."""
    return load_builtin(name_or_path, SCENES_DIR, "scene", _build)


def _build(root, path: str, problems: list[Problem]) -> Scene | None:
    if not isinstance(root, YMap):
        problems.append(Problem(root.loc, f"a scene is a mapping with track: and robots:, got {describe(root)}"))
        return None
    r = TrackReader(root, path, problems)
    for key in root.items:
        if key not in KEYS:
            r.err(root.key_loc(key), f"unknown key {key!r} in a scene; " + did_you_mean(key, KEYS, "allowed keys"))
    track = root.get("track")
    if not (isinstance(track, YScalar) and isinstance(track.value, str) and track.value.strip()):
        r.err(track.loc if track is not None else root.loc,
              f"a scene needs track: a built-in track's name or a track file, like track: square, got "
              f"{describe(track) if track is not None else 'none'}")
        return None
    track_ref = _relative(path, track.value, "track")
    tracks = builtin_names(TRACKS_DIR)
    if not os.path.isfile(track_ref) and track_ref not in tracks:  # named where the scene names it
        r.err(track.loc, f"no such track {track.value!r} (a file from the scene's folder, or a built-in track); "
                         + did_you_mean(track.value, tracks, "built-in tracks"))
        return None
    node = root.get("robots")
    if not (isinstance(node, YSeq) and node.items):
        r.err(node.loc if node is not None else root.loc,
              "a scene needs robots: a list like [{machine: square_track, start: [0.1 m, -0.5 m, 0 deg]}]")
        return None
    if len(node.items) > MAX_ROBOTS:
        r.err(node.loc, f"{len(node.items)} robots: a scene may have at most {MAX_ROBOTS}")
        return None
    robots = [_robot(item, k, path, problems) for k, item in enumerate(node.items)]
    if r.failed or None in robots:
        return None
    for k, bot in enumerate(robots[1:], start=1):
        if bot.start is None:
            r.err(bot.loc, f"robot {k + 1} needs its start: [x, y, yaw] (only robot 1 may take the track's)")
    seeds = [b.seed for b in robots]
    if len(set(seeds)) < len(seeds):
        r.err(node.loc, f"two robots have the same seed offset ({', '.join(map(str, seeds))}): their noise would be "
                        "the same draws; give each its own seed:")
    if r.failed:
        return None
    name_node = root.get("name")
    name = name_node.value if isinstance(name_node, YScalar) and isinstance(name_node.value, str) else \
        os.path.splitext(os.path.basename(path))[0]
    return Scene(name, path, track_ref, tuple(robots))


def _robot(item, k: int, path: str, problems: list[Problem]) -> SceneRobot | None:
    if not isinstance(item, YMap):
        problems.append(Problem(item.loc, f"robot {k + 1} is a mapping like {{machine: square_track, start: "
                                          f"[0.1 m, -0.5 m, 0 deg]}}, got {describe(item)}"))
        return None
    r = TrackReader(item, path, problems)
    for key in item.items:
        if key not in ROBOT_KEYS:
            r.err(item.key_loc(key), f"unknown key {key!r} for a scene's robot; "
                                     + did_you_mean(key, ROBOT_KEYS, "allowed keys"))
    machine = item.get("machine")
    if not (isinstance(machine, YScalar) and isinstance(machine.value, str) and machine.value.strip()):
        r.err(machine.loc if machine is not None else item.loc,
              f"robot {k + 1} needs machine: a machine file, or the name of one in machines/, like square_track")
        return None
    ref = _relative(path, machine.value, "machine")
    if ref is None:
        r.err(machine.loc, f"robot {k + 1}'s machine {machine.value!r} is neither a file (from the scene's folder) "
                           f"nor one of machines/: "
                           + did_you_mean(machine.value, builtin_names(MACHINES_DIR), "machines"))
        return None
    start = r.start(None)
    seed = k
    node = item.get("seed")
    if node is not None:
        if isinstance(node, YScalar) and isinstance(node.value, int) and not isinstance(node.value, bool) \
                and 0 <= node.value <= 1_000_000:
            seed = node.value
        else:
            r.err(node.loc, f"seed is the robot's offset from the run's seed, a whole number 0..1000000, got "
                            f"{describe(node)}")
    robot = "thymio2"
    node = item.get("robot")
    if node is not None:
        if isinstance(node, YScalar) and isinstance(node.value, str):
            robot = _relative(path, node.value, "robot") or node.value
        else:
            r.err(node.loc, f"robot is a robot profile's name or file, like thymio2, got {describe(node)}")
    overrides = {}
    node = item.get("set")
    if node is not None:
        if isinstance(node, YMap):
            for key, (_, value) in node.items.items():
                if isinstance(value, YScalar) and isinstance(value.value, (int, float, str)) \
                        and not isinstance(value.value, bool):
                    overrides[key] = str(value.value)
                else:
                    r.err(value.loc, f"set: {key}: a param's value is a number with its unit, like 0.05 m/s, got "
                                     f"{describe(value)}")
        else:
            r.err(node.loc, f"set maps the machine's params to values, like {{cruise_speed: 0.08 m/s}}, got "
                            f"{describe(node)}")
    return SceneRobot(ref, start, seed, robot, overrides, item.loc)


def _relative(scene_path: str, ref: str, what: str) -> str | None:
    """A file the scene names: from the scene's folder; else, for a machine, one of machines/ by
    name; else (a track or a robot) the name itself, for its loader to find among the built-ins."""
    here = os.path.join(os.path.dirname(os.path.abspath(scene_path)), ref)
    if os.path.isfile(here):
        return here
    if what == "machine":
        named = os.path.join(MACHINES_DIR, ref if ref.endswith(".yaml") else f"{ref}.yaml")
        return named if os.path.isfile(named) else None
    return ref


__all__ = ["Scene", "SceneRobot", "load_scene", "SCENES_DIR", "MAX_ROBOTS"]
