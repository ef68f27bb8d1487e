"""Swing-foot trajectory properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from robot_fixtures import TALOS

from steprot.errors import ConfigError
from steprot.geometry.footprints import rectangle_gap
from steprot.geometry.rotation import wrap_angle
from steprot.plants.wholebody.feet import slip_correction
from steprot.plants.wholebody.swing import (
    Retargeted,
    Retimed,
    SwingTrajectory,
    mean_yaw,
    min_planar_gap,
    outward_bow,
    pose_matrix,
)

START = np.array([0.0, 0.085, 0.0])
END = np.array([0.4, 0.10, np.deg2rad(20.0)])


@pytest.fixture()
def swing() -> SwingTrajectory:
    return SwingTrajectory(START, END, duration=0.8, lift_height=0.06, bow=0.03)


def test_starts_and_ends_at_the_poses_at_rest(swing: SwingTrajectory) -> None:
    (pose0, vel0), (pose1, vel1) = swing.sample(0.0), swing.sample(swing.duration)
    np.testing.assert_allclose(pose0, [*START[:2], 0.0, START[2]], atol=1e-12)
    np.testing.assert_allclose(pose1, [*END[:2], 0.0, END[2]], atol=1e-12)
    np.testing.assert_allclose(vel0, 0.0, atol=1e-12)
    np.testing.assert_allclose(vel1, 0.0, atol=1e-12)


def test_velocity_matches_finite_differences(swing: SwingTrajectory) -> None:
    t = np.linspace(0.01, 0.79, 40)
    h = 1e-6
    numeric = (swing.sample(t + h)[0] - swing.sample(t - h)[0]) / (2 * h)
    np.testing.assert_allclose(swing.sample(t)[1], numeric, atol=1e-5)


def test_height_peaks_at_lift_height(swing: SwingTrajectory) -> None:
    poses, _ = swing.sample(np.linspace(0.0, swing.duration, 801))
    assert poses[:, 2].max() == pytest.approx(0.06, abs=1e-9)
    assert poses[400, 2] == pytest.approx(0.06)
    assert poses[:, 2].min() >= 0.0


def test_yaw_is_monotone_along_the_shortest_arc() -> None:
    swing = SwingTrajectory([0, 0, np.deg2rad(170)], [0.3, 0, np.deg2rad(-170)], 0.8)
    assert swing.delta_yaw == pytest.approx(np.deg2rad(20.0))
    yaw = swing.sample(np.linspace(0.0, 0.8, 200))[0][:, 3]
    assert np.all(np.diff(yaw) >= 0.0)
    assert yaw[-1] - yaw[0] == pytest.approx(np.deg2rad(20.0))


def test_bow_is_lateral_and_peaks_mid_swing(swing: SwingTrajectory) -> None:
    mid, _ = swing.sample(0.4)
    straight_mid = 0.5 * (START[:2] + END[:2])
    offset = mid[:2] - straight_mid
    assert np.linalg.norm(offset) == pytest.approx(0.03)
    assert np.dot(offset, END[:2] - START[:2]) == pytest.approx(0.0, abs=1e-12)


def test_outward_bow_clears_the_stance_sole() -> None:
    # A right foot swings past a left stance foot yawed by 22.5° (the swing turns 0° -> 45°),
    # 0.13 m to its side: both end poses clear the stance sole but the straight path does not.
    yaw = np.deg2rad(22.5)
    R_stance = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    stance = np.array([0.0, 0.0, yaw])
    start = np.array([*(R_stance @ [-0.2, -0.13]), 0.0])
    end = np.array([*(R_stance @ [0.2, -0.13]), 2 * yaw])
    sole = {"length": TALOS.sole.length, "width": TALOS.sole.width}
    assert min(rectangle_gap(p, stance, **sole) for p in (start, end)) > 0.02
    assert min_planar_gap(SwingTrajectory(start, end, 0.8), stance, **sole) < 0.0
    bow = outward_bow(start, end, stance, clearance=0.02, **sole)
    assert bow < 0.0  # away from the stance foot, i.e. to the right of the travel
    bowed = SwingTrajectory(start, end, 0.8, bow=bow)
    assert min_planar_gap(bowed, stance, **sole) == pytest.approx(0.02, abs=1e-4)


def test_outward_bow_saturates_when_the_end_poses_are_too_close() -> None:
    stance = np.array([0.0, 0.0, 0.0])
    start, end = [-0.2, -0.14, 0.0], [0.2, -0.14, 0.0]
    bow = outward_bow(start, end, stance, length=0.221, width=0.134, clearance=0.05, max_bow=0.1)
    assert bow == -0.1


def test_outward_bow_is_zero_when_straight_clears() -> None:
    stance = np.array([0.0, 0.1, 0.0])
    bow = outward_bow([-0.2, -0.1, 0.0], [0.2, -0.1, 0.0], stance, length=0.221, width=0.134)
    assert bow == 0.0


def test_angle_helpers() -> None:
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)
    assert mean_yaw(np.deg2rad(170), np.deg2rad(-170)) == pytest.approx(np.pi)
    T = pose_matrix(1.0, 2.0, 0.1, np.pi / 2)
    np.testing.assert_allclose(T @ [1, 0, 0, 1], [1.0, 3.0, 0.1, 1.0], atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration": 0.0}, r"duration must be > 0 s, got 0.0"),
        ({"lift_height": -0.01}, r"lift_height must be >= 0 m"),
        ({"start": [0.0, 0.0]}, r"start must be a finite \(x, y, yaw\)"),
        ({"end": [0.0, np.nan, 0.0]}, r"end must be a finite \(x, y, yaw\)"),
        ({"hold": 0.8}, r"hold must be in \[0, duration = 0.8\) s, got 0.8"),
    ],
)
def test_bad_parameters_raise(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {"start": START, "end": END, "duration": 0.8} | kwargs
    with pytest.raises(ConfigError, match=match):
        SwingTrajectory(**args)  # type: ignore[arg-type]


def test_hold_ends_the_planar_motion_early_and_only_descends() -> None:
    held = SwingTrajectory(START, END, duration=0.8, lift_height=0.06, bow=0.03, hold=0.1)
    poses, velocities = held.sample(np.linspace(0.7, 0.8, 11))
    np.testing.assert_allclose(poses[:, [0, 1, 3]], np.tile(END, (11, 1)), atol=1e-12)
    np.testing.assert_allclose(velocities[:, [0, 1, 3]], 0.0, atol=1e-12)
    assert np.all(np.diff(poses[:, 2]) < 0.0) and poses[-1, 2] == pytest.approx(0.0, abs=1e-12)
    t = np.linspace(0.01, 0.79, 40)
    numeric = (held.sample(t + 1e-6)[0] - held.sample(t - 1e-6)[0]) / 2e-6
    np.testing.assert_allclose(held.sample(t)[1], numeric, atol=1e-5)
    for time in (0.0, 0.3, 0.65, 0.75):
        np.testing.assert_allclose(held.pose_at(time), held.sample(time)[0], atol=1e-12)


def test_planar_path_matches_the_poses_also_retargeted(swing: SwingTrajectory) -> None:
    t = np.linspace(0.0, swing.duration, 17)
    moved = swing.retarget(END + [0.05, -0.02, 0.1], 0.3).retarget(END, 0.5)
    assert isinstance(moved, Retargeted)
    for trajectory in (swing, moved):
        expected = np.array([trajectory.pose_at(float(time))[:2] for time in t])
        np.testing.assert_allclose(trajectory.planar_path(t), expected, atol=1e-12)


def test_a_swing_cut_short_goes_on_from_where_the_foot_is_and_lands_on_time(
    swing: SwingTrajectory,
) -> None:
    """The step cut by 2 samples at t = 0.25 s: the swing's clock jumps to 0.45 s, the foot
    does not (its target at 0.45 s is where it was at 0.25 s), and the rest of the swing is
    played faster: at the end it is down at the touch-down pose; a retarget then still
    blends in without a jump and lands at the new pose."""
    cut = Retimed(swing, 0.25, 0.45)
    np.testing.assert_allclose(cut.pose_at(0.45), swing.pose_at(0.25), atol=1e-12)
    np.testing.assert_allclose(cut.pose_at(0.8), swing.pose_at(0.8), atol=1e-12)
    assert cut.pose_at(0.8)[2] == pytest.approx(0.0, abs=1e-12)  # down at touch-down
    mid = cut.pose_at(0.45 + 0.5 * 0.35)  # half the time left: half the rest of the swing
    np.testing.assert_allclose(mid, swing.pose_at(0.25 + 0.5 * 0.55), atol=1e-12)
    t = np.linspace(0.0, 0.8, 17)
    expected = np.array([cut.pose_at(float(time))[:2] for time in t])
    np.testing.assert_allclose(cut.planar_path(t), expected, atol=1e-12)
    moved = cut.retarget(END + [0.0, 0.1, 0.0], 0.45)
    np.testing.assert_allclose(moved.pose_at(0.45), cut.pose_at(0.45), atol=1e-12)
    np.testing.assert_allclose(moved.pose_at(0.8)[:2], END[:2] + [0.0, 0.1], atol=1e-12)
    for trajectory in (cut, moved):  # continuous at the cut: no jump of the target
        after = np.array(trajectory.pose_at(0.45 + 1e-7))
        assert np.abs(after - np.array(trajectory.pose_at(0.45))).max() < 1e-6
    with pytest.raises(ValueError, match="t_from < t_to"):
        Retimed(swing, 0.5, 0.4)


def test_slip_correction_puts_the_swing_foot_where_the_world_wants_it() -> None:
    """Seen from the IK's stance sole (held at its landed pose L), a corrected target sits
    where the world target sits from the real stance sole M, for any slip within the limits;
    beyond them the slip is clipped."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        landed = np.array([*rng.uniform(-2.0, 2.0, 2), rng.uniform(-math.pi, math.pi)])
        measured = landed + np.array([*rng.uniform(-0.03, 0.03, 2), rng.uniform(-0.08, 0.08)])
        world = pose_matrix(*rng.uniform(-2.0, 2.0, 2), 0.05, rng.uniform(-math.pi, math.pi))
        corrected = slip_correction(landed, measured) @ world
        from_ik = np.linalg.inv(pose_matrix(landed[0], landed[1], 0.0, landed[2])) @ corrected
        from_real = np.linalg.inv(pose_matrix(measured[0], measured[1], 0.0, measured[2])) @ world
        np.testing.assert_allclose(from_ik, from_real, atol=1e-12)
    landed = np.array([0.3, -0.1, 0.2])
    far = slip_correction(landed, landed + [0.2, 0.0, math.radians(12.0)])
    limit = slip_correction(landed, landed + [0.05, 0.0, math.radians(5.0)])
    np.testing.assert_allclose(far, limit, atol=1e-12)
    np.testing.assert_allclose(slip_correction(landed, landed), np.eye(4), atol=1e-12)
