"""CrowdNav's reference robot: a holonomic disc driven by ORCA towards its goal.

The humanoid's crowd results are quoted beside it. The robot is an ORCA agent of its own
simulation, seeing every pedestrian where the crowd model put it and assuming that they keep
their velocity (its preferred velocity points at the goal at ``speed``); the pedestrians see it
or not as the crowd's ``robot_visible`` says. It moves exactly as ORCA says (no dynamics).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pyrvo

from steprot.crowd.metrics import CONTACT_TOLERANCE
from steprot.crowd.params import OrcaParams
from steprot.crowd.stepped import SteppedCrowd


@dataclass(frozen=True)
class Episode:
    """How the point robot's walk went.

    Attributes:
        success: The goal reached within its tolerance before the limit, no body contact.
        contact: A pedestrian's body overlapped the robot's by more than 1 mm.
        timeout: Neither.
        time_to_goal_s: When the goal was reached [s] (``None``: not reached).
        min_body_gap_m: Smallest robot-body to pedestrian-body distance [m].
    """

    success: bool
    contact: bool
    timeout: bool
    time_to_goal_s: float | None
    min_body_gap_m: float


def point_robot(
    crowd: SteppedCrowd,
    goal: npt.ArrayLike,
    *,
    speed: float,
    radius: float,
    tolerance: float,
    duration: float,
    period: float,
    orca: OrcaParams,
) -> Episode:
    """Walk the point robot from the origin to ``goal`` among a stepped crowd.

    Args:
        crowd: The pedestrians (reset here, then stepped with the robot).
        goal: (2,) the goal [m].
        speed: The robot's preferred and top speed [m/s].
        radius: The robot's body radius [m].
        tolerance: How close to the goal counts as reached [m].
        duration: The time limit [s].
        period: The step [s] (the crowd's and the robot's).
        orca: The robot's own ORCA settings (the pedestrians' model's, usually).
    """
    target = np.asarray(goal, dtype=float)
    crowd.reset()
    sim = pyrvo.RVOSimulator()
    sim.set_agent_defaults(
        orca.neighbor_dist, orca.max_neighbors, orca.time_horizon, orca.time_horizon,
        orca.pedestrian_radius(crowd.radius), 1.0,
    )  # fmt: skip
    for p in crowd.initial:
        sim.add_agent((float(p[0]), float(p[1])))
    me = sim.add_agent((0.0, 0.0))
    sim.set_agent_radius(me, orca.robot_radius(radius))
    sim.set_agent_max_speed(me, speed)
    sim.set_time_step(period)
    position, velocity = np.zeros(2), np.zeros(2)
    gap, reached = np.inf, None
    for k in range(int(round(duration / period))):
        t = round(k * period, 9)
        crowd.advance(t, position, velocity)
        peds, vels = crowd.positions(t), crowd.velocities  # (K, 2) each
        if len(peds):
            distance = np.hypot(peds[:, 0] - position[0], peds[:, 1] - position[1])
            gap = min(gap, float(distance.min()) - crowd.radius - radius)
        if np.hypot(*(target - position)) <= tolerance:
            reached = t
            break
        for i, (p, v) in enumerate(zip(peds, vels, strict=True)):
            sim.set_agent_position(i, (float(p[0]), float(p[1])))
            sim.set_agent_velocity(i, (float(v[0]), float(v[1])))
            sim.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))
        to_goal = target - position
        preferred = speed * to_goal / max(float(np.hypot(*to_goal)), 1e-9)
        sim.set_agent_position(me, (float(position[0]), float(position[1])))
        sim.set_agent_velocity(me, (float(velocity[0]), float(velocity[1])))
        sim.set_agent_pref_velocity(me, (float(preferred[0]), float(preferred[1])))
        sim.do_step()
        v = sim.get_agent_velocity(me)
        velocity = np.array([v.x, v.y])
        position = position + period * velocity
    contact = gap < -CONTACT_TOLERANCE
    return Episode(
        success=reached is not None and not contact,
        contact=bool(contact),
        timeout=reached is None and not contact,
        time_to_goal_s=reached,
        min_body_gap_m=gap,
    )
