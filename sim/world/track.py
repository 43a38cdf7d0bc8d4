"""The coloured floor: a raster of raw ground-sensor values, its named colours, and its centre-line.

A track file names its colours as machines do (``blue: 862``) and says which colour plays which
role (``roles: {lane: blue, corner: red, floor: floor}``). Each kind of track (sim/world/track_kinds.py)
paints the raster and gives the centre-line and the stretches that lap quality is judged on.
"""
from __future__ import annotations

from thymio_fsm.errors import DefinitionError, Location, Problem, did_you_mean
from thymio_fsm.toolkit import YMap, YScalar, describe

from sim.world.files import read_builtin
from sim.world.obstacles import read_obstacles, stretches_clear_of
from . import track_image  # noqa: F401 - registers the image kind, which builds on track_kinds
from sim.world.track_kinds import KINDS
from sim.world.track_model import MAX_PIXELS, TRACKS_DIR, NoCentreline, Stretch, Track, TrackReader

__all__ = ["load_track", "Track", "Stretch", "TrackReader", "NoCentreline", "TRACKS_DIR", "MAX_PIXELS"]


def load_track(name_or_path: str) -> Track:
    """A track by name (``square``, ``oval``) or path to a track YAML; raise DefinitionError with path:line:col."""
    problems: list[Problem] = []
    path, root = read_builtin(name_or_path, TRACKS_DIR, "track", problems)
    track = None
    if root is not None:
        if not isinstance(root, YMap):
            problems.append(Problem(root.loc, f"a track must be a mapping, got {describe(root)}"))
        else:
            reader = TrackReader(root, path, problems)
            kind_node = root.get("kind")
            kind = kind_node.value if isinstance(kind_node, YScalar) else None
            if kind not in KINDS:
                got = f"got {describe(kind_node)}; " + did_you_mean(str(kind), KINDS, "kinds") \
                    if kind_node is not None else "but this file has no 'kind:' (is it a machine, not a track?)"
                reader.err(kind_node.loc if kind_node is not None else root.loc,
                           f"a track needs 'kind:' one of {', '.join(KINDS)}, {got}")
            else:
                track = KINDS[kind].build(reader)
                # lanes at the axle (§IV: the body on the lane's middle), lines at the nose; read (and its
                # mistakes reported) even where the rest of the file failed, as the obstacles are
                judged_at = reader.judged_at("axle" if track is not None and track.corners else "nose")
                if track is not None:
                    track.judged_at = judged_at
                obstacles = read_obstacles(reader)
                if track is not None and (len(obstacles.cylinders) or obstacles.polygons):
                    track.obstacles = obstacles
                    track.stretches = stretches_clear_of(track, obstacles)
    errors = [p for p in problems if p.severity == "error"]
    if errors or track is None:
        raise DefinitionError(errors or [Problem(Location(path, 1, 1), "invalid track")])
    track.path = path
    return track
