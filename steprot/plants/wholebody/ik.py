"""Whole-body inverse kinematics of a humanoid with Placo.

One :class:`WholeBodyIK` wraps a Placo ``HumanoidRobot`` (loaded from the robot folder's
mesh-free URDF, e.g. ``robots/talos/talos_placo.urdf``) and a ``KinematicsSolver`` with:

- hard frame tasks on the two foot frames (position and yaw, sole flat),
- a soft CoM task, a soft trunk orientation task (upright, given yaw),
- a soft posture task towards the stand pose (weight ~1e-5, regularisation),
- joint position limits and, optionally, joint velocity limits over ``dt``,
- optionally, joints the IK never moves (``IKSettings.fixed_joints``, e.g. the upper body).

Each :meth:`WholeBodyIK.solve` is one QP step from the current state (call it at the control
rate, 100-250 Hz); it returns joint positions in MuJoCo actuator order.

Floating base: Placo (Pinocchio) stores the base as ``q[:7] = (x, y, z, qx, qy, qz, qw)``;
the MuJoCo free joint is ``(x, y, z, qw, qx, qy, qz)``. Both are the pose of the base body
in the world; :meth:`WholeBodyIK.free_joint_qpos` and :meth:`WholeBodyIK.set_free_joint_qpos`
convert. Joint names are the URDF's on both sides; :class:`JointMap` makes the
actuator ↔ Placo correspondence explicit.
"""

from __future__ import annotations

import logging
import math
import time
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import placo

from steprot.config import check, setting
from steprot.errors import ConfigError, FrameNotFound, SolverError, SteprotError
from steprot.geometry.constraints import Side
from steprot.plants.mujoco.robot import RobotModel
from steprot.plants.mujoco.robot import actuated_joint_names as _actuated
from steprot.plants.wholebody.counter_yaw import CounterYaw, CounterYawSettings
from steprot.plants.wholebody.swing import pose_matrix

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class IKSettings:
    """Weights and limits of the whole-body IK.

    Attributes:
        com_weight: Weight of the soft CoM task [1/m²].
        trunk_weight: Weight of the soft trunk orientation task [1/rad²].
        posture_weight: Weight of the posture regularisation [1/rad²].
        joint_limits: Enforce joint position limits.
        velocity_limits: Enforce the URDF joint velocity limits over each step's ``dt``.
        fixed_joints: Joints (Placo names) the solver never moves: they keep the positions
            last set (:meth:`WholeBodyIK.set_state`), e.g. :func:`upper_body_joints`.
    """

    com_weight: float = setting(1.0, unit="1/m^2", low=0.0)
    trunk_weight: float = setting(1.0, unit="1/rad^2", low=0.0)
    posture_weight: float = setting(1e-5, unit="1/rad^2", low=0.0)
    joint_limits: bool = True
    velocity_limits: bool = True
    fixed_joints: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check(self)


def upper_body_joints(robot: RobotModel, actuated: Sequence[str]) -> tuple[str, ...]:
    """Torso, head, arms, hands: every actuated joint but the legs', in actuator order.

    Args:
        robot: The robot (its leg joints).
        actuated: The model's actuated joints, in actuator order
            (:func:`~steprot.plants.mujoco.robot.actuated_joint_names`).
    """
    legs = set(robot.leg_joints)
    return tuple(n for n in actuated if n not in legs)


def actuated_joint_names_of(robot: RobotModel) -> tuple[str, ...]:
    """The joints the robot's MJCF actuates, in actuator order (compiles the MJCF)."""
    return _actuated(robot.load_model())


@dataclass(frozen=True)
class IKResidual:
    """Distance from the current IK state to its targets.

    Attributes:
        left_position: Left foot position error [m].
        left_angle: Left foot orientation error (rotation angle) [rad].
        right_position: Right foot position error [m].
        right_angle: Right foot orientation error [rad].
        com_position: CoM position error [m].
    """

    left_position: float
    left_angle: float
    right_position: float
    right_angle: float
    com_position: float

    @property
    def max_foot_position(self) -> float:
        """Larger of the two foot position errors [m]."""
        return max(self.left_position, self.right_position)

    @property
    def max_foot_angle(self) -> float:
        """Larger of the two foot orientation errors [rad]."""
        return max(self.left_angle, self.right_angle)


class JointMap:
    """Explicit correspondence between MuJoCo actuators and Placo joints.

    Args:
        actuated_joint_names: MuJoCo joint driven by each actuator, in actuator order (see
            :func:`steprot.plants.mujoco.robot.actuated_joint_names`).
        placo_joint_names: Joint names of the Placo robot.
        rename: Optional MuJoCo joint name → Placo joint name overrides; by default the
            names are the URDF's on both sides.

    Raises:
        FrameNotFound: A MuJoCo joint has no Placo counterpart (the message lists them).
    """

    def __init__(
        self,
        actuated_joint_names: Sequence[str],
        placo_joint_names: Sequence[str],
        *,
        rename: Mapping[str, str] | None = None,
    ):
        rename = dict(rename or {})
        self.mujoco_names: tuple[str, ...] = tuple(actuated_joint_names)
        self.placo_names: tuple[str, ...] = tuple(rename.get(n, n) for n in self.mujoco_names)
        valid = set(placo_joint_names)
        missing = [p for p in self.placo_names if p not in valid]
        if missing:
            raise FrameNotFound(
                f"joints {missing} are not in the Placo robot; valid names: "
                f"{sorted(placo_joint_names)}"
            )
        unmapped = valid - set(self.placo_names)
        if unmapped:
            logger.debug("Placo joints without actuator (held by posture): %s", sorted(unmapped))

    def __len__(self) -> int:
        return len(self.mujoco_names)


def _transform(T: npt.ArrayLike, name: str) -> np.ndarray:
    array = np.asarray(T, dtype=float)
    if array.shape != (4, 4) or not np.isfinite(array).all():
        raise ConfigError(f"{name} must be a finite 4x4 transform, got shape {array.shape}")
    return array


def _flat(T_world_frame: np.ndarray) -> np.ndarray:
    """Keep the position and yaw of a transform, drop roll and pitch."""
    x, y, z = T_world_frame[:3, 3].tolist()
    return pose_matrix(x, y, z, math.atan2(T_world_frame[1, 0], T_world_frame[0, 0]))


def _rotation_angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


def _check_frames(urdf_path: Path, robot: RobotModel) -> None:
    """Fail early, and clearly, when Placo's HumanoidRobot would miss its frames."""
    try:
        links = {link.get("name") for link in ET.parse(urdf_path).getroot().iter("link")}
    except ET.ParseError as e:
        raise SteprotError(f"cannot parse the URDF {urdf_path}: {e}") from e
    needed = [*robot.foot_frames.values(), robot.names.trunk_frame]
    if missing := [f for f in needed if f not in links]:
        raise FrameNotFound(
            f"frames {missing} missing from {urdf_path}; the IK needs {needed}. Rebuild it "
            f"with `python scripts/build_robot.py {robot.name}`."
        )


class WholeBodyIK:
    """Placo whole-body IK: feet (hard), CoM and trunk (soft), posture, limits.

    The robot starts at Placo's neutral configuration (knees straight), which is also the
    initial posture target: call :meth:`set_state` and :meth:`set_posture` with the MuJoCo
    stand keyframe before solving.

    Args:
        robot: The robot (its Placo URDF, foot and trunk frames).
        settings: Task weights and limits.
        urdf_path: Placo-ready URDF; defaults to the robot folder's.
        actuated_joint_names: MuJoCo joint of each actuator, in actuator order; default:
            those of the robot's MJCF.
        rename: MuJoCo → Placo joint name overrides, see :class:`JointMap`.

    Raises:
        SteprotError: The URDF is missing or Placo cannot load it, or it lacks the foot or
            trunk frames.
        FrameNotFound: An actuated joint is not in the Placo robot.
    """

    def __init__(
        self,
        robot: RobotModel,
        settings: IKSettings | None = None,
        *,
        urdf_path: Path | None = None,
        actuated_joint_names: Sequence[str] | None = None,
        rename: Mapping[str, str] | None = None,
    ):
        urdf_path = robot.placo_urdf_path if urdf_path is None else Path(urdf_path)
        if not urdf_path.is_file():
            raise SteprotError(
                f"Placo URDF {urdf_path} does not exist; regenerate it with "
                f"`python scripts/build_robot.py {robot.name}`."
            )
        if actuated_joint_names is None:
            actuated_joint_names = actuated_joint_names_of(robot)
        self.settings = IKSettings() if settings is None else settings
        self.foot_frames, self.trunk_frame = robot.foot_frames, robot.names.trunk_frame
        _check_frames(urdf_path, robot)
        try:
            self.robot = placo.HumanoidRobot(str(urdf_path))
        except (RuntimeError, ValueError) as e:
            raise SteprotError(f"Placo cannot load {urdf_path}: {e}") from e
        self.joint_map = JointMap(actuated_joint_names, self.robot.joint_names(), rename=rename)
        # Index of each actuated joint in Placo's q (revolute: one coordinate each), to read
        # them in one gather instead of one binding call per joint at the IK rate.
        self._q_index = np.array(
            [self.robot.get_joint_offset(n) for n in self.joint_map.placo_names], dtype=int
        )
        self.last_solve_time = float("nan")
        """Wall time of the latest :meth:`solve` [s]."""
        self._build_solver()

    def _build_solver(self) -> None:
        s = self.settings
        solver = placo.KinematicsSolver(self.robot)
        solver.mask_fbase(False)
        solver.enable_joint_limits(s.joint_limits)
        solver.enable_velocity_limits(s.velocity_limits)
        self.robot.update_kinematics()
        self._foot_tasks = {}
        for side, frame in self.foot_frames.items():
            task = solver.add_frame_task(frame, self.robot.get_T_world_frame(frame))
            task.configure(frame, "hard", 1.0, 1.0)
            self._foot_tasks[side] = task
        self._com_task = solver.add_com_task(self.robot.com_world())
        self._com_task.configure("com", "soft", s.com_weight)
        self._trunk_task = solver.add_orientation_task(self.trunk_frame, np.eye(3))
        self._trunk_task.configure("trunk", "soft", s.trunk_weight)
        self._posture_task = solver.add_joints_task()
        self._posture_task.configure("posture", "soft", s.posture_weight)
        valid = set(self.robot.joint_names())
        if unknown := [n for n in s.fixed_joints if n not in valid]:
            raise FrameNotFound(
                f"IKSettings.fixed_joints {unknown} are not joints of the Placo robot; valid "
                f"names: {sorted(valid)}"
            )
        for name in s.fixed_joints:
            solver.mask_dof(name)
        self.solver = solver
        self.set_posture(self.joint_positions())

    # -- state ---------------------------------------------------------------------------------

    def set_joint_positions(self, positions: Mapping[str, float] | npt.ArrayLike) -> None:
        """Set joint positions, by Placo joint name or as an array in actuator order [rad].

        Raises:
            FrameNotFound: A joint name is unknown.
            ConfigError: The array does not have one value per actuator.
        """
        if isinstance(positions, Mapping):
            valid = set(self.robot.joint_names())
            for name, value in positions.items():
                if name not in valid:
                    raise FrameNotFound(
                        f"no joint {name!r} in the Placo robot; valid names: {sorted(valid)}"
                    )
                self.robot.set_joint(name, float(value))
        else:
            array = np.asarray(positions, dtype=float).reshape(-1)
            if array.shape != (len(self.joint_map),):
                raise ConfigError(
                    f"expected {len(self.joint_map)} joint positions in actuator order, "
                    f"got {array.shape[0]}"
                )
            for name, value in zip(self.joint_map.placo_names, array, strict=True):
                self.robot.set_joint(name, float(value))
        self.robot.update_kinematics()

    def joint_positions(self) -> np.ndarray:
        """Current joint positions in MuJoCo actuator order [rad], shape (n_actuators,)."""
        return np.asarray(self.robot.state.q)[self._q_index]

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper joint limits in actuator order [rad], two arrays (n_actuators,)."""
        limits = np.array([self.robot.get_joint_limits(n) for n in self.joint_map.placo_names])
        return limits[:, 0], limits[:, 1]

    def free_joint_qpos(self) -> np.ndarray:
        """Base pose as a MuJoCo free joint (x, y, z, qw, qx, qy, qz), shape (7,)."""
        q = np.asarray(self.robot.state.q)
        return np.concatenate([q[:3], q[6:7], q[3:6]])

    def set_free_joint_qpos(self, qpos: npt.ArrayLike) -> None:
        """Set the base pose from a MuJoCo free joint (x, y, z, qw, qx, qy, qz).

        Raises:
            ConfigError: ``qpos`` does not have 7 values.
        """
        qpos_arr = np.asarray(qpos, dtype=float).reshape(-1)
        if qpos_arr.shape != (7,):
            raise ConfigError(f"a free joint has 7 coordinates, got {qpos_arr.shape[0]}")
        q = np.array(self.robot.state.q)
        q[:3] = qpos_arr[:3]
        q[3:6] = qpos_arr[4:7]
        q[6] = qpos_arr[3]
        q[3:7] /= np.linalg.norm(q[3:7])
        self.robot.state.q = q
        self.robot.update_kinematics()

    def set_state(self, free_joint_qpos: npt.ArrayLike, joint_positions: npt.ArrayLike) -> None:
        """Set the whole configuration from MuJoCo (free joint + actuated joints)."""
        self.set_free_joint_qpos(free_joint_qpos)
        self.set_joint_positions(joint_positions)

    def counter_yaw(self, settings: CounterYawSettings) -> CounterYaw | None:
        """A walk's waist counter-rotation on this IK, ``None`` when off.

        Off when ``settings.gain`` is 0 or when the IK moves the waist itself (not in
        :attr:`IKSettings.fixed_joints`, ``upper_body = "free"``).

        Raises:
            ConfigError: The joint is not one of the Placo robot's.
        """
        if settings.gain <= 0.0:
            return None
        names = self.robot.joint_names()
        if settings.joint not in names:
            raise ConfigError(
                f"counter_yaw.joint {settings.joint!r} is not a joint of the Placo robot; "
                f"valid names: {sorted(names)}",
                field="counter_yaw.joint",
                value=settings.joint,
            )
        if settings.joint not in self.settings.fixed_joints:
            return None
        return CounterYaw(settings, self.robot.get_joint_v_offset(settings.joint))

    def set_posture(self, joint_positions: Mapping[str, float] | npt.ArrayLike) -> None:
        """Set the posture-regularisation target, by name or in actuator order [rad]."""
        if isinstance(joint_positions, Mapping):
            target = {str(k): float(v) for k, v in joint_positions.items()}
        else:
            array = np.asarray(joint_positions, dtype=float).reshape(-1)
            target = dict(zip(self.joint_map.placo_names, map(float, array), strict=True))
        self._posture_task.set_joints(target)

    def T_world_foot(self, side: Side) -> np.ndarray:
        """Current foot frame (sole centre on the sole plane), shape (4, 4).

        Raises:
            FrameNotFound: ``side`` is not a :class:`~steprot.geometry.constraints.Side`.
        """
        if side not in self.foot_frames:
            valid = ", ".join(f"Side.{s.name}" for s in self.foot_frames)
            raise FrameNotFound(f"no foot side {side!r}; valid: {valid}")
        return np.array(self.robot.get_T_world_frame(self.foot_frames[side]))

    def p_world_com(self) -> np.ndarray:
        """Current centre of mass in the world [m], shape (3,)."""
        return np.array(self.robot.com_world())

    def errors(
        self, T_world_left: npt.ArrayLike, T_world_right: npt.ArrayLike, p_world_com: npt.ArrayLike
    ) -> IKResidual:
        """Residuals of the current state against foot and CoM targets.

        The foot targets are flattened (roll and pitch dropped) as in :meth:`solve`.
        """
        residual = {}
        for side, T in ((Side.LEFT, T_world_left), (Side.RIGHT, T_world_right)):
            T_target = _flat(_transform(T, f"T_world_{side.label}"))
            T_now = self.T_world_foot(side)
            residual[f"{side.label}_position"] = float(
                np.linalg.norm(T_now[:3, 3] - T_target[:3, 3])
            )
            residual[f"{side.label}_angle"] = _rotation_angle(T_target[:3, :3].T @ T_now[:3, :3])
        com = np.asarray(p_world_com, dtype=float)
        residual["com_position"] = float(np.linalg.norm(self.p_world_com() - com))
        return IKResidual(**residual)

    # -- solve ---------------------------------------------------------------------------------

    def solve(
        self,
        T_world_left: npt.ArrayLike,
        T_world_right: npt.ArrayLike,
        p_world_com: npt.ArrayLike,
        yaw_trunk: float,
        dt: float,
        counter_yaw: CounterYaw | None = None,
    ) -> np.ndarray:
        """One IK step towards the targets, from the current state.

        Args:
            T_world_left: Left foot target (sole centre), (4, 4); only its position and yaw
                are used, the sole is kept flat.
            T_world_right: Right foot target, (4, 4).
            p_world_com: CoM target [m], (3,).
            yaw_trunk: Trunk yaw target [rad]; the trunk is kept upright. Use
                :func:`steprot.plants.wholebody.swing.mean_yaw` of the feet yaws.
            dt: Time step of this IK step [s] (scales the velocity limits).
            counter_yaw: Turns the (locked) waist against the step's yaw momentum
                (:mod:`~steprot.plants.wholebody.counter_yaw`); ``None``: off.

        Returns:
            Joint positions in MuJoCo actuator order [rad], (n_actuators,).

        Raises:
            ConfigError: Bad target shape or non-positive ``dt``.
            SolverError: Placo's QP failed (e.g. a hard foot target is out of reach within
                the velocity limits of one step).
        """
        if not dt > 0.0:
            raise ConfigError(f"dt must be > 0 s, got {dt}", field="dt", value=dt)
        com = np.asarray(p_world_com, dtype=float).reshape(-1)
        if com.shape != (3,):
            raise ConfigError(f"p_world_com must have 3 coordinates, got {com.shape[0]}")
        for side, T in ((Side.LEFT, T_world_left), (Side.RIGHT, T_world_right)):
            self._foot_tasks[side].T_world_frame = _flat(_transform(T, f"T_world_{side.label}"))
        self._com_task.target_world = com
        c, s = math.cos(yaw_trunk), math.sin(yaw_trunk)  # upright trunk at that yaw
        self._trunk_task.R_world_frame = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.solver.dt = dt
        start = time.perf_counter()
        if counter_yaw is not None:  # the momentum map where the step starts
            row = counter_yaw.yaw_row(self.robot.centroidal_map())
        try:
            dq = self.solver.solve(True)
        except RuntimeError as e:
            raise SolverError(f"Placo IK step failed: {e}") from e
        if counter_yaw is not None:
            name = counter_yaw.settings.joint
            self.robot.set_joint(name, counter_yaw.angle(row, dq, dt, self.robot.get_joint(name)))
        self.robot.update_kinematics()
        self.last_solve_time = time.perf_counter() - start
        return self.joint_positions()
