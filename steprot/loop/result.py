"""What a run produces, whatever the plant: how it ended, the feet it landed, the loop's tallies.

:class:`RunResult` is the one result of :func:`steprot.loop.run`: the fields every plant
shares (the outcome, the landings, QP counts and timings, pedestrian distances, the CoM path,
a script's report) and, in :attr:`RunResult.extras`, what only that plant measures (the
reduced model's exact trajectory, the whole body's checks). :class:`LoopResult` is what the
loop itself counts; :class:`Landing` is a foot that became the support, planned against
landed, for every plant.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

from steprot.crowd.metrics import NO_CROWD, SocialMetrics
from steprot.geometry.constraints import Side
from steprot.geometry.rotation import wrap_angle
from steprot.loop.script import SegmentReport
from steprot.mpc.plan import Footstep


@dataclass(frozen=True)
class Event:
    """Something that happened to the robot: a failure, a fall, a collision.

    Attributes:
        kind: ``"failure"`` (an executed sample violates a true constraint), ``"fell"``,
            ``"ik_failed"``, ``"collision"`` (the CoM within ``D`` of a pedestrian).
        time: When it happened [s].
        message: What happened, in words, starting with the time.
        terminal: The plant cannot go on (a fall): the loop ends whatever it was told.
    """

    kind: str
    time: float
    message: str
    terminal: bool = False


class Outcome(str, enum.Enum):
    """How a run ended.

    ``collision`` and ``failure`` end a reduced run (the paper's outcomes); a whole-body walk
    counts collisions and ends only at a fall or an IK failure.
    """

    COMPLETED = "completed"
    COLLISION = "collision"
    FAILURE = "failure"
    FELL = "fell"
    IK_FAILED = "ik_failed"


@dataclass(frozen=True)
class Landing:
    """A footstep that became the support.

    Attributes:
        time: The step boundary [s].
        planned: The plan's footstep (its ``interval`` the rotation interval it was chosen
            in, eq. 19).
        landed: The footstep as it landed (the plant's: the reduced model lands the plan
            exactly, the whole body reports the measured sole).
        previous: The support foot before it.
    """

    time: float
    planned: Footstep
    landed: Footstep
    previous: Footstep

    @property
    def side(self) -> Side:
        """Which foot landed."""
        return self.landed.side

    @property
    def yaw_change(self) -> float:
        """Landed yaw minus the previous support's, wrapped [rad]."""
        return float(wrap_angle(self.landed.yaw - self.previous.yaw))

    @property
    def planned_pose(self) -> np.ndarray:
        """(3,) planned sole centre and yaw (x, y, yaw) [m, m, rad]."""
        return np.array([*self.planned.position, self.planned.yaw])

    @property
    def landed_pose(self) -> np.ndarray:
        """(3,) landed sole centre and yaw (x, y, yaw) [m, m, rad]."""
        return np.array([*self.landed.position, self.landed.yaw])

    @property
    def position_error(self) -> float:
        """Horizontal distance between the landed and the planned sole centres [m]."""
        return float(np.linalg.norm(self.landed_pose[:2] - self.planned_pose[:2]))

    @property
    def yaw_error(self) -> float:
        """Absolute landed minus planned yaw, wrapped [rad]."""
        return abs(float(wrap_angle(self.landed.yaw - self.planned.yaw)))


@dataclass(frozen=True)
class LoopResult:
    """What the loop counted.

    Attributes:
        ticks: MPC periods executed.
        end_time: End of the last executed period [s].
        last_tick_time: Start of the last executed period [s].
        event: The first event (failure, fall, collision), or ``None``.
        stopped_by: The event that ended the loop early, or ``None``.
        n_qps: QPs solved (every Newton iterate).
        n_infeasible: QPs without a solution.
        iteration_times: (n_qps,) build + solve time of every QP [s].
        plan_violations: (ticks,) largest true-constraint violation of each plan [m] (NaN
            when infeasible).
        min_pedestrian_distance: Smallest CoM-to-pedestrian distance at the end of a
            period [m] (inf without pedestrians).
        close_pedestrians: Pedestrians that came within the safety distance ``D``.
        com_path: (ticks + 1, 2) CoM at the start and at the end of every period [m].
        landings: The feet that landed, in order.
        on_fallback_at_end: An older plan was being executed at the end (the last QPs were
            infeasible): a collision then was previewed.
        infeasible_causes: Constraint family → infeasible QPs whose least relaxation relaxed
            it (:mod:`steprot.mpc.diagnosis`), most frequent first.
        initial_support: The support foot the plant started on.
        relaxed_plans: MPC steps that executed a relaxed plan (soft pedestrian half-planes,
            the reduced safety distance, or no pedestrian at all).
        plans_without_pedestrians: Those of them that kept no distance from the crowd
            (``last_resort = "no_pedestrians"``).
        max_relaxation: How far from feasible the worst infeasible MPC step was: the
            largest sum of its QP's least relaxation [m]
            (:func:`~steprot.mpc.diagnosis.total_relaxation`; 0 when every QP was feasible
            or none was diagnosed).
        early_touchdowns: MPC steps whose plan cut the current step short
            (:attr:`~steprot.mpc.plan.Plan.cut`).
        social: The walk's social-navigation figures (body contact, personal space,
            prediction error, pedestrian detour; :mod:`steprot.crowd.metrics`).
    """

    ticks: int
    end_time: float
    last_tick_time: float
    event: Event | None
    stopped_by: Event | None
    n_qps: int
    n_infeasible: int
    iteration_times: np.ndarray
    plan_violations: np.ndarray
    min_pedestrian_distance: float
    close_pedestrians: frozenset[int]
    com_path: np.ndarray
    landings: tuple[Landing, ...]
    on_fallback_at_end: bool
    infeasible_causes: dict[str, int] = field(default_factory=dict)
    initial_support: Footstep | None = None
    relaxed_plans: int = 0
    plans_without_pedestrians: int = 0
    max_relaxation: float = 0.0
    early_touchdowns: int = 0
    social: SocialMetrics = NO_CROWD

    @property
    def max_abs_yaw(self) -> float:
        """Largest |yaw| of a landed foot relative to the initial support's [rad]."""
        start = 0.0 if self.initial_support is None else self.initial_support.yaw
        return max(
            (abs(float(wrap_angle(g.landed.yaw - start))) for g in self.landings), default=0.0
        )


ExtrasT = TypeVar("ExtrasT")


@dataclass(frozen=True)
class RunResult(Generic[ExtrasT]):
    """One run of :func:`steprot.loop.run`: its outcome, the loop's tallies, the plant's extras.

    Attributes:
        outcome: How it ended.
        event: What decided the outcome, in words (empty when completed).
        loop: What the loop counted (QPs, landings, pedestrian distances, the CoM path).
        extras: What only this plant measures (e.g.
            :class:`~steprot.plants.reduced.ReducedExtras`,
            :class:`~steprot.plants.wholebody.result.WholeBodyExtras`).
        script: How each segment went, when the reference was a
            :class:`~steprot.loop.script.Script` (empty otherwise).
        wall_time: Wall time of the run, the plant's start included [s].
        cpu_time: Process CPU time of it [s].
    """

    outcome: Outcome
    event: str
    loop: LoopResult
    extras: ExtrasT
    script: tuple[SegmentReport, ...] = ()
    wall_time: float = math.nan
    cpu_time: float = math.nan

    @property
    def end_time(self) -> float:
        """End of the last executed MPC period [s]."""
        return self.loop.end_time

    @property
    def duration(self) -> float:
        """Time walked [s]: the period a fall or an IK failure happened in is not counted."""
        return self.loop.end_time if self.loop.stopped_by is None else self.loop.last_tick_time

    @property
    def landings(self) -> tuple[Landing, ...]:
        """The feet that landed, in order (the initial support excluded)."""
        return self.loop.landings

    @property
    def footsteps(self) -> tuple[Footstep, ...]:
        """Every foot stood on: the initial support, then each landed foot."""
        start = () if self.loop.initial_support is None else (self.loop.initial_support,)
        return start + tuple(g.landed for g in self.loop.landings)

    @property
    def n_qps(self) -> int:
        """QPs solved (every Newton iterate)."""
        return self.loop.n_qps

    @property
    def n_infeasible(self) -> int:
        """QPs without a solution."""
        return self.loop.n_infeasible

    @property
    def infeasible_rate(self) -> float:
        """Infeasible QPs over all QPs (0 without any QP)."""
        return self.n_infeasible / self.n_qps if self.n_qps else 0.0

    @property
    def infeasible_causes(self) -> dict[str, int]:
        """Constraint family → infeasible QPs whose least relaxation relaxed it."""
        return self.loop.infeasible_causes

    @property
    def iteration_times(self) -> np.ndarray:
        """(n_qps,) build + solve time of every QP [s]."""
        return self.loop.iteration_times

    @property
    def plan_violations(self) -> np.ndarray:
        """(ticks,) largest true-constraint violation of each plan [m] (NaN: infeasible)."""
        return self.loop.plan_violations

    @property
    def min_pedestrian_distance(self) -> float:
        """Smallest CoM-to-pedestrian distance at the end of a period [m] (inf: none)."""
        return self.loop.min_pedestrian_distance

    @property
    def fallback_at_end(self) -> bool:
        """An older plan was being executed at the end: a collision then was previewed."""
        return self.loop.on_fallback_at_end

    @property
    def max_abs_yaw(self) -> float:
        """Largest |yaw| of a landed foot relative to the initial support's [rad]."""
        return self.loop.max_abs_yaw

    @property
    def com_path(self) -> np.ndarray:
        """(ticks + 1, 2) CoM at the start and at the end of every period [m]."""
        return self.loop.com_path

    @property
    def distance_m(self) -> float:
        """Straight-line distance of the CoM from start to end [m]."""
        path = self.loop.com_path
        return float(np.linalg.norm(path[-1] - path[0]))

    @property
    def path_length_m(self) -> float:
        """Length of the CoM path, sampled every MPC period [m]."""
        path = self.loop.com_path
        return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))

    @property
    def max_step_position_error(self) -> float:
        """Largest landed-minus-planned sole centre distance of a landing [m] (0: none)."""
        return max((g.position_error for g in self.loop.landings), default=0.0)

    @property
    def max_step_yaw_error(self) -> float:
        """Largest landed-minus-planned yaw error of a landing [rad] (0: none)."""
        return max((g.yaw_error for g in self.loop.landings), default=0.0)

    @property
    def max_yaw_change(self) -> float:
        """Largest yaw change between consecutive supports, as landed [rad]."""
        return max((abs(g.yaw_change) for g in self.loop.landings), default=0.0)

    @property
    def goals_reached(self) -> bool:
        """Every ``goto`` of the script reached within its tolerance (true unscripted)."""
        return all(s.reached for s in self.script if s.kind == "goto")

    @property
    def goal(self) -> tuple[float, float] | None:
        """The last ``goto``'s target: the walk's goal [m] (``None``: a walk without one)."""
        targets = [s.target for s in self.script if s.target is not None]
        return targets[-1] if targets else None

    @property
    def time_to_goal_s(self) -> float | None:
        """When the goal was reached [s] (``None``: no goal, or not reached)."""
        gotos = [s for s in self.script if s.target is not None]
        if not gotos or not all(s.reached for s in gotos):
            return None
        return gotos[-1].end_s

    @property
    def success(self) -> bool:
        """CrowdNav's success: completed (the goal reached when there is one), no contact.

        A run that completed did not fall or fail; without a goal, completing its duration
        is the task.
        """
        completed = self.outcome is Outcome.COMPLETED and not self.loop.social.contact
        return completed and (self.goal is None or self.time_to_goal_s is not None)

    @property
    def timeout(self) -> bool:
        """The goal not reached by the run's end, with no fall, failure or contact."""
        completed = self.outcome is Outcome.COMPLETED and not self.loop.social.contact
        return completed and self.goal is not None and self.time_to_goal_s is None

    @property
    def path_length_ratio(self) -> float | None:
        """CoM path length over the straight lines from the start through each goto's target.

        ``None``: no goal, or not reached (one goto: start to goal, CrowdNav's ratio).
        """
        if self.time_to_goal_s is None:
            return None
        corners = [self.loop.com_path[0][:2]] + [
            np.asarray(s.target) for s in self.script if s.target is not None
        ]
        legs = zip(corners[:-1], corners[1:], strict=True)
        straight = float(sum(np.hypot(*(b - a)) for a, b in legs))
        return self.path_length_m / straight if straight > 0.0 else None


def outcome_of(loop: LoopResult, *, events_are_outcomes: bool) -> tuple[Outcome, str]:
    """How a run ended, from what the loop counted.

    Args:
        loop: The loop's tallies.
        events_are_outcomes: The first event decides the outcome even when the run went on
            (the reduced model: a failure or a collision is the run's outcome); otherwise
            only the event that ended the run does (the whole body: a fall, an IK failure).

    Returns:
        The outcome and its event's message (empty when completed).
    """
    decisive = loop.stopped_by
    if decisive is None and events_are_outcomes:
        decisive = loop.event
    if decisive is None:
        return Outcome.COMPLETED, ""
    return Outcome(decisive.kind), decisive.message
