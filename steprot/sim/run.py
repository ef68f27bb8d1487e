"""What a reduced closed-loop run returns: its outcome, the steps stood on, the trajectory."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from steprot.geometry.constraints import Side


class Outcome(str, enum.Enum):
    """How a reduced run ended."""

    COMPLETED = "completed"
    COLLISION = "collision"
    FAILURE = "failure"


@dataclass(frozen=True)
class ExecutedStep:
    """A footstep the robot stood on.

    Attributes:
        position: (2,) foot centre [m].
        yaw: [rad].
        side: Which foot.
        start_time: When it became the support [s].
    """

    position: np.ndarray
    yaw: float
    side: Side
    start_time: float


@dataclass(frozen=True)
class ReducedRun:
    """Result and trajectory of a reduced closed-loop run.

    Attributes:
        outcome: How it ended.
        end_time: Time of the last executed sample [s].
        times: (T + 1,) sample times [s].
        states: (T + 1, 2, 3) executed CoM states.
        cop: (T + 1, 2) executed CoP [m].
        support: (T + 1,) index into ``steps`` of the support foot at each sample.
        steps: Footsteps stood on, in order.
        pedestrians: (T + 1, K, 2) pedestrian positions [m].
        n_qps: QPs solved (every Newton iteration counts).
        n_infeasible: QPs that had no solution.
        max_violation: Largest true-constraint violation of the executed motion [m].
        min_pedestrian_distance: Smallest CoM-to-pedestrian distance [m] (inf without any).
        iteration_times: Build + solve time of every QP [s].
        plan_violations: Largest true-constraint violation of each MPC step's plan [m]
            (NaN when infeasible): what the SQP's linearisation leaves behind.
        event: Description of the failure or collision, empty when completed.
        fallback_at_end: Whether the robot was executing a fallback plan (the last QPs were
            infeasible) or resting at the last sample: a collision then was previewed.
        infeasible_causes: Constraint family → infeasible QPs whose least relaxation relaxed
            it, most frequent first.
        max_abs_yaw: Largest |yaw| of a landed foot relative to the initial one's [rad].
    """

    outcome: Outcome
    end_time: float
    times: np.ndarray
    states: np.ndarray
    cop: np.ndarray
    support: np.ndarray
    steps: tuple[ExecutedStep, ...]
    pedestrians: np.ndarray
    n_qps: int
    n_infeasible: int
    max_violation: float
    min_pedestrian_distance: float
    iteration_times: np.ndarray
    plan_violations: np.ndarray
    event: str = ""
    fallback_at_end: bool = False
    infeasible_causes: dict[str, int] = field(default_factory=dict)
    max_abs_yaw: float = 0.0

    @property
    def com(self) -> np.ndarray:
        """(T + 1, 2) executed CoM [m]."""
        return self.states[:, :, 0]

    @property
    def infeasible_rate(self) -> float:
        """Infeasible QPs over all QPs."""
        return self.n_infeasible / self.n_qps if self.n_qps else 0.0
