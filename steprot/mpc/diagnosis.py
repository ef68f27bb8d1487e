"""Why a walking QP is infeasible: which constraint families conflict, and by how much.

A family is a key of :attr:`QP.rows` (``"cop"``, ``"com"``, ``"capture"``, ``"crossing"``,
``"step"``, ``"pedestrians"``) or a source of the variable bounds, :attr:`QP.bounds`
(``"intervals"``, the yaw intervals (19); ``"first_step"``, the step lock or retarget box).
:func:`diagnose` answers two questions, because either alone misleads:

- **The least relaxation** (:attr:`Diagnosis.relaxed`). The elastic (phase-1) problem gives
  each family ``f`` one slack ``s_f >= 0``, relaxes every row of ``f`` by it,
  ``lower - s_f <= A_f z <= upper + s_f``, and minimises ``Σ_f s_f``: the families with
  ``s_f > 0`` and their amounts. One slack per family, not per row, so that the sum weighs
  families rather than row counts: eighteen pedestrian rows 1 cm short count as 1 cm, like
  one step box 1 cm short. The rows are all in metres, so the sum is too; a yaw bound [rad]
  moves by ``s_f / ℓ``, the lever ``ℓ`` [m/rad] being where a yaw change ``δθ`` moves a
  point by ``ℓ δθ`` (toe and heel for the default). The yaw intervals and the step lock are
  hard in nature, but the MPC chooses them (Δθ, the lock's samples): they are relaxable
  like the rows. qpmad needs a positive definite Hessian, so the objective adds ``1e-6``
  times the QP's own (among equal least relaxations: the plan the MPC prefers) and
  ``1e-6 s_f² / 2`` (which splits a tie between families equally). The sum stays the
  linear programme's minimum unless a plan worse by ``Σ s / 1e-6`` in the MPC's objective
  (1e4 for 1 cm) would need less relaxation; the relaxed plans of closed-loop QPs are within
  20 of its unconstrained minimum, and on 919 of them the sum is a linear-programme
  solver's minimum (HiGHS, unregularised) within 1e-6 m, median 2e-15 m. The elastic
  problem always has a solution: a failure is numerical, and reported as such.
- **The families sufficient alone** (:attr:`Diagnosis.sufficient`): those whose removal
  leaves a feasible QP, one solve each. A step box too short for the speed is sufficient,
  yet the least relaxation moves the CoP bound by 3 cm instead (a CoP that far out of the
  foot decelerates the robot enough); a family in neither list is neither the cheapest to
  relax nor enough to remove. Only families with a row active in the elastic solution are
  tested: the others can go without changing that solution, whose positive sum then proves
  the rest infeasible.

A QP that is feasible after all (its solver failed for another reason, or it is infeasible by
less than the tolerance) relaxes nothing, and :attr:`Diagnosis.status` says ``OPTIMAL``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from steprot.mpc.plan import QPStatus
from steprot.mpc.qp import QP
from steprot.mpc.relaxation import YAW_LEVER, elastic_qp, without
from steprot.mpc.solvers import solve

__all__ = ["Diagnosis", "diagnose", "total_relaxation"]

_ACTIVE = 1e-7  # [m] a row of the elastic solution this close to its bound is active


@dataclass(frozen=True)
class Diagnosis:
    """Which constraint families make a QP infeasible.

    Attributes:
        status: What the QP is: ``INFEASIBLE`` (:attr:`relaxed` is then not empty),
            ``OPTIMAL`` (feasible after all: no cause) or ``FAILED`` (the elastic problem
            could not be solved: nothing is known).
        relaxed: Family → how far the least relaxation moves its bounds [m], but [rad] for
            ``"intervals"``; ``"first_step"`` moves its yaw bound by the amount over ``ℓ``.
            Largest first, a radian counting as ``ℓ`` metres. :func:`relax` applies it.
        sufficient: Families each of which, removed alone, leaves a feasible QP; ``None``
            when not tested.
        families: Every family the QP has.
        diagnosis_time: Wall time of :func:`diagnose` [s].
        message: The solver's message when the elastic problem failed.
    """

    status: QPStatus
    relaxed: dict[str, float]
    sufficient: tuple[str, ...] | None
    families: tuple[str, ...]
    diagnosis_time: float
    message: str = ""

    @property
    def causes(self) -> tuple[str, ...]:
        """The families the least relaxation relaxes, largest amount first."""
        return tuple(self.relaxed)

    def __str__(self) -> str:
        if self.status is not QPStatus.INFEASIBLE:
            return f"no cause ({self.status.value}{': ' if self.message else ''}{self.message})"
        amounts = ", ".join(
            f"{name} {value:.3g} {'rad' if name == 'intervals' else 'm'}"
            for name, value in self.relaxed.items()
        )
        if self.sufficient is None:
            return f"relax {amounts}"
        return f"relax {amounts}; sufficient alone: {', '.join(self.sufficient) or 'none'}"


def total_relaxation(relaxed: Mapping[str, float], *, yaw_lever: float = YAW_LEVER) -> float:
    """How far a QP is from feasible: the sum ``Σ_f s_f`` of its least relaxation [m].

    ``relaxed`` is :attr:`Diagnosis.relaxed` or :attr:`~steprot.mpc.plan.Plan.relaxation`;
    a radian of ``"intervals"`` counts as ``yaw_lever`` metres, as in the elastic problem.
    """
    return float(sum(yaw_lever * v if name == "intervals" else v for name, v in relaxed.items()))


def diagnose(
    qp: QP,
    *,
    solver: str = "qpmad",
    sufficiency: bool = True,
    yaw_lever: float = YAW_LEVER,
    tolerance: float = 1e-8,
) -> Diagnosis:
    """Say which constraint families make a QP infeasible, and by how much.

    Meant for a QP its solver called infeasible; a feasible one gets no cause.

    Args:
        qp: The problem.
        solver: QP solver of the elastic problem and the removal tests (see
            :func:`~steprot.mpc.solvers.available_solvers`).
        sufficiency: Also find the families sufficient alone (a solve per candidate);
            ``False`` gives the least relaxation only, in about a third of the time.
        yaw_lever: ``ℓ`` [m/rad], the metres a radian of yaw bound counts as.
        tolerance: Slack [m] up to which a family counts as not relaxed.

    Returns:
        The :class:`Diagnosis`.

    Raises:
        ConfigError: ``yaw_lever`` is not a positive number.
        SolverError: The solver is not available.
    """
    t0 = time.perf_counter()
    elastic, names = elastic_qp(qp, yaw_lever=yaw_lever)
    result = solve(elastic, solver)
    if result.status is not QPStatus.OPTIMAL or result.x is None:
        elapsed = time.perf_counter() - t0
        return Diagnosis(QPStatus.FAILED, {}, None, names, elapsed, result.message)
    slacks = result.x[qp.n_variables :]
    relaxed = {
        names[i]: float(slacks[i] / yaw_lever if names[i] == "intervals" else slacks[i])
        for i in np.argsort(-slacks, kind="stable")
        if slacks[i] > tolerance
    }
    if not relaxed:
        return Diagnosis(QPStatus.OPTIMAL, {}, (), names, time.perf_counter() - t0)
    sufficient = _sufficient(qp, elastic, result.x, names, relaxed, solver) if sufficiency else None
    return Diagnosis(QPStatus.INFEASIBLE, relaxed, sufficient, names, time.perf_counter() - t0)


def _sufficient(
    qp: QP,
    elastic: QP,
    x: np.ndarray,
    names: tuple[str, ...],
    relaxed: dict[str, float],
    solver: str,
) -> tuple[str, ...]:
    """The families whose removal alone leaves ``qp`` feasible (see the module)."""
    ax = elastic.A @ x
    active = np.minimum(elastic.upper - ax, ax - elastic.lower) <= _ACTIVE
    found = []
    for name in names:
        if not active[elastic.rows[name]].any():
            continue
        # A family relaxed alone is sufficient: its slack makes the QP feasible.
        alone = len(relaxed) == 1 and name in relaxed
        if alone or solve(without(qp, [name]), solver).status is QPStatus.OPTIMAL:
            found.append(name)
    return tuple(found)
