"""Before walking: the robot settles standing, its CoM lowered to h over the right sole."""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from steprot.geometry.constraints import Side
from steprot.mpc.settings import MPCSettings
from steprot.plants.mujoco.robot import SIDES
from steprot.plants.mujoco.world import World
from steprot.plants.wholebody.checks import site_pose
from steprot.plants.wholebody.ik import WholeBodyIK
from steprot.plants.wholebody.settings import WalkSettings
from steprot.plants.wholebody.stepping import Stepping
from steprot.plants.wholebody.swing import min_jerk, pose_matrix


def settle(
    world: World,
    ik: WholeBodyIK,
    stepping: Stepping,
    mpc_settings: MPCSettings,
    settings: WalkSettings,
    *,
    sites: dict[Side, int],
    qpos_idx: np.ndarray,
    duration: float,
    on_step: Callable[[float], None],
) -> dict[Side, np.ndarray]:
    """Stand with the right sole centre at the origin, CoM lowered to h over it.

    The right sole at the origin is the reduced runs' initial support. The IK's CoM moves
    from where it is on a minimum-jerk path over 60 % of ``duration`` [s], then holds; the
    IK's targets go to the servos directly (no ramp).

    Args:
        world: The MuJoCo world (reset here).
        ik: The whole-body IK (its state and posture set here).
        stepping: The IK's solve.
        mpc_settings: The MPC's settings (h).
        settings: Whole-body settings (``start_offset``, ``physics_per_ik``).
        sites: The sole sites' ids, by side.
        qpos_idx: The actuated joints' qpos indices.
        duration: Settling time [s].
        on_step: Called after every IK step with its time (negative, 0 = start of walking).

    Returns:
        The sole poses (x, y, yaw) by side.
    """
    model, data = world.model, world.data
    world.reset()
    data.qpos[:2] -= data.site_xpos[sites[Side.RIGHT], :2]
    mujoco.mj_forward(model, data)
    ik.set_state(data.qpos[:7], data.qpos[qpos_idx])
    ik.set_posture(data.qpos[qpos_idx])
    feet = {s: site_pose(data, sites[s]) for s in SIDES}
    # From the IK's own CoM: the simulated robot's differs when the model is wrong (a payload
    # unknown to the IK lifts it 2.1 cm with 10 kg), and a first target at the simulated CoM
    # is a jump of the servo targets that saturates the legs and throws the robot up.
    c0 = ik.p_world_com()
    # Inside the right foot's CoM box (lateral [0, W], eq. 10) by a margin, so that the
    # first QP is feasible from the measured state.
    inward = feet[Side.LEFT][:2] - feet[Side.RIGHT][:2]
    inward = settings.tracking.start_offset * inward / np.linalg.norm(inward)
    c1 = np.array([*(feet[Side.RIGHT][:2] + inward), mpc_settings.robot.com_height])
    T_feet = {s: pose_matrix(p[0], p[1], 0.0, p[2]) for s, p in feet.items()}
    n = int(round(duration / stepping.dt))
    for m in range(n):
        phi = min(1.0, (m + 1) / (0.6 * n))  # move over 60 % of the time, then hold
        s = min_jerk(phi)
        data.ctrl[:] = stepping.solve_once(T_feet, c0 + s * (c1 - c0))
        for _ in range(settings.tracking.physics_per_ik):
            mujoco.mj_step(model, data)
        on_step((m + 1) * stepping.dt - duration)
    return feet
