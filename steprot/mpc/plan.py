"""Results of one MPC step: the plan, its footsteps and a report per Newton iterate."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from steprot.geometry.constraints import Side


class QPStatus(str, enum.Enum):
    """Outcome of one QP solve."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    FAILED = "failed"  # the solver stopped for another reason (numerical trouble, limit)


@dataclass(frozen=True)
class Footstep:
    """A footstep on the ground.

    Attributes:
        position: Foot centre ``s_j`` in the world [m], shape (2,).
        yaw: Foot yaw ``θ_j`` [rad].
        side: Which foot.
        interval: Rotation interval ``(θ_lo, θ_hi)`` the yaw was chosen in [rad], eq. (19);
            both ends equal the yaw for a fixed foot.
        start_sample: Horizon sample at which the foot becomes the support (``<= 0`` for the
            current support foot).
    """

    position: np.ndarray
    yaw: float
    side: Side
    interval: tuple[float, float]
    start_sample: int = 0

    @property
    def fixed(self) -> bool:
        """Whether the foot is on the ground already (the current support)."""
        return self.start_sample <= 0


@dataclass(frozen=True)
class Violations:
    """Largest violation of each original nonlinear constraint by a plan [m] (0 if none).

    Attributes:
        cop: CoP outside the rotated foot, eq. (6).
        com: CoM outside the rotated kinematic box, eq. (10).
        crossing: Leg-crossing half-plane, eq. (2).
        capture: Terminal capture point outside the rotated last foot, eq. (15).
        step: Step box (the robot's step limits, when set).
    """

    cop: float
    com: float
    crossing: float
    capture: float
    step: float = 0.0

    @property
    def max(self) -> float:
        """The largest of them."""
        return max(self.cop, self.com, self.crossing, self.capture, self.step)


@dataclass(frozen=True)
class IterateReport:
    """What happened in one Newton iteration.

    Attributes:
        status: QP outcome.
        build_time: Time to build the QP [s].
        solve_time: Time spent in the solver [s].
        n_constraints: Number of inequality rows.
        violations: True nonlinear constraint violations of the iterate (``None`` when the QP
            gave no solution).
        relaxation: For an infeasible QP, its least relaxation (:mod:`steprot.mpc.diagnosis`):
            ``(family, amount)`` pairs, largest first, the amount in [m] ([rad] for
            ``"intervals"``); empty otherwise or when not diagnosed.
        diagnosis_time: Time spent diagnosing it [s] (not part of ``build_time``).
    """

    status: QPStatus
    build_time: float
    solve_time: float
    n_constraints: int
    violations: Violations | None
    relaxation: tuple[tuple[str, float], ...] = ()
    diagnosis_time: float = 0.0

    @property
    def causes(self) -> tuple[str, ...]:
        """The families of :attr:`relaxation`, largest first: why the QP was infeasible."""
        return tuple(name for name, _ in self.relaxation)

    @property
    def max_violation(self) -> float:
        """Largest violation of the original constraints [m]; NaN without a solution."""
        return float("nan") if self.violations is None else self.violations.max


@dataclass(frozen=True)
class Plan:
    """The MPC's answer at one control instant.

    Attributes:
        time: Time of the initial state [s].
        phase: Samples elapsed in the current support phase.
        states: CoM states over the horizon, shape (N + 1, 2, 3): sample 0 is the initial
            state; per axis position [m], velocity [m/s], acceleration [m/s^2].
        cop: CoP at samples 0..N [m], shape (N + 1, 2).
        jerk: Jerks to apply [m/s^3], shape (N, 2); ``jerk[0]`` is executed first.
        footsteps: Current support foot followed by the J free steps.
        sample_step: Footstep index under samples 1..N, shape (N,).
        iterates: One report per Newton iteration that ran.
        feasible: Whether at least one iterate gave a solution. When False, ``jerk`` and
            ``footsteps`` are the warm start and must not be executed, unless ``relaxed``.
        relaxed: No QP was feasible, and the plan is a fallback's (every balance constraint
            kept): the last QP with its pedestrian half-planes soft (``"soft_pedestrians"``)
            or the step's QPs with a smaller safety distance, the largest of
            :meth:`~steprot.mpc.settings.MPCSettings.fallback_distances` with a plan
            (``"reduced_distance"``), or, when that had none either, the step's QPs without
            the pedestrian half-planes (``last_resort = "no_pedestrians"``); see
            :class:`~steprot.mpc.settings.MPCSettings`.
        without_pedestrians: The plan is that last resort's: it keeps no distance from the
            crowd (``relaxed`` is True too).
        cut: Samples the current step was cut by (``early_touchdown``): the plan was made at
            a ``phase`` this much later than the step's clock, every balance and footstep
            constraint kept; 0: at the step's own time.
    """

    time: float
    phase: int
    states: np.ndarray
    cop: np.ndarray
    jerk: np.ndarray
    footsteps: tuple[Footstep, ...]
    sample_step: np.ndarray
    iterates: tuple[IterateReport, ...]
    feasible: bool
    relaxed: bool = False
    without_pedestrians: bool = False
    cut: int = 0

    @property
    def executable(self) -> bool:
        """Whether the robot may execute this plan (feasible, or relaxed)."""
        return self.feasible or self.relaxed

    @property
    def com(self) -> np.ndarray:
        """CoM positions at samples 0..N [m], shape (N + 1, 2)."""
        return self.states[:, :, 0]

    @property
    def com_velocity(self) -> np.ndarray:
        """CoM velocities at samples 0..N [m/s], shape (N + 1, 2)."""
        return self.states[:, :, 1]

    @property
    def max_violation(self) -> float:
        """Largest violation of the original constraints by the returned iterate [m]."""
        for report in reversed(self.iterates):
            if report.violations is not None:
                return report.violations.max
        return float("nan")

    @property
    def causes(self) -> tuple[str, ...]:
        """Why the last iterate's QP was infeasible (its families, largest first), or ``()``."""
        return self.iterates[-1].causes if self.iterates else ()

    @property
    def relaxation(self) -> dict[str, float]:
        """The last iterate's least relaxation, family → amount, largest first.

        Amounts in [m], [rad] for ``"intervals"``; empty when its QP was feasible or not
        diagnosed.
        """
        return dict(self.iterates[-1].relaxation) if self.iterates else {}

    @property
    def build_time(self) -> float:
        """Total QP build time over the iterates [s]."""
        return sum(r.build_time for r in self.iterates)

    @property
    def solve_time(self) -> float:
        """Total solver time over the iterates [s]."""
        return sum(r.solve_time for r in self.iterates)
