"""Benchmark: the largest push on the base a straight Talos walk survives, per direction.

A walk at ``--speed`` on the scenario's whole-body settings gets one horizontal force on the
base for ``--length`` seconds from ``--at`` seconds, for each force of ``--forces`` and each of
four directions in the world frame (the walk goes along +x), and for each
``state_feedback_limit`` of ``--limits`` (``inf``: the limit off). Each cell says what the walk
did: ``ok`` (passed), the worst landing [mm] when it completed beyond the landing tolerance,
or ``fell``. A table of walks, too long for a test: the figures of docs/wholebody.md ("A
stumble reaches the MPC"); the tests of the property are tests/test_walk.py's
``test_a_push_reaches_the_mpc_as_a_stumble`` and ``test_push_is_reported_as_fall``.

Run: python scripts/bench_push.py [--forces 300,350,400,450,600] [--limits inf,0.02]
[--directions forward,backward,left,right]; with one force, limit and direction, ``--log
RUN.npz`` also writes that walk's log (``steprot view RUN.npz``, ``steprot inspect RUN.npz``).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import math

from steprot.plants.wholebody.log import WalkLog
from steprot.plants.wholebody.profile import walk_mpc
from steprot.plants.wholebody.result import WalkResult, WalkSummary
from steprot.plants.wholebody.session import WalkCase, WalkRunner
from steprot.plants.wholebody.settings import TrackingSettings, WalkSettings
from steprot.plants.wholebody.stepping import base_push

DIRECTIONS = {
    "forward": (1.0, 0.0),
    "backward": (-1.0, 0.0),
    "left": (0.0, 1.0),
    "right": (0.0, -1.0),
}


def pushed_walk(
    runner: WalkRunner,
    force: float,
    direction: tuple[float, float],
    *,
    limit: float,
    at: float = 2.0,
    length: float = 0.1,
    speed: float = 0.3,
    duration: float = 6.0,
    log: WalkLog | None = None,
) -> WalkResult:
    """One straight walk pushed once on the base by ``force`` [N] along ``direction``."""
    push = base_push((force * direction[0], force * direction[1]), at, length)
    walk = WalkSettings(
        tracking=dataclasses.replace(TrackingSettings(), state_feedback_limit=limit)
    )
    case = WalkCase(mpc=walk_mpc(), walk=walk, duration=duration, speed=speed)
    logs = [] if log is None else [log]
    return runner.run(case, disturbance=push, observers=logs)


def outcome(result: WalkResult) -> str:
    """``ok``, ``fell``, or the worst landing [mm] of a completed walk beyond tolerance."""
    summary = WalkSummary.of(result)
    if summary.fell:
        return "fell"
    if summary.passed:
        return "ok"
    return f"{1e3 * summary.max_step_position_error_m:.0f} mm"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--forces", default="300,350,400,450,600", help="pushes [N], comma-separated")
    p.add_argument("--limits", default="inf,0.02", help="state_feedback_limit values [m]")
    p.add_argument("--at", type=float, default=2.0, help="push start [s]")
    p.add_argument("--length", type=float, default=0.1, help="push duration [s]")
    p.add_argument("--speed", type=float, default=0.3, help="walking speed [m/s]")
    p.add_argument("--duration", type=float, default=6.0, help="walk duration [s]")
    p.add_argument("--directions", default=",".join(DIRECTIONS), help="comma-separated")
    p.add_argument("--log", help="walk log (.npz) of the one walk asked for")
    a = p.parse_args(argv)
    forces = [float(f) for f in a.forces.split(",")]
    limits = [float(v) for v in a.limits.split(",")]
    names = a.directions.split(",")
    unknown = [n for n in names if n not in DIRECTIONS]
    if unknown:
        p.error(f"unknown direction {unknown[0]!r}; valid: {', '.join(DIRECTIONS)}")
    if a.log and len(forces) * len(limits) * len(names) != 1:
        p.error("--log needs one force, one limit and one direction")
    walk = functools.partial(
        pushed_walk, WalkRunner(), at=a.at, length=a.length, speed=a.speed, duration=a.duration
    )
    if a.log:
        log = WalkLog()
        result = walk(forces[0], DIRECTIONS[names[0]], limit=limits[0], log=log)
        print(f"{outcome(result)}; log written to {log.save(a.log, result)}")
        return 0
    print("| state_feedback_limit | direction | " + " | ".join(f"{f:g} N" for f in forces) + " |")
    print("|---|---|" + "---|" * len(forces))
    for limit in limits:
        for name in names:
            direction = DIRECTIONS[name]
            cells = [outcome(walk(f, direction, limit=limit)) for f in forces]
            label = "inf" if math.isinf(limit) else f"{limit:g} m"
            print(f"| {label} | {name} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
