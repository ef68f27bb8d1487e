"""The reach probe: Placo IK checks of whether the next foot's pose is reached.

**Setup.** The right (stance) sole centre at the origin, yaw 0; the left foot's target
``(x, y, Δψ)`` in that frame; the CoM at the height ``h`` of the reduced model; the trunk
upright at the feet's mean yaw (as the walker keeps it). One :meth:`ReachProbe.check` runs
Placo's IK (:class:`~steprot.plants.wholebody.ik.WholeBodyIK`: hard feet, soft CoM and trunk,
joint limits) from a nominal double-support pose to the target in stages, and accepts it
only if the IK really got there
(:class:`~steprot.plants.wholebody.reachability.settings.ReachCriteria`): Placo does not raise on an
unreachable hard target, it returns a pose with drifted feet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from steprot.errors import SolverError, SteprotError
from steprot.geometry.constraints import Side
from steprot.plants.mujoco.robot import RobotModel, actuated_joint_names, joint_qpos_indices
from steprot.plants.wholebody.ik import IKSettings, WholeBodyIK
from steprot.plants.wholebody.reachability.settings import ReachCriteria


def _pose(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """Flat foot frame: translation (x, y, z) [m], yaw [rad], shape (4, 4)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class ReachCheck:
    """One IK check of a step with one CoM.

    Attributes:
        reached: Every criterion holds.
        limit: What failed first ("" when reached): ``"foot residual"``, ``"CoM residual"``,
            ``"trunk tilt"``, ``"joint <name>"``, ``"knee <name> straight"``.
        foot_error: Largest foot position residual [m].
        com_error: CoM residual [m].
        joint: The leg joint closest to a limit.
        joint_margin: Its distance from that limit [rad].
    """

    reached: bool
    limit: str
    foot_error: float
    com_error: float
    joint: str
    joint_margin: float


class ReachProbe:
    """Placo IK checks of the next foot's pose, right stance foot at the origin.

    Args:
        robot: The robot.
        com_height: CoM height above the soles [m].
        criteria: When the IK counts as reaching.
        ik: A whole-body IK to use (its state is overwritten); by default a new one without
            velocity limits (a static reach, not a motion).

    Raises:
        SteprotError: The robot's model files are missing, or the nominal pose is not reached.
    """

    def __init__(
        self,
        robot: RobotModel,
        com_height: float = 0.80,
        criteria: ReachCriteria | None = None,
        *,
        ik: WholeBodyIK | None = None,
    ):
        self.com_height = com_height
        self.criteria = criteria or ReachCriteria()
        self.trunk_frame, self.leg_joints = robot.names.trunk_frame, robot.leg_joints
        self.knees = robot.knees
        model = robot.load_model()
        names = actuated_joint_names(model)
        self.ik = ik or WholeBodyIK(
            robot, IKSettings(velocity_limits=False), actuated_joint_names=names
        )
        names = self.ik.joint_map.mujoco_names
        self._legs = np.array([names.index(n) for n in robot.leg_joints])
        self._knees = np.array([names.index(n) for n in robot.knees])
        lower, upper = self.ik.joint_limits()
        self._lower, self._upper = lower[self._legs], upper[self._legs]
        key = model.key(robot.names.stand_keyframe)
        qpos = key.qpos[joint_qpos_indices(model, names)]
        self.ik.set_state(key.qpos[:7], qpos)
        self.ik.set_posture(qpos)
        # Shift the base so that the right sole centre is at the origin.
        base = self.ik.free_joint_qpos()
        base[:2] -= self.ik.T_world_foot(Side.RIGHT)[:2, 3]
        self.ik.set_free_joint_qpos(base)
        left = self.ik.T_world_foot(Side.LEFT)[:2, 3]
        self.nominal_foot = np.array([left[0], left[1], 0.0])
        """The stand pose's left foot (x, y, yaw) the stages start from [m, m, rad]."""
        self.nominal_com = np.array([0.0, 0.5 * left[1]])
        for _ in range(200):
            self._solve(self.nominal_foot, self.nominal_com)
        check = self._check(self.nominal_foot, self.nominal_com)
        if not check.reached:
            raise SteprotError(f"the nominal pose at h = {com_height} m is not reached: {check}")
        self._q_nominal = np.array(self.ik.robot.state.q)

    def _solve(self, foot: np.ndarray, com: np.ndarray, lift: float = 0.0) -> None:
        try:
            self.ik.solve(
                _pose(float(foot[0]), float(foot[1]), float(foot[2]), lift),
                _pose(0.0, 0.0, 0.0),
                np.array([com[0], com[1], self.com_height]),
                0.5 * float(foot[2]),
                0.01,
            )
        except SolverError:
            pass  # a failed QP leaves the state where it was: the residuals will show it

    def _check(self, foot: np.ndarray, com: np.ndarray, lift: float = 0.0) -> ReachCheck:
        cr, ik = self.criteria, self.ik
        res = ik.errors(
            _pose(float(foot[0]), float(foot[1]), float(foot[2]), lift),
            _pose(0.0, 0.0, 0.0),
            [*com, self.com_height],
        )
        R_trunk = np.asarray(ik.robot.get_T_world_frame(self.trunk_frame))[:3, :3]
        R_target = _pose(0.0, 0.0, 0.5 * float(foot[2]))[:3, :3]
        cos_trunk = 0.5 * (np.trace(R_target.T @ R_trunk) - 1.0)
        trunk = math.acos(min(1.0, max(-1.0, cos_trunk)))
        q = ik.joint_positions()
        margins = np.minimum(q[self._legs] - self._lower, self._upper - q[self._legs])
        tight = int(np.argmin(margins))
        joint = self.leg_joints[tight]
        knee = int(np.argmin(q[self._knees]))
        if res.max_foot_position > cr.foot_position or res.max_foot_angle > cr.foot_angle:
            limit = "foot residual"
        elif res.com_position > cr.com_position:
            limit = "CoM residual"
        elif trunk > cr.trunk_angle:
            limit = "trunk tilt"
        elif margins[tight] < cr.joint_margin:
            limit = f"joint {joint}"
        elif q[self._knees][knee] < cr.knee_bend:
            limit = f"knee {self.knees[knee]} straight"
        else:
            limit = ""
        return ReachCheck(
            not limit, limit, res.max_foot_position, res.com_position, joint, float(margins[tight])
        )

    def check(self, target: npt.ArrayLike, com: npt.ArrayLike, *, lift: float = 0.0) -> ReachCheck:
        """Whether the IK reaches the left foot at ``target`` with the CoM at ``com``.

        Args:
            target: Left foot (x, y, yaw) in the right foot's frame [m, m, rad].
            com: Horizontal CoM (x, y) in that frame [m] (at :attr:`com_height`).
            lift: Height of the left sole above the floor [m] (a swing pose).

        Returns:
            The check of the pose the IK converged to from the nominal pose.
        """
        foot = np.asarray(target, dtype=float).reshape(3)
        c = np.asarray(com, dtype=float).reshape(2)
        self.ik.robot.state.q = self._q_nominal.copy()
        self.ik.robot.update_kinematics()
        cr = self.criteria
        for stage in range(1, cr.stages + 1):
            s = stage / cr.stages
            foot_s = self.nominal_foot + s * (foot - self.nominal_foot)
            com_s = self.nominal_com + s * (c - self.nominal_com)
            for _ in range(cr.iterations * (2 if stage == cr.stages else 1)):
                self._solve(foot_s, com_s, s * lift)
        return self._check(foot, c, lift)
