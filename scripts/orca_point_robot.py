"""The reference the humanoid is compared with: a holonomic point robot driven by ORCA.

In the same scene, crowds and pedestrian model as the walks (CrowdNav's ORCA baseline;
:mod:`steprot.crowd.baseline`): visible, the pedestrians take their half of avoiding it;
``--robot-invisible``, they do not see it and it alone avoids them. Prints one object whose
``runs`` carry ``success``, ``contact``, ``timeout``, ``fell`` (false), ``time_to_goal_s`` and
``min_body_gap_m``, so that ``steprot report`` tabulates it beside the walks::

    python scripts/orca_point_robot.py circle_crossing --seed 2019 [--robot-invisible]
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from steprot.crowd import SteppedCrowd, crowd_for, crowd_model
from steprot.crowd.baseline import point_robot
from steprot.loop.segments import GoTo
from steprot.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("scenario", help="a goal scene (its last goto is the goal)")
    parser.add_argument("--seed", type=int, help="crowd seed (default: the scene's)")
    parser.add_argument("--speed", type=float, default=0.5, help="[m/s] (default 0.5)")
    parser.add_argument("--robot-invisible", action="store_true")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    if args.seed is not None:
        scenario = dataclasses.replace(scenario, seed=args.seed)
    spec = scenario.crowd
    if args.robot_invisible:
        spec = dataclasses.replace(spec, robot_visible=False)
    gotos = [
        s for s in (scenario.script.segments if scenario.script else ()) if isinstance(s, GoTo)
    ]
    if not gotos or spec.model == "constant_velocity":
        parser.error(f"{args.scenario} is not a goal scene with a stepped crowd model")
    tau, radius = scenario.mpc.sampling_time, scenario.mpc.robot.body_radius
    runs = []
    for i in range(scenario.crowd_count):
        crowd = crowd_model(
            crowd_for(spec, scenario.seed, i), spec, period=tau, robot_radius=radius
        )
        assert isinstance(crowd, SteppedCrowd)
        episode = point_robot(
            crowd,
            gotos[-1].target,
            speed=args.speed,
            radius=radius,
            tolerance=gotos[-1].tolerance,
            duration=scenario.duration,
            period=tau,
            orca=spec.orca,
        )
        runs.append({"crowd": i, "fell": False, **dataclasses.asdict(episode)})
    print(json.dumps({"robot": "orca_point_robot", "speed": args.speed, "runs": runs}))


if __name__ == "__main__":
    main()
