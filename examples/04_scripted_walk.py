"""Talos walking a script written in Python: forward, a turn, a curve, a waypoint, stop.

The same segments as a scenario's ``[[script]]`` tables (``scenes/square_walk.toml``) or
``steprot walk --script FILE``; a :class:`steprot.loop.Script` is a reference like any other.

    python examples/04_scripted_walk.py [--reduced]
"""

from __future__ import annotations

import math
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering, should anything render

from steprot.loop import GoTo, Script, Stand, Turn, Walk  # noqa: E402


def script() -> Script:
    return Script(
        [
            Walk(2.4, velocity=(0.3, 0.0)),  # 2.4 s forward at 0.3 m/s
            Turn(math.radians(90.0)),  # turn left on the spot
            # 3.2 s at 0.25 m/s in the new heading, which turns right at 15°/s meanwhile.
            Walk(3.2, velocity=(0.25, 0.0), turn_rate=math.radians(-15.0)),
            GoTo((0.0, 1.0), speed=0.3),  # walk to a waypoint, facing the way
            Stand(1.0),  # come to rest on both feet
        ]
    )


def main(reduced: bool) -> None:
    walk = script()
    if reduced:
        from steprot.mpc.controller import WalkingMPC
        from steprot.plants.reduced import simulate
        from steprot.scenario import load_scenario

        run = simulate(
            WalkingMPC(load_scenario("square_walk").mpc),  # the Talos reduced model
            duration=walk.expected_duration(),
            reference_velocity=walk,
        )
        segments, ok = run.script, run.outcome.value == "completed"
        print(f"reduced model: {run.outcome.value} at t = {run.end_time:.1f} s")
    else:
        from steprot.plants.wholebody.profile import walk_mpc
        from steprot.plants.wholebody.result import WalkSummary
        from steprot.plants.wholebody.session import WalkCase, WalkRunner
        from steprot.plants.wholebody.settings import WalkSettings

        case = WalkCase(mpc=walk_mpc(), walk=WalkSettings(), duration=walk.expected_duration())
        result = WalkRunner().run(case, reference=walk)
        segments, ok = result.script, WalkSummary.of(result).passed
        print(
            f"Talos: {result.outcome.value} after {result.duration:.1f} s, "
            f"{len(result.landings)} steps, worst landing "
            f"{1e3 * result.max_step_position_error:.1f} mm / "
            f"{math.degrees(result.max_step_yaw_error):.2f}°"
        )
    for s in segments:
        where = (
            "" if s.final_position is None else "at ({:.2f}, {:.2f}) m".format(*s.final_position)
        )
        print(
            f"  {s.index} {s.kind:5s} {s.start_s}-{s.end_s} s: "
            f"{'reached' if s.reached else 'NOT reached'} {where} "
            f"heading {s.final_heading_deg:.0f}°"
        )
    print("checks passed" if ok and all(s.reached for s in segments) else "checks FAILED")


if __name__ == "__main__":
    main(reduced="--reduced" in sys.argv[1:])
