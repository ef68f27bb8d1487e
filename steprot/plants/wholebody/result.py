"""What a whole-body walk produces: the walk's checks, and the summary ``--json`` prints.

A walk's result is the loop's :class:`~steprot.loop.RunResult` with
:class:`WholeBodyExtras` (what only the whole body measures: falls, crossings, joint
margins, saturation, the walk's counts); :class:`WalkSummary` is every figure of
``steprot walk`` in one flat, JSON-ready record (:meth:`WalkSummary.to_json`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from steprot.geometry.footprints import landing_overlaps
from steprot.loop import LoopResult, Outcome, RunResult
from steprot.plants.reduced import VIOLATION_TOLERANCE
from steprot.plants.wholebody.checks import Monitor
from steprot.plants.wholebody.settings import CheckThresholds
from steprot.resources import DEFAULT_ROBOT


@dataclass(frozen=True)
class WalkCounts:
    """The counts of one walk (:class:`~steprot.plants.wholebody.counters.WalkCounters`).

    Attributes:
        stops: Times the robot stopped on both feet.
        standing_s: Time spent standing in those stops [s].
        steps_out: Steps taken out of a stand, pushed off the feet
            (:attr:`~steprot.plants.wholebody.settings.StopSettings.step_out`).
        stumble_steps: MPC steps that started beyond ``state_feedback_limit``.
        max_capture_point_error_m: The largest capture-point error an MPC step started
            from [m].
        ik_solve_ms: Mean IK solve time [ms] (NaN: none).
    """

    stops: int = 0
    standing_s: float = 0.0
    steps_out: int = 0
    stumble_steps: int = 0
    max_capture_point_error_m: float = 0.0
    ik_solve_ms: float = float("nan")


@dataclass(frozen=True)
class WholeBodyExtras:
    """The whole body's figures of a walk (:attr:`steprot.loop.RunResult.extras`).

    Attributes:
        fell: The robot fell (CoM low or a non-foot geom on the floor).
        foot_crossings: Crossing events: sole contact, footprint overlap or wrong side.
        foot_contacts: Sole-to-sole contact events (MuJoCo).
        planar_overlaps: Events of the two soles' footprints overlapping in the ground plane,
            checked at every IK step (the swing foot passing over the other included).
        footprint_overlaps: Landings whose real sole, as landed, intersects the previous
            foot's (:func:`steprot.geometry.footprints.landing_overlaps`, the reduced runs'
            definition).
        max_footprint_overlap_m: The deepest such intersection [m].
        wrong_side: Events of a foot on the wrong side of the other.
        min_foot_gap_m: Smallest footprint gap between the soles over the walk [m].
        tightest_joint: Joint that came closest to a position limit.
        joint_margin_rad: Its smallest margin [rad].
        saturation: Actuator name -> share of IK steps at the force limit (only > 0).
        leg_joint_margins: Leg joint name -> smallest margin to a position limit [rad].
        step_position_tolerance: Tolerance the landed steps are judged with [m].
        step_yaw_tolerance: Yaw tolerance [rad].
        counts: Stops, standing time, stumbles, IK time
            (:class:`~steprot.plants.wholebody.counters.WalkCounters`).
        settle_s: Settling time before walking [s].
        disturbances: What the walk ran with: the pushes applied (times, Δv, impulse), the
            random pushes' settings, the simulated mass and the model error (JSON-ready;
            ``steprot walk --json``'s ``disturbances``).
        robot: The robot folder that walked (``--robot``).
    """

    fell: bool
    foot_crossings: int
    foot_contacts: int
    planar_overlaps: int
    footprint_overlaps: int
    max_footprint_overlap_m: float
    wrong_side: int
    min_foot_gap_m: float
    tightest_joint: str
    joint_margin_rad: float
    saturation: dict[str, float] = field(default_factory=dict)
    leg_joint_margins: dict[str, float] = field(default_factory=dict)
    step_position_tolerance: float = 0.02
    step_yaw_tolerance: float = math.radians(2.0)
    counts: WalkCounts = field(default_factory=WalkCounts)
    settle_s: float = 0.0
    disturbances: dict[str, Any] = field(default_factory=dict)
    robot: str = DEFAULT_ROBOT

    @classmethod
    def of(cls, loop: LoopResult, monitor: Monitor, checks: CheckThresholds) -> WholeBodyExtras:
        """The figures of a walk: its monitor's checks and its landings' overlaps."""
        start = loop.initial_support
        feet = [] if start is None else [(*start.position, start.yaw)]
        feet += [(*g.landed.position, g.landed.yaw) for g in loop.landings]
        overlaps, deepest = landing_overlaps(
            feet,
            length=monitor.sole.length,
            width=monitor.sole.width,
            tolerance=VIOLATION_TOLERANCE,
        )
        joint, margin = monitor.tightest_joint()
        return cls(
            fell=monitor.fell,
            foot_crossings=monitor.foot_crossings,
            foot_contacts=monitor.sole_contact.count,
            planar_overlaps=monitor.overlap.count,
            footprint_overlaps=overlaps,
            max_footprint_overlap_m=deepest,
            wrong_side=monitor.wrong_side.count,
            min_foot_gap_m=float(monitor.min_gap),
            tightest_joint=joint,
            joint_margin_rad=margin,
            saturation=monitor.saturation(),
            leg_joint_margins=monitor.leg_margins(),
            step_position_tolerance=checks.step_position_tolerance,
            step_yaw_tolerance=checks.step_yaw_tolerance,
        )


WalkResult = RunResult[WholeBodyExtras]
"""A whole-body walk: the loop's result with the whole body's extras."""


@dataclass(frozen=True)
class WalkSummary:
    """Every figure of a whole-body walk, flat: what ``steprot walk --json`` prints.

    Lengths in metres, angles in degrees where the name says ``_deg``, times in ms where it
    says ``_ms``. :meth:`of` computes it from a :data:`WalkResult`; the fields not
    documented here are :class:`WholeBodyExtras`' and
    :class:`WalkCounts`' of the same name.

    Attributes:
        event: What ended the walk early (fall, IK failure), empty when completed.
        duration: Walked time [s].
        distance_m: Straight-line distance of the CoM from start to end [m].
        path_length_m: Length of the CoM path, sampled every MPC step [m].
        pedestrian_collisions: Pedestrians whose distance to the CoM fell below the MPC's
            safety distance ``D`` (the paper's collision).
        min_pedestrian_distance_m: Smallest CoM-to-pedestrian distance [m] (inf: none).
        infeasible_qps: MPC QPs without a solution.
        qps: All MPC QPs.
        mpc_iteration_ms: Mean and max MPC iteration time (build + solve) [ms].
        realtime_factor: Simulated time (settling included) over wall time.
        cpu_realtime_factor: Simulated time over the CPU time of this process.
        infeasible_causes: Constraint family → infeasible QPs whose least relaxation relaxed
            it (:mod:`steprot.mpc.diagnosis`), most frequent first.
        relaxed_plans: MPC steps that executed a relaxed plan.
        plans_without_pedestrians: Those of them that kept no distance from the crowd.
        max_relaxation_m: How far from feasible the worst infeasible MPC step was [m].
        early_touchdowns: MPC steps that cut the current step short
            (:attr:`~steprot.mpc.settings.MPCSettings.early_touchdown`).
        outcome: ``completed``, ``fell`` or ``ik_failed``.
        passed: No fall, crossing or IK failure; landed steps within tolerance; gotos
            reached.
        steps: Landed steps (the initial support excluded).
        max_yaw_change_deg: Largest measured yaw change between consecutive supports.
        max_step_position_error_m: Largest landed-step position error [m].
        max_step_yaw_error_deg: Largest landed-step yaw error.
        joint_margin_deg: ``tightest_joint``'s smallest margin to a position limit.
        max_abs_yaw_deg: Largest |yaw| of a landed foot relative to the start heading.
        step_yaw_tolerance_deg: The landings' yaw tolerance.
        crowd_model: How the pedestrians moved (``""``: no crowd).
        robot_visible: Whether they reacted to the robot.
        success: CrowdNav's success: the goal reached (a walk without one: its whole
            duration walked), no fall, no body contact.
        contact: Some pedestrian's body overlapped the robot's by more than 1 mm.
        timeout: The goal not reached before the walk's end, without a fall or contact.
        time_to_goal_s: When the goal was reached [s] (``None``: no goal or not reached).
        path_length_ratio: CoM path over the straight line to the goal (``None`` likewise).
        contact_pedestrians: Pedestrians in body contact.
        min_body_gap_m: Smallest robot-body to pedestrian-body distance [m].
        personal_space_s: Time a pedestrian's body was within 0.5 m of the robot's [s].
        prediction_error_median_m: The controller's 1 s constant-velocity prediction's
            error, median over periods and pedestrians in view [m].
        prediction_error_p95_m: Its 95th percentile [m].
        pedestrian_detour_m: The pedestrians' mean extra path for the robot [m].
        crowd_cpu_share: CPU time stepping the crowd model over the walk's CPU time.
        script: How each segment of a scripted walk went (empty: not scripted).
        disturbances: :attr:`WholeBodyExtras.disturbances`: ``pushes`` (each ``at_s``,
            ``dv``, ``duration_s``, ``impulse_ns``), ``random_pushes``, ``mass_kg``,
            ``model_error``.
    """

    event: str
    duration: float
    distance_m: float
    path_length_m: float
    fell: bool
    foot_crossings: int
    foot_contacts: int
    planar_overlaps: int
    footprint_overlaps: int
    max_footprint_overlap_m: float
    wrong_side: int
    min_foot_gap_m: float
    pedestrian_collisions: int
    min_pedestrian_distance_m: float
    infeasible_qps: int
    qps: int
    tightest_joint: str
    saturation: dict[str, float]
    leg_joint_margins: dict[str, float]
    mpc_iteration_ms: list[float]
    ik_solve_ms: float
    realtime_factor: float
    cpu_realtime_factor: float
    step_position_tolerance: float
    infeasible_causes: dict[str, int]
    relaxed_plans: int
    plans_without_pedestrians: int
    max_relaxation_m: float
    early_touchdowns: int
    stumble_steps: int
    max_capture_point_error_m: float
    stops: int
    steps_out: int
    standing_s: float
    outcome: str
    passed: bool
    steps: int
    max_yaw_change_deg: float
    max_step_position_error_m: float
    max_step_yaw_error_deg: float
    joint_margin_deg: float
    max_abs_yaw_deg: float
    step_yaw_tolerance_deg: float
    crowd_model: str = ""
    robot_visible: bool = False
    success: bool = False
    contact: bool = False
    timeout: bool = False
    time_to_goal_s: float | None = None
    path_length_ratio: float | None = None
    contact_pedestrians: int = 0
    min_body_gap_m: float = math.inf
    personal_space_s: float = 0.0
    prediction_error_median_m: float = math.nan
    prediction_error_p95_m: float = math.nan
    pedestrian_detour_m: float = 0.0
    crowd_cpu_share: float = 0.0
    script: tuple[dict[str, Any], ...] = ()
    disturbances: dict[str, Any] = field(default_factory=dict)
    robot: str = DEFAULT_ROBOT

    @classmethod
    def of(cls, result: WalkResult) -> WalkSummary:
        """The summary of a walk."""
        x, loop, counts = result.extras, result.loop, result.extras.counts
        iter_ms = 1e3 * loop.iteration_times
        position_error, yaw_error = result.max_step_position_error, result.max_step_yaw_error
        passed = (
            result.outcome is Outcome.COMPLETED
            and not x.fell
            and x.foot_crossings == 0
            and position_error <= x.step_position_tolerance
            and yaw_error <= x.step_yaw_tolerance
            and result.goals_reached
        )
        walked = result.duration
        social = loop.social
        return cls(
            event=result.event,
            duration=walked,
            distance_m=result.distance_m,
            path_length_m=result.path_length_m,
            fell=x.fell,
            foot_crossings=x.foot_crossings,
            foot_contacts=x.foot_contacts,
            planar_overlaps=x.planar_overlaps,
            footprint_overlaps=x.footprint_overlaps,
            max_footprint_overlap_m=x.max_footprint_overlap_m,
            wrong_side=x.wrong_side,
            min_foot_gap_m=x.min_foot_gap_m,
            pedestrian_collisions=len(loop.close_pedestrians),
            min_pedestrian_distance_m=loop.min_pedestrian_distance,
            infeasible_qps=loop.n_infeasible,
            qps=loop.n_qps,
            tightest_joint=x.tightest_joint,
            saturation=dict(x.saturation),
            leg_joint_margins=dict(x.leg_joint_margins),
            mpc_iteration_ms=[
                float(np.mean(iter_ms)) if iter_ms.size else math.nan,
                float(np.max(iter_ms)) if iter_ms.size else math.nan,
            ],
            ik_solve_ms=counts.ik_solve_ms,
            realtime_factor=(walked + x.settle_s) / result.wall_time,
            cpu_realtime_factor=(walked + x.settle_s) / result.cpu_time,
            step_position_tolerance=x.step_position_tolerance,
            infeasible_causes=dict(loop.infeasible_causes),
            relaxed_plans=loop.relaxed_plans,
            plans_without_pedestrians=loop.plans_without_pedestrians,
            max_relaxation_m=loop.max_relaxation,
            early_touchdowns=loop.early_touchdowns,
            stumble_steps=counts.stumble_steps,
            max_capture_point_error_m=counts.max_capture_point_error_m,
            stops=counts.stops,
            steps_out=counts.steps_out,
            standing_s=counts.standing_s,
            outcome=result.outcome.value,
            passed=passed,
            steps=len(loop.landings),
            max_yaw_change_deg=math.degrees(result.max_yaw_change),
            max_step_position_error_m=position_error,
            max_step_yaw_error_deg=math.degrees(yaw_error),
            joint_margin_deg=math.degrees(x.joint_margin_rad),
            max_abs_yaw_deg=math.degrees(loop.max_abs_yaw),
            step_yaw_tolerance_deg=math.degrees(x.step_yaw_tolerance),
            crowd_model=social.crowd_model,
            robot_visible=social.robot_visible,
            success=result.success,
            contact=social.contact,
            timeout=result.timeout,
            time_to_goal_s=result.time_to_goal_s,
            path_length_ratio=result.path_length_ratio,
            contact_pedestrians=social.contact_pedestrians,
            min_body_gap_m=social.min_body_gap_m,
            personal_space_s=social.personal_space_s,
            prediction_error_median_m=social.prediction_error_median_m,
            prediction_error_p95_m=social.prediction_error_p95_m,
            pedestrian_detour_m=social.pedestrian_detour_m,
            crowd_cpu_share=social.crowd_cpu_s / result.cpu_time if result.cpu_time else 0.0,
            script=tuple(segment.to_json() for segment in result.script),
            disturbances=dict(x.disturbances),
            robot=x.robot,
        )

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``steprot walk --json`` (``script`` only for a scripted walk)."""
        d = asdict(self)
        if self.script:
            d["script"] = list(self.script)
        else:
            del d["script"]
        return d
