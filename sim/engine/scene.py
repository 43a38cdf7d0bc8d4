"""Several robots in one world, ticked together: a scene (sim/world/scene.py).

Each robot is a single run's control loop (sim/engine/run.py's robot_ticks) in a world of its own,
with its own seed: its noise is its own, so a robot that nothing touches moves exactly as in a
run on its own. What the worlds share is where the robots are: each kinematic robot's proximity
sensors see the others' hulls, and a move into another robot does not happen (a collision,
counted), as for an obstacle (sim/engine/obstacle_field.py). In Enki the robots share one Enki
world, which does both itself.

Every tick, every robot senses and decides, then every robot drives: so each sees the others
where they all were at the same instant. A robot that has done its laps (or gave up, or stopped
in a terminal state) stops where it is and stays there, an obstacle to the others; the scene is
over when every robot is.
"""
from __future__ import annotations

from dataclasses import dataclass

from sim.engine.run import DECIDED, DROVE, KinematicWorld, Run, SimConfig, for_robot, robot_ticks
from sim.world.robot import RobotProfile
from sim.world.track import Track


@dataclass(frozen=True)
class Member:
    """One robot of a scene: its controller, profile, start and seed."""

    ctrl: object
    robot: RobotProfile
    start: tuple
    seed: int


class _Parked:
    """A finished robot's world: it keeps its pose, and drives no more."""

    def __init__(self, world):
        self.x, self.y, self.yaw = world.pose()


def simulate_scene(members, track: Track, *, laps: int | None = 10, max_time: float = 600.0,
                   config: SimConfig = SimConfig(), give_up_after: float | None = None,
                   world: str = "kinematic", progress=None, enki_proximity: str = "enki") -> list[Run]:
    """Every member's Run, in order: each robot until its ``laps`` (or ``give_up_after`` without
    one, or a terminal state), the scene until every robot is done or ``max_time`` has passed.
    ``world``: "kinematic" or "enki"; ``enki_proximity``: sim/engine/enki.py's proximity source."""
    from thymio_fsm.errors import UsageError
    if len({id(m.ctrl) for m in members}) < len(members):  # one controller ticked twice a tick: garbage
        raise UsageError("each robot of a scene needs a controller of its own (a controller holds its robot's "
                         "state); load the machine once per robot")
    configs = [for_robot(config, m.robot, m.ctrl.spec.rate) for m in members]
    rates = {c.control_rate for c in configs}
    if len(rates) > 1:
        raise UsageError(f"the robots of a scene tick together, so their machines need one rate; these run at "
                         f"{', '.join(f'{r:g}' for r in sorted(rates))} Hz (give each machine the same rate:, or "
                         "--control-rate)")
    if world == "enki":
        from sim.engine.enki import EnkiScene
        shared = EnkiScene(track, [m.seed for m in members], [tuple(m.start) for m in members], configs[0],
                           enki_proximity)
        worlds = shared.robots
    else:
        shared = None
        worlds = [KinematicWorld(track, m.robot, c, m.seed, tuple(m.start)) for m, c in zip(members, configs)]
        _check_apart(members, worlds)
        for k, w in enumerate(worlds):
            w.field.peers = [o for j, o in enumerate(worlds) if j != k]
    loops = [robot_ticks(m.ctrl, w, track, m.robot, seed=m.seed, start=tuple(m.start), laps=laps,
                         max_time=max_time, config=c, progress=progress if k == 0 else None,
                         give_up_after=give_up_after)
             for k, (m, w, c) in enumerate(zip(members, worlds, configs))]
    runs: list[Run | None] = [None] * len(members)
    running = list(range(len(members)))
    while running:
        for phase in (DECIDED, DROVE):
            for k in list(running):
                try:
                    got = next(loops[k])
                    assert got == phase, (got, phase)
                except StopIteration as done:  # its run is over: it stays where it is
                    runs[k] = done.value
                    running.remove(k)
                    _park(worlds, k)
            if shared is not None and phase == DROVE:
                shared.step()
    return runs


def _park(worlds, k: int) -> None:
    """Robot ``k``'s run is over: it stands still where it is (an Enki robot's wheels stop)."""
    if hasattr(worlds[k], "park"):
        worlds[k].park()
    parked = _Parked(worlds[k])
    for j, w in enumerate(worlds):
        field = getattr(w, "field", None)
        if j != k and field is not None:
            field.peers = [parked if p is worlds[k] else p for p in field.peers]


def _check_apart(members, worlds) -> None:
    """Two robots that start overlapping would be stuck in each other from the first tick."""
    from thymio_fsm.errors import UsageError

    from sim.engine.obstacle_field import with_robots
    from sim.physics.proximity import Obstacles
    from sim.world.obstacles import touches
    for k, m in enumerate(members):
        for j in range(k + 1, len(members)):
            if touches(*m.start, with_robots(Obstacles(), [tuple(members[j].start)])):
                o = members[j].start
                raise UsageError(f"robots {k + 1} and {j + 1} start inside each other, at ({m.start[0]:.3g}, "
                                 f"{m.start[1]:.3g}) and ({o[0]:.3g}, {o[1]:.3g}) m; start the robots apart "
                                 "(a Thymio is 11 cm wide and 11 cm long)")


__all__ = ["Member", "simulate_scene"]
