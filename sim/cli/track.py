"""``thymio-fsm track``: check a track file, and draw its preview."""
from __future__ import annotations

import math

from thymio_fsm.toolkit import output_file, write_via_temp



def cmd_track(args) -> int:
    from sim.world.track import load_track
    track = load_track(args.track)
    x0, x1, y0, y1 = track.extent
    print(f"track {track.name} ({track.kind}), {x1 - x0:.2f} x {y1 - y0:.2f} m at {1000 * track.resolution:g} mm")
    print("colours: " + ", ".join(f"{k}={v}" for k, v in track.colours.items())
          + "   roles: " + ", ".join(f"{k}={v}" for k, v in track.roles.items()))
    if track.can_count_laps:
        print(f"centre-line {track.centreline.length:.3f} m, width {100 * track.width:g} cm, off the track beyond "
              f"{100 * track.capture:g} cm from it")
        for st in track.stretches:
            print(f"  judged {st.name}: {st.lo:.3f}..{st.hi:.3f} m along, within {100 * st.tolerance:.1f} cm")
    else:
        print("no centre-line: this track cannot count laps")
    print(f"default start: ({track.start[0]:.3f}, {track.start[1]:.3f}, {math.degrees(track.start[2]):.1f} deg)")
    for note in track.notes:
        print(f"note: {note}")
    if args.preview:
        from sim.view.plot import plot_track
        write_via_temp(args.preview, lambda tmp: plot_track(track, tmp))
        print(f"preview: {args.preview}")
    return 0


def register_track(sub) -> None:
    p = sub.add_parser("track", help="describe a track; draw a preview", description=
                       "Load a track (built-in name or YAML) and print its colours, centre-line, judged "
                       "stretches and default start (docs/tracks.md).")
    p.add_argument("track", metavar="TRACK")
    p.add_argument("--preview", metavar="PNG", type=output_file(".png", ".svg", ".pdf", what="preview"),
                   help="draw the track, its judged bands and its start")
    p.set_defaults(func=cmd_track)



__all__ = ["cmd_track", "register_track"]
