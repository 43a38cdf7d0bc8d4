"""``thymio-fsm scene``: several robots in one world (sim/world/scene.py), each with its lap table."""
from __future__ import annotations

import json
import sys

from thymio_fsm.errors import ThymioFSMError, UsageError
from thymio_fsm.toolkit import number, output_file, write_via_temp

from sim.cli.common import add_enki_proximity, check_run_size, default_max_time, positive


def members_of(scene, seed: int, track):
    """The scene's robots as sim.engine.scene Members: each machine loaded with its overrides (a
    problem named at the robot's place in the scene file), its seed the run's plus its offset."""
    import thymio_fsm

    from sim.engine.scene import Member
    from sim.world.robot import load_robot
    out = []
    for k, bot in enumerate(scene.robots):
        where = f"{bot.loc.path}:{bot.loc.line}:{bot.loc.col}" if bot.loc else scene.path
        try:
            ctrl = thymio_fsm.load(bot.machine, bot.overrides, backend="compiled")
            profile = load_robot(bot.robot)
        except ThymioFSMError as exc:
            raise UsageError(f"{where}: robot {k + 1}: {exc}") from None
        out.append(Member(ctrl, profile, bot.start if bot.start is not None else track.start, seed + bot.seed))
    return out


def cmd_scene(args) -> int:
    from sim.cli.run import print_laps
    from sim.engine.scene import simulate_scene
    from sim.world.scene import load_scene
    from sim.world.track import load_track

    scene = load_scene(args.scene)
    track = load_track(scene.track)
    if not track.can_count_laps and args.laps is not None:
        raise UsageError(f"track {track.name!r} cannot count laps (no centre-line); run the scene without --laps, "
                         "for --max-time seconds")
    if args.sim == "enki":
        from sim.engine.enki import EnkiMissing, import_pyenki
        try:
            import_pyenki()
        except EnkiMissing as exc:
            raise UsageError(str(exc)) from None
    laps = args.laps if args.laps is not None else (10 if track.can_count_laps else None)
    max_time = args.max_time if args.max_time is not None else default_max_time(track, laps)
    members = members_of(scene, args.seed, track)
    from sim.judge.floorcheck import check_floor
    warnings = []
    for k, m in enumerate(members):
        for warning in check_floor(m.ctrl.spec, track, m.robot):
            warnings.append(f"robot {k + 1}: {warning}")
        if args.sim == "enki":
            from sim.engine.enki import proximity_warning
            warning = proximity_warning(m.ctrl.spec, args.enki_proximity)
            if warning:
                warnings.append(f"robot {k + 1}: {warning}")
    if args.sim != "enki" and args.enki_proximity != "enki":
        raise UsageError("--enki-proximity is for --sim enki")
    for warning in warnings:
        print(f"thymio-fsm: warning: {warning}", file=sys.stderr)
    from sim.engine.run import SimConfig, for_robot
    rate = for_robot(SimConfig(), members[0].robot, members[0].ctrl.spec.rate).control_rate
    check_run_size(max_time * len(members), rate)
    runs = simulate_scene(members, track, laps=laps, max_time=max_time, world=args.sim,
                          enki_proximity=args.enki_proximity)
    names = [m.ctrl.spec.name for m in members]
    if args.plot:
        from sim.view.plot import plot_scene
        write_via_temp(args.plot, lambda tmp: plot_scene(runs, tmp, names,
                                                         title=f"{scene.name}: {len(runs)} robots on {track.name}, "
                                                               f"seed {args.seed}"))
    if args.html:
        from sim.view.html import scene_data, write_html
        write_via_temp(args.html, lambda tmp: write_html(runs[0], tmp, data=scene_data(runs, names, scene.name)))
    if args.json:
        print(json.dumps({"scene": scene.name, "seed": args.seed,
                          "robots": [dict(r.summary, machine=n, seed=r.seed) for r, n in zip(runs, names)]}))
        return 0
    for k, (m, run) in enumerate(zip(members, runs)):
        print(f"robot {k + 1}: ", end="")
        print_laps(m.ctrl, track, m.robot, run, run.seed)
        print(f"  {run.summary.get('collisions', 0)} collisions")
    if args.plot:
        print(f"plot: {args.plot}")
    if args.html:
        print(f"page: {args.html} (robot 1's run, the others beside it)")
    return 0


def register_scene(sub) -> None:
    p = sub.add_parser("scene", help="simulate several robots in one world (a scene file); a lap table each",
                       description="Simulate the robots of SCENE (a built-in scene's name or a scene YAML, "
                                   "docs/tracks.md) together, each until --laps laps or --max-time seconds.")
    p.add_argument("scene", metavar="SCENE")
    p.add_argument("--laps", type=positive(int, 100_000), default=None,
                   help="each robot stops after this many laps (default 10; none on a track that cannot count laps)")
    p.add_argument("--max-time", type=positive(float, 1e7), default=None,
                   help="simulated seconds before the scene ends (default: as for run)")
    p.add_argument("--seed", type=number(0, 2 ** 63 - 1 - 1_000_000, integer=True, what="a seed"), default=0,
                   help="random seed, a whole number >= 0 (default 0); each robot adds its offset (its seed:)")
    p.add_argument("--sim", choices=("kinematic", "enki"), default="kinematic",
                   help="the world: this package's kinematic simulator (default), or real Enki, all robots in one "
                        "Enki world")
    add_enki_proximity(p)
    p.add_argument("--plot", metavar="PNG", type=output_file(".png", ".svg", ".pdf", what="plot"),
                   help="draw every robot's path over the track")
    p.add_argument("--html", metavar="HTML", type=output_file(".html", what="viewer page"),
                   help="write a page that plays the scene back (robot 1's run, the others beside it)")
    p.add_argument("--json", action="store_true", help="print every robot's summary as one JSON object")
    p.set_defaults(func=cmd_scene)


__all__ = ["cmd_scene", "register_scene", "members_of"]
