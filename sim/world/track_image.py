"""The image kind of track: a painted PNG, each pixel colour named in ``pixels:``, with lane corners
or a path on it for laps (optional). Every PNG mode reads as the same pixel colours or is refused by
name, and the image's size is bounded from its header, before a pixel is decoded."""
from __future__ import annotations

import numpy as np

from thymio_fsm.toolkit import not_a_file
from thymio_fsm.toolkit import YMap, YScalar, describe

from sim.world.track_model import MAX_PIXELS, Track, TrackReader
from sim.world.track_kinds import SENSOR_REACH, TrackKind, lane_geometry, read_corners, read_path


class Image(TrackKind):
    """A PNG painted with colours, each pixel colour named in ``pixels:``; geometry optional."""

    name = "image"
    default_roles, default_resolution = {"floor": "floor"}, 0.002
    keys = ("kind", "name", "image", "resolution", "origin", "colours", "pixels", "roles", "start",
            "corners", "lane_width", "from", "segments", "width", "tolerance", "pixel_tolerance", "unmatched")

    @classmethod
    def build(cls, r: TrackReader):
        import os
        r.check_keys(cls.keys)
        node = r.root.get("image")
        if not isinstance(node, YScalar) or not isinstance(node.value, str):
            r.err(r.loc("image"), "an image track needs 'image: file.png' (relative to the track file)")
            return None
        colours, roles, res = cls.common(r, check_keys=False)
        if not colours:
            r.err(r.loc("colours"), "an image track needs 'colours:', readings by name, like {blue: 862, floor: 1023}")
        table = read_pixels(r, colours)
        if r.failed or table is None:
            return None
        img_path = os.path.join(os.path.dirname(r.path), node.value)
        rgb = read_png(r, img_path, node)
        if rgb is None:
            return None
        keys = np.array(list(table), dtype=np.int16)
        names = list(table.values())
        values = np.array([colours[n] for n in names], dtype=np.float32)
        # each distinct pixel colour classed once: a 5000 x 5000 image of 32 colours costs its pixels, not
        # pixels x colours x channels (11 GB)
        packed = (rgb[:, :, 0].astype(np.uint32) << 16) | (rgb[:, :, 1].astype(np.uint32) << 8) | rgb[:, :, 2]
        seen, where = np.unique(packed.reshape(-1), return_inverse=True)
        del packed
        distinct = np.stack([(seen >> 16) & 255, (seen >> 8) & 255, seen & 255], axis=1).astype(np.int16)
        d = np.abs(distinct[:, None, :] - keys[None, :, :]).sum(axis=2)
        near, worst = d.argmin(axis=1), d.min(axis=1)
        tol, unmatched = pixel_rules(r, colours)
        if r.failed:
            return None
        far = worst > tol
        notes = []
        if far.any() and unmatched is None:
            k = int(np.flatnonzero(far)[0])
            flat = int(np.flatnonzero(where == k)[0])
            row, col = divmod(flat, rgb.shape[1])
            px = tuple(int(v) for v in distinct[k])
            r.err(r.loc("pixels"), f"pixel {px} at column {col}, row {row} of {node.value} is like no colour of "
                                   f"'pixels:' (none within pixel_tolerance {tol:g}); add it, e.g. "
                                   "'#%02x%02x%02x': floor, or for a photo give 'unmatched: floor' (what such "
                                   "pixels are) and a larger pixel_tolerance" % px)
            return None
        if far.any():  # a photo: its pixels are never exact; those near no colour become 'unmatched'
            near = np.where(far, names.index(unmatched) if unmatched in names else len(names), near)
            if unmatched not in names:
                names.append(unmatched)
                values = np.append(values, np.float32(colours[unmatched]))
            share = float(np.bincount(where, minlength=len(distinct))[far].sum()) / where.size
            notes.append(f"{100 * share:.2f} % of {node.value}'s pixels are within pixel_tolerance {tol:g} of no "
                         f"colour of 'pixels:': painted {unmatched}")
        nearest = near[where].reshape(rgb.shape[:2])
        del where
        raster = values[nearest][::-1].copy()  # image row 0 is the top; raster row 0 is the lowest y
        rows, cols = raster.shape
        origin = (-cols * res / 2, -rows * res / 2)
        if r.root.get("origin") is not None:
            origin = r.point(r.root.get("origin"), "origin") or origin
        painted = {names[i] for i in np.unique(nearest)} | {roles["floor"]}
        track = Track(r.name(), cls.name, raster, res, origin, {c: v for c, v in colours.items() if c in painted},
                      roles, start=(origin[0] + cols * res / 2, origin[1] + rows * res / 2, 0.0), notes=tuple(notes))
        if not image_geometry_ok(r, track):
            return None
        return _with_geometry(r, track)


def _with_geometry(r: TrackReader, track: Track):
    """The track with the judged geometry its file gives on the image (lane corners, or a path's
    segments), its capture distance and start; None where the file is wrong."""
    if r.root.get("corners") is not None:
        width = r.length("lane_width", 0.25)
        corners = read_corners(r, width)
        if corners is None:
            return None
        track.centreline, track.stretches, start = lane_geometry(corners, width)
        track.width, track.corners = width, tuple(tuple(c) for c in corners)
    elif r.root.get("segments") is not None:
        geometry = read_path(r)
        if geometry is None:
            return None
        _, track.centreline, track.stretches, track.width, start = geometry
    else:
        start = track.start
    track.capture = track.width / 2 + SENSOR_REACH
    track.start = r.start(start)
    if not r.failed and track.can_count_laps:
        inside_image(r, track)
    return None if r.failed else track


PIXEL_TOLERANCE = 90  # default: the largest |dr| + |dg| + |db| from a 'pixels:' colour that is still it
MAX_PIXEL_TOLERANCE = 765  # the distance from black to white


def pixel_rules(r: TrackReader, colours) -> tuple[float, str | None]:
    """(pixel_tolerance, unmatched): how far a pixel may be from its colour, and what a pixel near
    none becomes (None: an error, for a drawn image; a colour name, for a photo of a mat)."""
    tol = PIXEL_TOLERANCE
    node = r.root.get("pixel_tolerance")
    if node is not None:
        v = node.value if isinstance(node, YScalar) else None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= MAX_PIXEL_TOLERANCE:
            r.err(node.loc, f"pixel_tolerance is |dr| + |dg| + |db|, a number from 0 to {MAX_PIXEL_TOLERANCE}, like "
                            f"120 for a photo (default {PIXEL_TOLERANCE}), got {describe(node)}")
        else:
            tol = float(v)
    unmatched = None
    node = r.root.get("unmatched")
    if node is not None:
        v = node.value if isinstance(node, YScalar) else None
        if not isinstance(v, str) or v not in colours:
            r.err(node.loc, f"unmatched names the colour a pixel near no colour of 'pixels:' becomes, one of "
                            f"colours: ({', '.join(colours)}), got {describe(node)}")
        else:
            unmatched = v
    return tol, unmatched


# the geometry an image track may give for its laps: one kind, complete (lane_width has a default)
_LANE_KEYS, _PATH_KEYS = ("corners", "lane_width"), ("from", "segments", "width", "tolerance")


def image_geometry_ok(r: TrackReader, track) -> bool:
    """An image's lap geometry is lane corners or a path, not both, and not part of either."""
    lanes = [k for k in _LANE_KEYS if r.root.get(k) is not None]
    path = [k for k in _PATH_KEYS if r.root.get(k) is not None]
    if lanes and path:
        r.err(r.loc(path[0]), f"an image track's laps follow lane corners ({', '.join(lanes)}) or a path "
                              f"({', '.join(path)}), not both; keep one")
        return False
    if lanes and "corners" not in lanes:
        r.err(r.loc(lanes[0]), "lane_width goes with 'corners:', the lanes' corners in travel order; give them, "
                               "or drop lane_width")
        return False
    missing = [k for k in ("from", "segments") if k not in path]
    if path and missing:
        r.err(r.loc(path[0]), f"a path on an image needs {' and '.join(repr(k) for k in missing)} too "
                              "('from: [x, y, heading]' and its 'segments:')")
        return False
    return True


def inside_image(r: TrackReader, track) -> None:
    """The lap geometry must lie on the image: corners in the wrong unit land metres off it."""
    (x0, y0), rows, cols = track.origin, *track.raster.shape
    x1, y1 = x0 + cols * track.resolution, y0 + rows * track.resolution
    pts = np.asarray(track.centreline.points, dtype=float)
    h = track.width / 2
    off = (pts[:, 0] - h < x0) | (pts[:, 0] + h > x1) | (pts[:, 1] - h < y0) | (pts[:, 1] + h > y1)
    if off.any():
        x, y = pts[int(np.argmax(off))]
        key = "corners" if r.root.get("corners") is not None else "segments"
        r.err(r.loc(key), f"the track's lap geometry reaches ({x:.3g}, {y:.3g}) m, off the image, which spans "
                          f"x {x0:.3g}..{x1:.3g} m and y {y0:.3g}..{y1:.3g} m (its {cols} x {rows} pixels at "
                          f"{track.resolution * 1000:g} mm); are the corners in metres?")
    sx, sy = track.start[0], track.start[1]
    if not (x0 <= sx <= x1 and y0 <= sy <= y1):
        r.err(r.loc("start"), f"the start ({sx:.3g}, {sy:.3g}) m is off the image (x {x0:.3g}..{x1:.3g} m, "
                              f"y {y0:.3g}..{y1:.3g} m)")


# PNG modes read as colours (Pillow's names); each other mode is refused by name
_GREY16 = ("I;16", "I;16B", "I;16L", "I")


def read_png(r: TrackReader, path: str, node):
    """The image's pixels as (rows, cols, 3) uint8 RGB, every mode to the same colours (a 16-bit grey
    to its top 8 bits, not clipped to white), or None with the reason reported at ``node``."""
    try:
        from PIL import Image as PILImage
    except ImportError as exc:
        r.err(node.loc, f"cannot read image {node.value!r}: {exc} (pip install pillow)")
        return None
    why = not_a_file(path)
    if why:
        r.err(node.loc, f"cannot read image {node.value!r}: it {why}")
        return None
    size = png_size(path)
    if size is not None and size[0] * size[1] > MAX_PIXELS:  # before Pillow, whose own bomb check words it otherwise
        r.err(node.loc, f"image of {size[0]} x {size[1]} pixels is too large (at most {MAX_PIXELS:,} pixels, "
                        "5 x 5 m at 1 mm)")
        return None
    try:
        with PILImage.open(path) as im:
            # the header's size, before a pixel is decoded: a 1 KB file can claim 100,000 x 100,000
            if im.width * im.height > MAX_PIXELS:
                r.err(node.loc, f"image of {im.width} x {im.height} pixels is too large (at most {MAX_PIXELS:,} "
                                "pixels, 5 x 5 m at 1 mm)")
                return None
            mode = im.mode
            if mode in _GREY16:
                grey = np.asarray(im, dtype=np.int64)
                if grey.min() < 0 or grey.max() > 65535:
                    r.err(node.loc, f"image {node.value!r} is {mode} with values outside 0..65535")
                    return None
                g8 = (grey >> 8).astype(np.uint8)
                return np.repeat(g8[:, :, None], 3, axis=2)
            if mode not in ("1", "L", "P", "RGB", "RGBA", "LA", "PA"):
                r.err(node.loc, f"image {node.value!r} is in mode {mode!r}, which a track does not read; save it as "
                                "an RGB, RGBA, grey or palette PNG")
                return None
            rgba = np.asarray(im.convert("RGBA"), dtype=np.uint8)
    except (OSError, ValueError, SyntaxError, PILImage.DecompressionBombError) as exc:
        r.err(node.loc, f"cannot read image {node.value!r}: {exc}")
        return None
    if (rgba[:, :, 3] < 255).any():
        row, col = (int(v[0]) for v in np.nonzero(rgba[:, :, 3] < 255))
        r.err(node.loc, f"image {node.value!r} has transparent pixels (the first at column {col}, row {row}); a "
                        "floor has no transparency: flatten the image onto its floor colour")
        return None
    return np.ascontiguousarray(rgba[:, :, :3])


def read_pixels(r: TrackReader, colours):
    node = r.root.get("pixels")
    if not isinstance(node, YMap) or not node.items:
        r.err(r.loc("pixels"), "an image track needs 'pixels:', the colour name of each pixel colour, "
                               "like {'#3050f0': blue, '#ffffff': floor}")
        return None
    table = {}
    for key, (kloc, val) in node.items.items():
        try:
            if not (len(key) == 7 and key.startswith("#")):
                raise ValueError
            rgb = tuple(int(key[i:i + 2], 16) for i in (1, 3, 5))
        except ValueError:
            r.err(kloc, f"pixel colour {key!r} must be '#rrggbb'")
            continue
        if not (isinstance(val, YScalar) and isinstance(val.value, str) and val.value in colours):
            r.err(val.loc, f"pixel colour {key} must name a colour of 'colours:' ({', '.join(colours)}), "
                           f"got {describe(val)}")
            continue
        table[rgb] = val.value
    return table


def png_size(path: str):
    """(width, height) from a PNG's header, without decoding it; None for another format."""
    import struct
    try:
        with open(path, "rb") as fh:
            head = fh.read(24)
    except OSError:
        return None
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


__all__ = ["Image", "PIXEL_TOLERANCE", "MAX_PIXEL_TOLERANCE", "pixel_rules", "image_geometry_ok", "inside_image",
           "read_png", "read_pixels", "png_size"]
