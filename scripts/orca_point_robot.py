"""The reference the humanoid is compared with: a holonomic point robot driven by ORCA.

The robot is one more ORCA agent of the robot profile's body radius, its preferred velocity
its goal's direction at ``--speed``, in the same scene, crowds and pedestrian model as the
walks (CrowdNav's ORCA baseline). Visible, the pedestrians take their half of avoiding it;
``--robot-invisible``, they do not see it and it alone avoids them. It prints one
``steprot walk --crowd all --json``-like object whose ``runs`` carry ``success``,
``contact``, ``timeout``, ``fell`` (false), ``time_to_goal_s`` and
``min_body_gap_m``, so that ``steprot report`` tabulates it beside the walks::

    python scripts/orca_point_robot.py circle_crossing --seed 2019 [--robot-invisible]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pyrvo

from steprot.crowd import crowd_for, crowd_model
from steprot.crowd.metrics import CONTACT_TOLERANCE
from steprot.crowd.stepped import SteppedCrowd
from steprot.scenario import load_scenario


def episode(scenario, crowd_id: int, speed: float) -> dict[str, object]:
    """One crowd: the point robot from the origin to the scene's goal."""
    spec = scenario.crowd
    tau = scenario.mpc.sampling_time
    radius = scenario.mpc.robot.body_radius
    crowd = crowd_model(
        crowd_for(spec, scenario.seed, crowd_id), spec, period=tau, robot_radius=radius
    )
    assert isinstance(crowd, SteppedCrowd), "the point robot needs a stepped crowd model"
    goal = np.array(scenario.script.segments[-1].target, dtype=float)
    tolerance = scenario.script.segments[-1].tolerance
    o = spec.orca
    own = pyrvo.RVOSimulator()  # the robot's own ORCA, seeing the pedestrians
    own.set_agent_defaults(
        o.neighbor_dist, o.max_neighbors, o.time_horizon, o.time_horizon, spec.radius, 1.0
    )
    for p in crowd.initial:
        own.add_agent((float(p[0]), float(p[1])))
    me = own.add_agent((0.0, 0.0))
    own.set_agent_radius(me, radius)
    own.set_agent_max_speed(me, speed)
    own.set_time_step(tau)
    position, velocity = np.zeros(2), np.zeros(2)
    gap, reached = np.inf, None
    steps = int(round(scenario.duration / tau))
    for k in range(steps):
        t = round(k * tau, 9)
        crowd.advance(t, position, velocity)
        peds, vels = crowd.positions(t), crowd.velocities
        gap = min(gap, float(np.min(np.hypot(*(peds - position).T)) - spec.radius - radius))
        if np.hypot(*(goal - position)) <= tolerance:
            reached = t
            break
        for i, (p, v) in enumerate(zip(peds, vels, strict=True)):
            own.set_agent_position(i, (float(p[0]), float(p[1])))
            own.set_agent_velocity(i, (float(v[0]), float(v[1])))
            own.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))
        to_goal = goal - position
        pref = speed * to_goal / max(float(np.hypot(*to_goal)), 1e-9)
        own.set_agent_position(me, (float(position[0]), float(position[1])))
        own.set_agent_velocity(me, (float(velocity[0]), float(velocity[1])))
        own.set_agent_pref_velocity(me, (float(pref[0]), float(pref[1])))
        own.do_step()
        v = own.get_agent_velocity(me)
        velocity = np.array([v.x, v.y])
        position = position + tau * velocity
    contact = gap < -CONTACT_TOLERANCE
    return {
        "crowd": crowd_id,
        "success": bool(reached is not None and not contact),
        "contact": bool(contact),
        "timeout": bool(reached is None and not contact),
        "fell": False,
        "time_to_goal_s": reached,
        "min_body_gap_m": gap,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--seed", type=int)
    parser.add_argument("--speed", type=float, default=0.5, help="[m/s] (default 0.5)")
    parser.add_argument("--robot-invisible", action="store_true")
    parser.add_argument("--crowd-model", default=None)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    crowd = scenario.crowd
    if args.crowd_model or args.robot_invisible:
        import dataclasses

        crowd = dataclasses.replace(
            crowd,
            model=args.crowd_model or crowd.model,
            robot_visible=not args.robot_invisible,
        )
        changes["crowd"] = crowd
    if changes:
        import dataclasses

        scenario = dataclasses.replace(scenario, **changes)
    runs = [episode(scenario, i, args.speed) for i in range(scenario.crowd_count)]
    print(json.dumps({"robot": "orca_point_robot", "speed": args.speed, "runs": runs}))


if __name__ == "__main__":
    main()
