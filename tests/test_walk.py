"""Whole-body walks: the CI checks on falls and foot crossing."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from robot_fixtures import TALOS, TALOS_JOINTS, TALOS_UPPER_BODY

from steprot.crowd import crowd_for
from steprot.errors import ConfigError
from steprot.geometry.constraints import Side
from steprot.loop import Observer, Outcome, Script, Turn, Walk
from steprot.plants.mujoco import robot as robot_model
from steprot.plants.mujoco.world import World
from steprot.plants.wholebody.checks import Monitor
from steprot.plants.wholebody.ik import IKSettings, WholeBodyIK
from steprot.plants.wholebody.plant import Frame
from steprot.plants.wholebody.profile import counter_yaw_settings, tracking_settings, walk_mpc
from steprot.plants.wholebody.result import WalkSummary
from steprot.plants.wholebody.session import WalkCase, WalkRunner, case_from_scenario
from steprot.plants.wholebody.settings import (
    CheckThresholds,
    StopSettings,
    TrackingSettings,
    WalkSettings,
    walk_settings,
)
from steprot.plants.wholebody.stepping import base_push
from steprot.plants.wholebody.swing import pose_matrix
from steprot.scenario import load_scenario


def case(duration: float, speed: float, **changes: object) -> WalkCase:
    return WalkCase(mpc=walk_mpc(), walk=WalkSettings(), duration=duration, speed=speed, **changes)  # type: ignore[arg-type]


def assert_clean(result) -> None:  # type: ignore[no-untyped-def]
    assert result.outcome is Outcome.COMPLETED, result.event
    assert not result.extras.fell
    assert result.extras.foot_crossings == 0
    assert result.extras.min_foot_gap_m > 0.0


def test_straight_walk(walk_runner: WalkRunner) -> None:
    result = walk_runner.run(case(4.0, 0.3))
    assert_clean(result)
    assert len(result.landings) == 5
    assert result.distance_m > 0.6
    assert result.max_step_position_error <= 0.02
    assert result.max_step_yaw_error <= math.radians(2.0)
    assert WalkSummary.of(result).passed


def test_turning_walk(walk_runner: WalkRunner) -> None:
    result = walk_runner.run(
        case(5.6, 0.2, turn=math.radians(60.0), turn_rate=math.radians(15.0) / 0.8)
    )
    assert_clean(result)
    assert result.max_yaw_change > math.radians(5.0)  # it really turns
    total = math.remainder(result.landings[-1].landed_pose[2], math.tau)
    assert total > math.radians(25.0)
    assert result.max_step_position_error <= 0.02
    # The step lock (robots/talos/wholebody.toml) freezes step 1 for the last 0.2 s of the
    # swing: without it the MPC kept rotating it and landed yaw errors reached 2.4-2.8°.
    assert result.max_step_yaw_error <= math.radians(2.0)
    assert WalkSummary.of(result).passed


def test_short_crowd_walk(walk_runner: WalkRunner) -> None:
    scenario = load_scenario("scenario_a")
    crowd = crowd_for(scenario.crowd, scenario.seed, 2)
    result = walk_runner.run(case(3.2, 0.3, crowd=crowd))
    assert_clean(result)
    assert result.min_pedestrian_distance < math.inf
    assert result.max_step_position_error <= 0.02
    assert result.max_step_yaw_error <= math.radians(2.0)


def test_the_walk_moves_only_the_legs(walk_runner: WalkRunner) -> None:
    """``upper_body = "locked"`` (the default): torso, head and arm servo targets stay at the
    stand keyframe through settling and walking, but for the waist's counter-rotation
    (``[counter_yaw]``, within its limit); ``"free"`` lets the IK move them."""
    model = walk_runner.world(case(1.6, 0.3)).model
    waist = counter_yaw_settings("talos")
    upper = [TALOS_JOINTS.index(n) for n in TALOS_UPPER_BODY if n != waist.joint]
    turns = TALOS_JOINTS.index(waist.joint)
    legs = [TALOS_JOINTS.index(n) for n in TALOS.leg_joints]
    stand = model.key(TALOS.names.stand_keyframe).ctrl
    spans = {}
    for mode in ("locked", "free"):
        ctrl: list[np.ndarray] = []

        class Record(Observer):
            def on_frame(self, frame: object) -> None:
                assert isinstance(frame, Frame)
                ctrl.append(frame.data.ctrl.copy())  # noqa: B023 - used within this iteration

        walk = WalkSettings(tracking=TrackingSettings(upper_body=mode))
        walk_case = dataclasses.replace(case(1.6, 0.3), walk=walk)
        result = walk_runner.run(walk_case, observers=[Record()])
        assert_clean(result)
        c = np.array(ctrl)
        spans[mode] = float(np.abs(c[:, upper] - stand[upper]).max())
        assert np.ptp(c[:, legs], axis=0).max() > 0.05, mode  # the legs do walk
        if mode == "locked":
            turned = float(np.abs(c[:, turns] - stand[turns]).max())
            assert 0.01 < turned <= waist.limit + 1e-9
    assert spans["locked"] == 0.0
    assert spans["free"] > 1e-3


def test_a_push_reaches_the_mpc_as_a_stumble(walk_runner: WalkRunner) -> None:
    """A 300 N push for 0.1 s (56 mm of capture point at most) in a straight walk: the MPC steps
    start from the stumble (``state_feedback_limit``) and Talos walks on; the same walk
    without the push never goes beyond the limit."""
    pushed = walk_runner.run(case(5.0, 0.3), disturbance=base_push((300.0, 0.0), 2.0, 0.1))
    assert_clean(pushed)
    assert pushed.extras.counts.stumble_steps >= 1
    calm = walk_runner.run(case(5.0, 0.3))
    assert_clean(calm)
    assert calm.extras.counts.stumble_steps == 0
    pushed_error = pushed.extras.counts.max_capture_point_error_m
    assert pushed_error > 0.02 > calm.extras.counts.max_capture_point_error_m


def test_push_is_reported_as_fall(walk_runner: WalkRunner) -> None:
    result = walk_runner.run(case(4.0, 0.2), disturbance=base_push((0.0, 1500.0), 1.0, 0.15))
    assert result.extras.fell
    assert result.outcome is Outcome.FELL
    assert "t=1." in result.event or "t=2." in result.event
    assert not WalkSummary.of(result).passed


def test_crossed_feet_are_reported(talos_world: World, stand_state) -> None:  # type: ignore[no-untyped-def]
    """Left sole placed behind and to the right of the right one: a crossing."""
    ik = WholeBodyIK(TALOS, IKSettings(velocity_limits=False))
    ik.set_state(*stand_state)
    ik.set_posture(stand_state[1])
    T_right = ik.T_world_foot(Side.RIGHT)
    p_right = T_right[:3, 3]
    com = ik.p_world_com()
    monitor = Monitor(talos_world.model, None, TALOS)
    data = talos_world.data
    qpos_idx = robot_model.joint_qpos_indices(
        talos_world.model, robot_model.actuated_joint_names(talos_world.model)
    )
    targets = np.linspace(
        [p_right[0], p_right[1] + 0.2], [p_right[0] - 0.05, p_right[1] - 0.03], 300
    )
    for x, y in targets:  # velocity-limited steps along the way
        q = ik.solve(
            pose_matrix(x, y, 0.06, 0.0), T_right, [com[0], p_right[1], com[2]], 0.0, 0.004
        )
        data.qpos[:7] = ik.free_joint_qpos()
        data.qpos[qpos_idx] = q
        mujoco.mj_forward(talos_world.model, data)
        monitor.after_ik(data)
    assert monitor.foot_crossings >= 1
    assert monitor.wrong_side.count >= 1
    assert monitor.overlap.count >= 1
    assert monitor.min_gap < 0.0


def test_tightest_joint_leaves_out_joints_resting_at_a_limit(talos_world: World) -> None:
    """Talos's grippers stand closed against their stop: the tightest joint is the one the walk
    drives nearest a limit, here the left knee bent to 2° of its limit, not a gripper at 0°."""
    model, data = talos_world.model, talos_world.data
    monitor = Monitor(model, None, TALOS)
    rest = {n for n, r in zip(monitor.joint_names, monitor.rests_at_limit, strict=True) if r}
    assert rest == {"gripper_left_joint", "gripper_right_joint"}
    knee = model.joint("leg_left_4_joint")
    data.qpos[knee.qposadr[0]] = knee.range[1] - math.radians(2.0)
    mujoco.mj_forward(model, data)
    monitor.after_ik(data)
    joint, margin = monitor.tightest_joint()
    assert joint == "leg_left_4_joint"
    assert math.degrees(margin) == pytest.approx(2.0, abs=1e-6)
    grippers = [monitor.joint_names.index(n) for n in rest]
    assert np.all(monitor.min_joint_margin[grippers] < math.radians(0.1))  # still measured


def test_ik_rate_must_fill_the_mpc_period(walk_runner: WalkRunner) -> None:
    # 125 Hz divides the 500 Hz physics but gives 12.5 IK steps in a 0.1 s period: rounded,
    # every period would be 0.096 s and the robot would drift behind its plan.
    slow = WalkSettings(tracking=TrackingSettings(ik_rate=125.0))
    with pytest.raises(ConfigError, match=r"ik_rate = 125 Hz does not give a whole number"):
        walk_runner.run(dataclasses.replace(case(1.0, 0.3), walk=slow))


def test_a_scenario_chooses_the_walks_mpc_settings(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """``[walk.mpc]`` of a scenario wins over ``wholebody.toml`` for the walk only: the walk
    keeps the paper's fallback there while the reduced experiments never see the table."""
    scene = (load_scenario("scenario_a").source or "").read_text()  # type: ignore[union-attr]
    default = case_from_scenario(load_scenario("scenario_a"))
    assert default.mpc.fallback == "reduced_distance"  # robots/talos/wholebody.toml
    assert default.mpc.last_resort == "no_pedestrians"
    assert load_scenario("scenario_a").mpc.last_resort == "last_plan"  # the reduced model's
    path = tmp_path / "paper_fallback.toml"
    path.write_text(
        scene + '\n[walk.mpc]\nfallback = "last_plan"\nlast_resort = "last_plan"\nstep_lock = 3\n'
    )
    scenario = load_scenario(path)
    walk = case_from_scenario(scenario)
    assert (walk.mpc.fallback, walk.mpc.last_resort, walk.mpc.step_lock) == (
        "last_plan",
        "last_plan",
        3,
    )
    assert walk.mpc.step_retarget == default.mpc.step_retarget  # the rest of wholebody.toml
    assert scenario.mpc.fallback == "last_plan" and scenario.mpc.step_lock == 0  # reduced
    path.write_text(scene + "\n[walk.mpc]\nstep_locks = 3\n")
    with pytest.raises(ConfigError, match=r"unknown key 'walk\.mpc\.step_locks'.* step_lock"):
        case_from_scenario(load_scenario(path))
    path.write_text(scene + "\n[walk.mpc]\ndtheta_deg = 15.0\n")  # [mpc]'s keys and units
    assert case_from_scenario(load_scenario(path)).mpc.dtheta == pytest.approx(math.radians(15))
    path.write_text(scene + "\n[walk]\nmpc = 3\n")
    with pytest.raises(ConfigError, match=r"walk\.mpc = 3 is invalid: expected a table"):
        case_from_scenario(load_scenario(path))


def test_walk_settings_reject_bad_values() -> None:
    with pytest.raises(ConfigError, match=r"TrackingSettings.ik_rate = 300.0 Hz does not divide"):
        TrackingSettings(ik_rate=300.0)
    with pytest.raises(ConfigError, match=r"TrackingSettings.state_feedback = 1\.5 .* in \[0, 1\]"):
        TrackingSettings(state_feedback=1.5)
    for bad in (0.0, -0.02, math.nan):
        with pytest.raises(
            ConfigError, match=r"TrackingSettings.state_feedback_limit = .* > 0 \[m\], or inf"
        ):
            TrackingSettings(state_feedback_limit=bad)
    assert TrackingSettings(state_feedback_limit=math.inf).state_feedback_limit == math.inf
    with pytest.raises(ConfigError, match=r"TrackingSettings.dcm_filter = -0\.01"):
        TrackingSettings(dcm_filter=-0.01)
    with pytest.raises(
        ConfigError, match=r"TrackingSettings.upper_body = 'floppy' .* one of 'locked', 'free'"
    ):
        TrackingSettings(upper_body="floppy")
    with pytest.raises(
        ConfigError, match=r"StopSettings.dcm_gain = -0\.1 is invalid: .* number in \[0, 5\]"
    ):
        StopSettings(dcm_gain=-0.1)
    with pytest.raises(ConfigError, match=r"StopSettings.dcm_gain = 6\.0 .* in \[0, 5\]"):
        StopSettings(dcm_gain=6.0)
    with pytest.raises(ConfigError, match=r"StopSettings.dcm_hold = 1\.5 .* in \[0, 1\]"):
        StopSettings(dcm_hold=1.5)
    with pytest.raises(
        ConfigError,
        match=r"StopSettings.dcm_fade = 0\.0 is invalid: it must be a finite number > 0 \[s\]",
    ):
        StopSettings(dcm_fade=0.0)
    with pytest.raises(ConfigError, match=r"StopSettings.convergence = -1\.0 is invalid"):
        StopSettings(convergence=-1.0)
    with pytest.raises(ConfigError, match=r"CheckThresholds.fall_height = nan is invalid"):
        CheckThresholds(fall_height=math.nan)
    with pytest.raises(ConfigError, match="CheckThresholds.step_position_tolerance = 'x'"):
        CheckThresholds(step_position_tolerance="x")  # type: ignore[arg-type]


def test_walk_settings_must_fit_in_the_mpc_step() -> None:
    """Each value alone is in range; together they leave no swing in the MPC's step."""
    base = case_from_scenario(load_scenario("scenario_a"), crowd_id=None)
    tracking = TrackingSettings(double_support=0.6, touchdown_hold=0.3)
    cramped = dataclasses.replace(base.walk, tracking=tracking)
    with pytest.raises(ConfigError, match=r"touchdown_hold = 0\.3 s is not shorter than the"):
        dataclasses.replace(base, walk=cramped)
    fast = dataclasses.replace(base.mpc, samples_per_step=5)  # 0.5 s steps
    slow_ds = dataclasses.replace(base.walk, tracking=TrackingSettings(double_support=0.55))
    with pytest.raises(ConfigError, match=r"double_support = 0\.55 s leaves no swing"):
        dataclasses.replace(base, mpc=fast, walk=slow_ds)


def test_walk_table_maps_onto_the_settings() -> None:
    walk = walk_settings(
        {
            "tracking": {"dcm_gain": 0.3},
            "stop": {"capture_time": 0.5},
            "checks": {"step_yaw_tolerance_deg": 3.0},
        }
    )
    assert walk.tracking.dcm_gain == 0.3 and walk.stop.capture_time == 0.5
    assert walk.checks.step_yaw_tolerance == pytest.approx(math.radians(3.0))
    assert walk_settings({}) == WalkSettings()
    with pytest.raises(ConfigError, match=r"unknown table walk.bogus in \[walk\]; valid: "):
        walk_settings({"bogus": {}})
    with pytest.raises(
        ConfigError, match=r"unknown key 'walk.stop.dcm'; valid keys of \[walk.stop\]"
    ):
        walk_settings({"stop": {"dcm": 1.0}})
    with pytest.raises(ConfigError, match=r"walk.tracking = 0.2 is invalid: expected a table"):
        walk_settings({"tracking": 0.2})
    with pytest.raises(
        ConfigError, match=r"walk.tracking.lift_height = 0.5 is invalid: .* in \[0, 0.3\] \[m\]"
    ):
        walk_settings({"tracking": {"lift_height": 0.5}})
    with pytest.raises(ConfigError, match=r"walk.checks.step_yaw_tolerance_deg = 'big'"):
        walk_settings({"checks": {"step_yaw_tolerance_deg": "big"}})
    with pytest.raises(
        ConfigError, match=r"walk.tracking.upper_body = 1 is invalid: .* one of 'locked'"
    ):
        walk_settings({"tracking": {"upper_body": 1}})
    assert walk_settings({"tracking": {"upper_body": "free"}}).tracking.upper_body == "free"


def test_a_robots_tracking_table_is_what_a_scenario_overrides(tmp_path: Path) -> None:
    path = tmp_path / "wholebody.toml"
    path.write_text("[tracking]\nstate_feedback_limit = inf\ndcm_gain = 0.3\n")
    robot = tracking_settings(path=path)
    assert math.isinf(robot.state_feedback_limit) and robot.dcm_gain == 0.3
    assert robot.lift_height == TrackingSettings().lift_height
    walk = walk_settings({"tracking": {"dcm_gain": 0.5}}, tracking=robot)
    assert walk.tracking.dcm_gain == 0.5 and math.isinf(walk.tracking.state_feedback_limit)
    assert walk_settings({}, tracking=robot).tracking == robot
    assert tracking_settings("talos") == TrackingSettings()
    path.write_text("[tracking]\ndcm = 1.0\n")
    with pytest.raises(ConfigError, match=r"wholebody\.toml.*tracking\.dcm"):
        tracking_settings(path=path)


def test_walk_case_is_reproducible(walk_runner: WalkRunner) -> None:
    """The same case walks the same steps, whatever the runner walked in between: its cached
    world and IK start every walk afresh."""
    first = walk_runner.run(case(1.6, 0.3))
    assert len(first.landings) >= 1  # the comparison below compares steps
    other = walk_runner.run(case(1.6, 0.5))
    assert other.com_path[-1, 0] != first.com_path[-1, 0]  # a walk that ends elsewhere
    second = walk_runner.run(case(1.6, 0.3))
    np.testing.assert_array_equal(
        [s.landed_pose for s in first.landings], [s.landed_pose for s in second.landings]
    )
    np.testing.assert_array_equal(first.com_path, second.com_path)


def test_talos_profile_has_its_step_region_and_lock() -> None:
    mpc = walk_mpc()
    assert mpc.step_lock >= 1
    assert mpc.step_retarget is not None and 0.0 < mpc.step_retarget <= 0.05  # wholebody.toml
    region = mpc.robot.step_region
    assert region is not None and not mpc.robot.step_box  # the derived region, not a box
    assert region.inner_distance == pytest.approx(mpc.robot.separation)
    assert mpc.robot.foot_length < TALOS.sole.length  # effective sole inside the real one
    # The walk's feedback is on by default (docs/wholebody.md).
    assert TrackingSettings().dcm_gain > 0.0 and StopSettings().dcm_gain > 0.0


def test_talos_profile_reads_the_robot_profile() -> None:
    from steprot.geometry.region import load_step_region
    from steprot.resources import robot_dir
    from steprot.scenario import load_robot_profile, scenario_from_mapping

    profile = load_robot_profile("talos")  # the region is a robot (scenario) setting
    assert profile["step_region"] == load_step_region(robot_dir("talos") / "step_region.toml")
    assert walk_mpc().robot.step_region == profile["step_region"]
    # A scenario on the Talos profile keeps its own robot values in the whole-body walk.
    scenario = scenario_from_mapping({"robot": {"profile": "talos", "step_width": 0.25}})
    assert walk_mpc(scenario.mpc).robot.step_width == 0.25
    again = scenario_from_mapping(scenario.to_dict())
    assert again.mpc.robot.step_region == scenario.mpc.robot.step_region


def test_walk_log_carries_its_settings(walk_runner: WalkRunner, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from steprot.plants.wholebody.log import WalkLog
    from steprot.viewer.recording import load_recording

    walk = case(0.8, 0.3)
    log = WalkLog()
    path = log.save(tmp_path / "walk.npz", walk_runner.run(walk, observers=[log]))
    mpc, r = walk.mpc, walk.mpc.robot
    with np.load(path) as a:
        assert str(a["method"]) == mpc.method
        assert float(a["dtheta"]) == pytest.approx(mpc.dtheta)
        assert int(a["iterations"]) == mpc.iterations
        assert float(a["safety_distance"]) == mpc.safety_distance
        assert float(a["fov_radius"]) == mpc.fov_radius
        np.testing.assert_allclose(a["foot_size"], [r.foot_length, r.foot_width])
        np.testing.assert_allclose(a["stride_size"], [r.stride_length, r.stride_width])
        intervals = a["mpc_intervals"]  # (M, 3, 2): lo <= yaw <= hi for every planned foot
        assert intervals.shape == (*a["mpc_footsteps"].shape[:2], 2)
        yaw = a["mpc_footsteps"][..., 2]
        assert np.all(intervals[..., 0] <= yaw + 1e-9) and np.all(yaw <= intervals[..., 1] + 1e-9)
        # The planned CoP: sample 0 where the plan starts, and for a feasible plan the next
        # sample inside the effective sole of the support or of the first free step (eq. 6).
        cop, feet, feasible = a["mpc_cop"], a["mpc_footsteps"], a["mpc_feasible"]
        assert cop.shape == a["mpc_com"].shape and feasible.sum() > 0.9 * len(feasible)
        half = a["foot_size"] / 2 + 1e-6
        for k in np.flatnonzero(feasible):
            d = cop[k, 1] - feet[k, :2, :2]  # (2, 2): from the support and the first step
            c, s = np.cos(feet[k, :2, 2]), np.sin(feet[k, :2, 2])
            local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
            assert np.any(np.all(np.abs(local) <= half, axis=1)), (k, cop[k, 1], feet[k])
    rec = load_recording(path)
    assert rec.geometry.foot == (r.foot_length, r.foot_width)
    assert rec.frame(len(rec.times) - 1).planned[0].interval is not None


def test_the_last_resort_walks_on_and_the_log_says_when(walk_runner: WalkRunner, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A pedestrian walking at Talos at 1.5 m/s, 0.2 m off its line, leaves MPC steps where not
    even the fallback's lowest distance (0.5 m) can be kept: Talos executes the plan without the
    pedestrians there and walks on. The walk log marks those steps, and its marks add up to the
    walk's counts."""
    from steprot.crowd.model import Crowd
    from steprot.plants.wholebody.log import WalkLog

    base = case_from_scenario(load_scenario("scenario_a"), crowd_id=0)
    assert base.crowd is not None
    oncoming = Crowd(np.array([[4.0, 0.2]]), np.array([[-1.5, 0.0]]), radius=base.crowd.radius)
    walk = dataclasses.replace(base, crowd=oncoming, duration=8.0)
    assert walk.mpc.last_resort == "no_pedestrians"
    log = WalkLog()
    result = walk_runner.run(walk, observers=[log])
    assert result.outcome is Outcome.COMPLETED and result.extras.counts.stops == 0
    assert result.loop.plans_without_pedestrians >= 1
    with np.load(log.save(tmp_path / "walk.npz", result)) as a:
        relaxed, blind, feasible = a["mpc_relaxed"], a["mpc_without_pedestrians"], a["mpc_feasible"]
        assert relaxed.sum() == result.loop.relaxed_plans
        assert blind.sum() == result.loop.plans_without_pedestrians
        assert np.all(relaxed[blind]) and not np.any(feasible[relaxed])
        assert float(a["cop_tightening"]) == walk.mpc.cop_tightening > 0.0  # wholebody.toml's
        # The soles' contact: on average they carry the robot's weight, and a loaded sole's
        # CoP lies inside it (the real sole, 0.221 x 0.134 m).
        model = walk_runner.world(walk).model
        weight = float(model.body_subtreemass[model.body(TALOS.names.base_body).id]) * 9.81
        force, cop = a["sole_force"], a["sole_cop"]
        assert force.sum(axis=1).mean() == pytest.approx(weight, rel=0.05)
        loaded = force > 0.0
        half = np.array([TALOS.sole.length, TALOS.sole.width]) / 2
        assert np.all(np.abs(cop[loaded]) <= half + 1e-3)
        assert np.isnan(cop[~loaded]).all() and loaded.all(axis=1).any()


def test_stop_trajectory_rests_at_goal() -> None:
    from steprot.plants.wholebody.stand import StandTrajectory, clip_to_polygon, support_polygon

    start = np.array([[0.1, 0.3, -0.5], [0.0, -0.1, 0.2]])
    traj = StandTrajectory(start, [0.2, 0.05], 1.0)
    np.testing.assert_allclose(traj.state(0.0), start, atol=1e-12)
    np.testing.assert_allclose(traj.state(1.0 - 1e-9)[:, 0], [0.2, 0.05], atol=1e-6)
    np.testing.assert_allclose(traj.state(1.0 - 1e-9)[:, 1:], 0.0, atol=1e-6)
    poly = support_polygon(
        [np.array([0.0, 0.1, 0.0]), np.array([0.0, -0.1, 0.0])], length=0.2, width=0.1, margin=0.02
    )
    np.testing.assert_allclose(clip_to_polygon([0.0, 0.0], poly), [0.0, 0.0])
    np.testing.assert_allclose(clip_to_polygon([0.5, 0.0], poly), [0.08, 0.0], atol=1e-12)


def test_dcm_feedback_is_proportional_and_never_jumps() -> None:
    """A constant capture-point error gives a constant correction -k e (not a growing one), and
    a gain step moves the correction gradually, at the filter's pace."""
    from steprot.plants.wholebody.feedback import DcmFeedback, stop_fade

    dt = 0.004
    fb = DcmFeedback(dt, filter_time=0.03)
    error = np.array([0.02, -0.01])
    for _ in range(500):  # 2 s, many filter time constants
        offset = fb.update(error, 0.2)
    np.testing.assert_allclose(offset, -0.2 * error, rtol=1e-9)
    steps = []
    for _ in range(100):  # walking -> stopping: the gain goes 0.2 -> 0.5
        before = fb.offset.copy()
        steps.append(np.abs(fb.update(error, 0.5) - before).max())
    assert max(steps) <= fb.alpha * 0.3 * np.abs(error).max() + 1e-15  # no jump
    np.testing.assert_allclose(fb.offset, -0.5 * error, rtol=1e-3)
    unfiltered = DcmFeedback(dt, filter_time=0.0)
    np.testing.assert_allclose(unfiltered.update(error, 0.5), -0.5 * error)
    assert stop_fade(0.5, hold=1.0, fade=1.0) == 1.0
    assert stop_fade(1.5, hold=1.0, fade=1.0) == pytest.approx(0.5)
    assert stop_fade(3.0, hold=1.0, fade=1.0) == 0.0


def test_partial_state_withholds_a_small_error_and_passes_a_stumbles_excess() -> None:
    """Below the limit the MPC gets the share K of the error; beyond it the capture point it
    starts from stays exactly (1 − K) · limit from the measured one, in the error's direction,
    and ``inf`` keeps K for any error."""
    from steprot.plants.wholebody.feedback import partial_state

    w, K, limit = 3.5, 0.1, 0.02
    nominal = np.array([[0.30, 0.20, 0.5], [-0.05, 0.10, -0.2]])

    def xi(x: np.ndarray) -> np.ndarray:
        return x[:, 0] + x[:, 1] / w

    small = nominal.copy()
    small[:, 0] += [0.006, -0.004]
    small[:, 1] += [0.014, 0.007]  # ‖Δξ‖ ≈ 8 mm
    np.testing.assert_allclose(
        partial_state(nominal, small, K, limit, w).state, nominal + K * (small - nominal)
    )
    large = nominal.copy()
    large[:, 0] += [0.030, 0.040]
    large[:, 1] += [0.070, 0.035]  # ‖Δξ‖ ≈ 65 mm
    fed, capture_error = partial_state(nominal, large, K, limit, w)
    err = xi(large) - xi(nominal)
    assert capture_error == pytest.approx(np.hypot(*err))
    gap = xi(large) - xi(fed)
    assert np.hypot(*gap) == pytest.approx((1 - K) * limit, rel=1e-12)
    assert gap @ err == pytest.approx(np.hypot(*gap) * np.hypot(*err), rel=1e-12)
    np.testing.assert_allclose(
        partial_state(nominal, large, K, math.inf, w).state, nominal + K * (large - nominal)
    )
    np.testing.assert_allclose(partial_state(nominal, large, 1.0, limit, w).state, large)


def test_converging_stop_brings_the_capture_point_back() -> None:
    """With ``convergence`` the capture stage's ξ goes to the held point (the constant CoP
    diverges from it), the state obeys the LIPM with the CoP ``ξ + (k/ω)(ξ − p)``, and a
    capture point that starts there gives the constant-CoP trajectory."""
    from steprot.plants.wholebody.stand import StopTrajectory

    w, p = 3.5, np.array([0.672, -0.011])
    start = np.array([[0.697, -0.093, 0.0], [0.08, -0.319, 0.0]])  # ξ0 = (0.670, -0.011)
    xi0 = start[:, 0] + start[:, 1] / w

    def xi(traj: StopTrajectory, t: float) -> np.ndarray:
        x = traj.state(t)
        return x[:, 0] + x[:, 1] / w

    held = StopTrajectory(start, p, p, omega=w, capture_time=1.0, glide_time=1.5)
    closed = StopTrajectory(start, p, p, omega=w, capture_time=1.0, glide_time=1.5, convergence=2.0)
    np.testing.assert_allclose(closed.state(0.0)[:, :2], start[:, :2], atol=1e-12)
    assert np.abs(xi(held, 0.99) - p).max() > 10 * np.abs(xi0 - p).max()  # diverges
    np.testing.assert_allclose(xi(closed, 0.99) - p, (xi0 - p) * math.exp(-2.0 * 0.99), atol=1e-9)
    t, h = 0.4, 1e-6  # ċ and c̈ are the derivatives of c
    dc = (closed.state(t + h)[:, 0] - closed.state(t - h)[:, 0]) / (2 * h)
    dv = (closed.state(t + h)[:, 1] - closed.state(t - h)[:, 1]) / (2 * h)
    np.testing.assert_allclose(dc, closed.state(t)[:, 1], atol=1e-7)
    np.testing.assert_allclose(dv, closed.state(t)[:, 2], atol=1e-6)
    inside = np.array([[0.68, 0.05, 0.0], [0.0, 0.0, 0.0]])
    inside[:, 1] = (p - inside[:, 0]) * w  # ξ0 = p
    a = StopTrajectory(inside, p, p, omega=w, capture_time=1.0, glide_time=1.5)
    b = StopTrajectory(inside, p, p, omega=w, capture_time=1.0, glide_time=1.5, convergence=2.0)
    for t in (0.1, 0.5, 0.9, 1.5):
        np.testing.assert_allclose(a.state(t), b.state(t), atol=1e-9)


def test_walk_all_crowds_json(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """``steprot walk --crowd all --json``: one run per crowd, their count and a summary."""
    import json

    from steprot.cli import main

    scene = (load_scenario("scenario_a").source or "").read_text()  # type: ignore[union-attr]
    scene = scene.replace("count = 25", "count = 2").replace("duration = 20.0", "duration = 0.8")
    path = tmp_path / "two.toml"
    path.write_text(scene)
    assert main(["walk", str(path), "--crowd", "all", "--workers", "1", "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["total"] == 2 and [r["crowd"] for r in out["runs"]] == [0, 1]
    assert out["passed"] == sum(r["passed"] for r in out["runs"])
    summary = out["summary"]
    assert summary["runs"] == 2 and summary["falls"] == 0
    for key in ("max_abs_yaw_deg", "infeasible_causes", "stops", "standing_s"):
        assert key in out["runs"][0]
    assert 0.0 <= summary["collision_free_share"] <= 1.0
    assert summary["median_distance_m"] == pytest.approx(
        float(np.median([r["distance_m"] for r in out["runs"]]))
    )
    assert summary["relaxed_plans"] == sum(r["relaxed_plans"] for r in out["runs"])
    assert summary["plans_without_pedestrians"] == sum(
        r["plans_without_pedestrians"] for r in out["runs"]
    )


def test_walk_summary_says_when_the_fallback_replanned() -> None:
    """The words of ``steprot walk`` count the steps that ran a fallback's relaxed plan."""
    from steprot.apps.crowds import describe_walk

    walk = {
        "duration": 20.0,
        "case": "crowd 3",
        "steps": 24,
        "distance_m": 4.1,
        "path_length_m": 4.6,
        "max_abs_yaw_deg": 60.0,
        "stops": 0,
        "standing_s": 0.0,
        "qps": 200,
        "infeasible_qps": 12,
        "infeasible_causes": {"pedestrians": 12},
        "relaxed_plans": 9,
        "plans_without_pedestrians": 0,
        "max_relaxation_m": 0.262,
        "stumble_steps": 0,
        "min_pedestrian_distance_m": 0.84,
        "pedestrian_collisions": 1,
        "passed": True,
        "fell": False,
        "foot_crossings": 0,
        "max_step_position_error_m": 0.004,
        "max_step_yaw_error_deg": 0.4,
        "event": "",
    }
    text = describe_walk(walk, safety_distance=1.0)
    assert (
        "12 of 200 QPs were infeasible (pedestrians 12; 262.0 mm from feasible at most), 9 of "
        "those steps ran" in text
    )
    assert "relaxed plan" not in describe_walk({**walk, "relaxed_plans": 0}, safety_distance=1.0)
    assert "without the pedestrians" not in text
    blind = describe_walk({**walk, "plans_without_pedestrians": 4}, safety_distance=1.0)
    assert "9 of those steps ran the fallback's relaxed plan (4 of them without the" in blind
    assert "stumble" not in text
    stumbled = describe_walk({**walk, "stumble_steps": 3}, safety_distance=1.0)
    assert "3 MPC steps started from a stumble" in stumbled

    # The batch's words sum them over the walks.
    from steprot.apps.crowds import crowd_summary, describe_batch

    run = {
        **walk,
        "plans_without_pedestrians": 4,
        "median_stops": 0,
        "cpu_realtime_factor": 12.0,
    }
    fell = {
        **run,
        "fell": True,
        "passed": False,
        "relaxed_plans": 1,
        "plans_without_pedestrians": 0,
        "stumble_steps": 5,
    }
    summary = crowd_summary([run, fell])
    assert summary["stumble_steps"] == 5
    batch = describe_batch(summary)
    assert batch.startswith("1 of 2 walks passed: 1 fall, 0 with foot crossings;")
    assert "6.0 % infeasible QPs (pedestrians 24)" in batch
    assert (
        "; 10 steps on a fallback's relaxed plan (4 without the pedestrians); 5 steps from" in batch
    )


def test_executability_sweep_runs_with_the_scenarios_navigator(capsys, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """``steprot executability`` at Δθ = 0 (feet that cannot turn) with scenario A's navigator."""
    import json

    from steprot.cli import main

    png = tmp_path / "sweep.png"
    args = ["executability", "--dtheta", "0", "--duration", "0.8", "--crowds", "1", "--json"]
    assert main([*args, "--png", str(png)]) == 0
    assert png.stat().st_size > 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["case"] for r in rows] == ["straight", "crowd 0"]
    assert all(r["dtheta_deg"] == 0 for r in rows)


def test_executability_crowds_follow_the_seed() -> None:
    """``--seed S`` sweeps the crowds of seed S, not the scenario's."""
    import argparse

    from steprot.apps.executability import _cases, _scenario, add_arguments

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["--seed", "101", "--crowds", "2"])
    scenario = _scenario(args)
    crowds = [case.crowd for label, _, case in _cases(args, scenario, 15.0) if label != "straight"]
    crowds = [c for c in crowds if c is not None]
    assert len(crowds) == 2
    for i, crowd in enumerate(crowds):
        np.testing.assert_array_equal(crowd.initial, crowd_for(scenario.crowd, 101, i).initial)
    other = crowd_for(scenario.crowd, 2018, 0).initial
    assert not np.array_equal(crowds[0].initial, other)


def test_walk_footprint_overlaps_use_the_landing_definition(walk_runner: WalkRunner) -> None:
    """The walk's footprint overlaps are the reduced runs' definition on the landed soles."""
    from steprot.geometry.footprints import landing_overlaps

    result = walk_runner.run(case(3.2, 0.3, turn=math.radians(45.0)))
    start = (0.0, 0.0, 0.0)  # the right sole, moved to the origin before walking
    poses = [start] + [tuple(s.landed_pose) for s in result.landings]
    count, deepest = landing_overlaps(
        poses, length=TALOS.sole.length, width=TALOS.sole.width, tolerance=1e-6
    )
    assert (result.extras.footprint_overlaps, result.extras.max_footprint_overlap_m) == (
        count,
        pytest.approx(deepest, abs=2e-3),
    )
    assert result.extras.footprint_overlaps == 0 and WalkSummary.of(result).passed


@pytest.mark.parametrize(
    ("name", "segments"),
    [
        ("1 m/s sideways", [Walk(4.0, (0.0, 1.0))]),
        ("1 m/s backward", [Walk(4.0, (-1.0, 0.0))]),
        ("2 m/s forward", [Walk(4.0, (2.0, 0.0))]),
        ("180° turn at 1000°/s", [Turn(math.pi, rate=math.radians(1000.0))]),
        ("walk spinning at 1000°/s", [Walk(4.0, (0.5, 0.0), turn_rate=math.radians(1000.0))]),
    ],
)
def test_no_reference_makes_talos_fall(walk_runner: WalkRunner, name: str, segments) -> None:  # type: ignore[no-untyped-def]
    """References beyond what Talos walks are limited (robots/talos/wholebody.toml)."""
    script = Script(segments)
    result = walk_runner.run(case(script.expected_duration(), 0.0, script=tuple(segments)))
    assert_clean(result)
    assert WalkSummary.of(result).passed, name
    if name.startswith("180"):
        (turn,) = result.script
        assert turn.reached and abs(abs(turn.final_heading_deg) - 180.0) <= 5.0  # type: ignore[operator]


def test_constant_reference_beyond_the_limits_does_not_fall(walk_runner: WalkRunner) -> None:
    """``steprot walk --crowd none --speed 5``: it fell at 2.7 s before the reference limits."""
    result = walk_runner.run(case(5.0, 5.0))
    assert_clean(result)
    assert WalkSummary.of(result).passed and result.distance_m > 1.0


def test_crossing_pedestrian_walk_lands_inside_the_region(walk_runner: WalkRunner) -> None:
    """One pedestrian crosses the path; navigation and MPC get round it on Talos's region."""
    from steprot.crowd import Crowd
    from steprot.geometry.region import step_region_margin

    crowd = Crowd(np.array([[2.0, -2.0]]), np.array([[0.0, 0.8]]))  # crosses at ~2.5 s
    result = walk_runner.run(case(8.0, 0.5, crowd=crowd, navigation={"name": "sampling"}))
    assert_clean(result)
    assert WalkSummary.of(result).passed and len(result.loop.close_pedestrians) == 0
    assert result.max_abs_yaw > math.radians(5.0)  # it turned to get round
    region = walk_mpc().robot.step_region
    assert region is not None
    lo, hi = region.yaw_range
    poses = [np.array([0.0, 0.0, 0.0])] + [s.landed_pose for s in result.landings]
    sides = [Side.RIGHT] + [s.side for s in result.landings]
    for k, step in enumerate(result.landings):
        stance, side = poses[k], int(sides[k])
        for pose, tolerance in ((step.planned_pose, 1e-6), (step.landed_pose, 0.02)):
            margin = step_region_margin(pose[:2], stance[:2], stance[2], side, region, inner=True)
            assert margin >= -tolerance, (k, pose, margin)
        relative = math.remainder(step.planned.yaw - stance[2], math.tau) * (
            -1.0 if side > 0 else 1.0
        )
        assert lo - 1e-6 <= relative <= hi + 1e-6
