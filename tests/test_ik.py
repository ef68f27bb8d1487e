"""Whole-body IK (Placo) of Talos."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from robot_fixtures import SIDES, TALOS, TALOS_JOINTS, TALOS_UPPER_BODY

from steprot.errors import ConfigError, FrameNotFound, SolverError, SteprotError
from steprot.geometry.constraints import Side
from steprot.plants.mujoco import robot as robot_model
from steprot.plants.mujoco.world import World
from steprot.plants.wholebody.ik import IKSettings, JointMap, WholeBodyIK
from steprot.plants.wholebody.swing import SwingTrajectory, mean_yaw, pose_matrix

StandState = tuple[np.ndarray, np.ndarray]


def make_ik(stand: StandState, settings: IKSettings | None = None) -> WholeBodyIK:
    ik = WholeBodyIK(TALOS, settings)
    ik.set_state(*stand)
    ik.set_posture(stand[1])
    return ik


@pytest.fixture()
def ik(stand_state: StandState) -> WholeBodyIK:
    return make_ik(stand_state)


def yaw_of(T: np.ndarray) -> float:
    return float(np.arctan2(T[1, 0], T[0, 0]))


def test_loading_the_ik_model_prints_no_warning(capfd: pytest.CaptureFixture[str]) -> None:
    """Placo's HumanoidRobot warns on stderr (from C++) when the URDF lacks the frames it
    measures the legs and head from; robots/talos/talos_placo.urdf carries them all."""
    WholeBodyIK(TALOS)
    out, err = capfd.readouterr()
    assert "WARNING" not in out + err


def test_placo_and_mujoco_agree_on_feet_and_com(ik: WholeBodyIK, talos_world: World) -> None:
    data = talos_world.data
    for side in SIDES:
        site = data.site(TALOS.foot_frames[side])
        T_world_foot = ik.T_world_foot(side)
        np.testing.assert_allclose(T_world_foot[:3, 3], site.xpos, atol=1e-9)
        np.testing.assert_allclose(T_world_foot[:3, :3], site.xmat.reshape(3, 3), atol=1e-9)
    p_world_com = data.subtree_com[talos_world.model.body(TALOS.names.base_body).id]
    np.testing.assert_allclose(ik.p_world_com(), p_world_com, atol=1e-6)
    np.testing.assert_allclose(ik.free_joint_qpos(), data.qpos[:7], atol=1e-12)


def test_zero_error_when_targets_are_the_current_pose(ik: WholeBodyIK) -> None:
    T_world_left, T_world_right = ik.T_world_foot(Side.LEFT), ik.T_world_foot(Side.RIGHT)
    p_world_com = ik.p_world_com()
    q_before = ik.joint_positions()
    for _ in range(10):
        q = ik.solve(T_world_left, T_world_right, p_world_com, 0.0, dt=0.004)
    residual = ik.errors(T_world_left, T_world_right, p_world_com)
    assert residual.max_foot_position < 1e-9
    assert residual.max_foot_angle < 1e-9
    assert residual.com_position < 1e-6
    np.testing.assert_allclose(q, q_before, atol=1e-4)


def _shifted_target(ik: WholeBodyIK) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    T_world_left, T_world_right = ik.T_world_foot(Side.LEFT), ik.T_world_foot(Side.RIGHT)
    yaw = np.deg2rad(15.0)
    T_target = pose_matrix(T_world_left[0, 3] + 0.1, T_world_left[1, 3], 0.0, yaw)
    p_world_com = np.array([*T_world_right[:2, 3], ik.p_world_com()[2] - 0.03])
    return T_target, T_world_right, p_world_com, mean_yaw(yaw, 0.0)


def test_reaches_shifted_rotated_foot_within_limits(stand_state: StandState) -> None:
    ik = make_ik(stand_state, IKSettings(velocity_limits=False))
    T_left, T_right, p_world_com, yaw_trunk = _shifted_target(ik)
    for _ in range(30):
        q = ik.solve(T_left, T_right, p_world_com, yaw_trunk, dt=0.004)
    residual = ik.errors(T_left, T_right, p_world_com)
    assert residual.max_foot_position < 1e-6
    assert residual.max_foot_angle < 1e-6
    assert residual.com_position < 1e-3
    lower, upper = ik.joint_limits()
    assert np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9)


def test_tracks_a_swing_within_velocity_limits(stand_state: StandState) -> None:
    ik = make_ik(stand_state)
    T_left, T_right, p_world_com, yaw_trunk = _shifted_target(ik)
    T_start = ik.T_world_foot(Side.LEFT)
    swing = SwingTrajectory(
        [*T_start[:2, 3], yaw_of(T_start)], [*T_left[:2, 3], yaw_of(T_left)], 0.8, 0.05
    )
    dt = 0.004
    p_world_com_start = ik.p_world_com()
    q_previous = ik.joint_positions()
    velocity_limit = np.array(
        [
            ik.robot.model.velocityLimit[ik.robot.get_joint_v_offset(n)]
            for n in ik.joint_map.placo_names
        ]
    )
    worst_ratio = 0.0
    for t in np.arange(1, 201) * dt:
        blend = min(t / 0.4, 1.0)  # shift the CoM over the stance foot first
        p_com = (1 - blend) * p_world_com_start + blend * p_world_com
        T_swing = swing.T_world_swing(t)
        q = ik.solve(T_swing, T_right, p_com, yaw_trunk * min(t / 0.8, 1.0), dt=dt)
        worst_ratio = max(
            worst_ratio, float(np.max(np.abs(q - q_previous) / (velocity_limit * dt)))
        )
        q_previous = q
        residual = ik.errors(T_swing, T_right, p_com)
        # One linearised step per tick: second-order tracking error only.
        assert residual.max_foot_position < 1e-5 and residual.max_foot_angle < 1e-5
    assert worst_ratio <= 1.0 + 1e-6
    assert ik.errors(T_left, T_right, p_world_com).max_foot_position < 1e-5
    lower, upper = ik.joint_limits()
    assert np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9)


def test_solve_returns_mujoco_actuator_order(
    ik: WholeBodyIK, talos_world_model: mujoco.MjModel
) -> None:
    assert ik.joint_map.mujoco_names == robot_model.actuated_joint_names(talos_world_model)
    key = talos_world_model.key(TALOS.names.stand_keyframe)
    np.testing.assert_allclose(ik.joint_positions(), key.ctrl, atol=1e-12)


# -- error paths -------------------------------------------------------------------------------


def test_infeasible_hard_target_raises_solver_error(ik: WholeBodyIK) -> None:
    T_far = pose_matrix(0.5, 0.1, 0.0, 0.0)
    with pytest.raises(SolverError, match="Infeasible"):
        ik.solve(T_far, ik.T_world_foot(Side.RIGHT), ik.p_world_com(), 0.0, dt=0.004)


def test_missing_or_broken_urdf_raises(tmp_path: Path) -> None:
    with pytest.raises(SteprotError, match="build_robot.py"):
        WholeBodyIK(TALOS, urdf_path=tmp_path / "talos.urdf")
    (tmp_path / "broken.urdf").write_text("<robot><link></robot>")
    with pytest.raises(SteprotError, match="cannot parse the URDF"):
        WholeBodyIK(TALOS, urdf_path=tmp_path / "broken.urdf")
    links = "".join(f'<link name="{n}"/>' for n in ("left_foot", "right_foot", "trunk"))
    two_roots = f'<robot name="x">{links}</robot>'
    (tmp_path / "two_roots.urdf").write_text(two_roots)
    with pytest.raises(SteprotError, match="Placo cannot load"):
        WholeBodyIK(TALOS, urdf_path=tmp_path / "two_roots.urdf")


def test_urdf_without_foot_frames_raises(tmp_path: Path) -> None:
    urdf = TALOS.placo_urdf_path.read_text().replace('"left_foot"', '"left_toe"')
    path = tmp_path / "talos.urdf"
    path.write_text(urdf)
    with pytest.raises(FrameNotFound, match=r"frames \['left_foot'\] missing"):
        WholeBodyIK(TALOS, urdf_path=path)


def test_unknown_joint_names_list_the_valid_ones(ik: WholeBodyIK) -> None:
    with pytest.raises(FrameNotFound, match=r"\['knee'\] are not in the Placo robot.*leg_left_4"):
        JointMap(["knee"], ik.robot.joint_names())
    with pytest.raises(FrameNotFound, match="no joint 'knee'.*valid names"):
        ik.set_joint_positions({"knee": 0.1})
    with pytest.raises(FrameNotFound, match="no foot side 'middle'"):
        ik.T_world_foot("middle")


def test_rename_maps_mujoco_to_placo_names(ik: WholeBodyIK) -> None:
    joint_map = JointMap(["knee"], ik.robot.joint_names(), rename={"knee": "leg_left_4_joint"})
    assert joint_map.placo_names == ("leg_left_4_joint",)


def test_bad_shapes_and_dt_raise(ik: WholeBodyIK) -> None:
    T_left, T_right, p_com = (
        ik.T_world_foot(Side.LEFT),
        ik.T_world_foot(Side.RIGHT),
        ik.p_world_com(),
    )
    with pytest.raises(ConfigError, match="dt must be > 0 s, got 0.0"):
        ik.solve(T_left, T_right, p_com, 0.0, dt=0.0)
    with pytest.raises(ConfigError, match="T_world_left must be a finite 4x4"):
        ik.solve(T_left[:3], T_right, p_com, 0.0, dt=0.004)
    with pytest.raises(ConfigError, match="p_world_com must have 3"):
        ik.solve(T_left, T_right, p_com[:2], 0.0, dt=0.004)
    with pytest.raises(ConfigError, match="expected 32 joint positions"):
        ik.set_joint_positions(np.zeros(31))
    with pytest.raises(ConfigError, match="free joint has 7"):
        ik.set_free_joint_qpos(np.zeros(6))


def test_bad_settings_raise() -> None:
    with pytest.raises(
        ConfigError,
        match=r"IKSettings.posture_weight = -1.0 is invalid: .* number >= 0 \[1/rad\^2\]",
    ):
        IKSettings(posture_weight=-1.0)
    with pytest.raises(
        ConfigError, match=r"IKSettings.fixed_joints = \('a', 2\) is invalid at item 1"
    ):
        IKSettings(fixed_joints=("a", 2))  # type: ignore[arg-type]


def test_fixed_joints_never_move_and_the_legs_track_the_com(stand_state: StandState) -> None:
    """The walk's locked upper body: the legs alone carry the CoM 5 cm forward.

    The free IK bends the torso for the same target (the control case), which is what the
    walk locks out (docs/wholebody.md, IK).
    """
    upper = [TALOS_JOINTS.index(n) for n in TALOS_UPPER_BODY]
    moved = {}
    for label, fixed in (("locked", TALOS_UPPER_BODY), ("free", ())):
        ik = make_ik(stand_state, IKSettings(fixed_joints=fixed))
        T_left, T_right = ik.T_world_foot(Side.LEFT), ik.T_world_foot(Side.RIGHT)
        target = ik.p_world_com() + np.array([0.05, 0.0, 0.0])
        q0 = ik.joint_positions()
        for _ in range(100):
            q = ik.solve(T_left, T_right, target, 0.0, dt=0.01)
        moved[label] = float(np.abs(q[upper] - q0[upper]).max())
        residual = ik.errors(T_left, T_right, target)
        assert residual.com_position < 1e-3, label
        assert residual.max_foot_position < 1e-6, label
    assert moved["locked"] == 0.0
    assert moved["free"] > np.radians(0.5)


def test_unknown_fixed_joint_lists_the_valid_ones() -> None:
    with pytest.raises(FrameNotFound, match=r"fixed_joints \['elbow'\] are not joints"):
        WholeBodyIK(TALOS, IKSettings(fixed_joints=("elbow",)))
