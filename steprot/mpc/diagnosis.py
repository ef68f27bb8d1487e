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

import math
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from steprot.errors import ConfigError
from steprot.mpc.plan import QPStatus
from steprot.mpc.qp import QP, BoundSource
from steprot.mpc.solvers import solve

__all__ = ["YAW_LEVER", "Diagnosis", "diagnose", "elastic_qp", "families_of", "relax", "without"]

YAW_LEVER = 0.1
"""Default ``ℓ`` [m/rad]: about half a foot's length."""
_REGULARISATION = 1e-6  # weight of the QP's own objective in the elastic one
_SLACK_REGULARISATION = 1e-6  # [1/m], weight of ½ s_f²
_ACTIVE = 1e-7  # [m] a row of the elastic solution this close to its bound is active
_BOUNDS = "bounds"  # the one bound source of a QP built without QP.bounds (columns in [m])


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


def families_of(qp: QP) -> tuple[str, ...]:
    """The QP's constraint families: the row families that have rows, then bound sources."""
    names = [name for name, rows in qp.rows.items() if len(rows)]
    for name, source in _sources(qp).items():
        if np.isfinite(source.lower).any() or np.isfinite(source.upper).any():
            names.append(name)
    return tuple(names)


def relax(qp: QP, amounts: Mapping[str, float], *, yaw_lever: float = YAW_LEVER) -> QP:
    """The QP with the bounds of some families moved outwards.

    Args:
        qp: The problem.
        amounts: Family → relaxation, in the units of :attr:`Diagnosis.relaxed`; ``inf``
            deletes the family's rows and drops its bounds.
        yaw_lever: ``ℓ`` [m/rad] by which ``"first_step"`` relaxes its yaw bound.

    Returns:
        The relaxed :class:`QP`; its ``rows`` index the rows it kept.

    Raises:
        ConfigError: An unknown family (the message lists the QP's) or a negative amount.
    """
    _check_lever(yaw_lever)
    sources = _sources(qp)
    for name, amount in amounts.items():
        if name not in qp.rows and name not in sources:
            valid = ", ".join([*qp.rows, *sources])
            raise ConfigError(f"unknown constraint family {name!r}; valid: {valid}", field=name)
        if not amount >= 0.0:
            raise ConfigError(f"relaxation of {name!r} = {amount!r} must be >= 0", field=name)
    lower, upper = qp.lower.copy(), qp.upper.copy()
    keep = np.ones(qp.A.shape[0], dtype=bool)
    for name in amounts.keys() & qp.rows.keys():
        family, amount = qp.rows[name], amounts[name]
        if math.isinf(amount):
            keep[family] = False
        else:
            lower[family] -= amount
            upper[family] += amount
    yaw = set(sources["intervals"].columns.tolist()) if "intervals" in sources else set()
    kept: dict[str, BoundSource] = {}
    for name, src in sources.items():
        amount = amounts.get(name, 0.0)
        if amount == 0.0:
            kept[name] = src
        elif math.isfinite(amount):
            # The intervals' amount is in radians already; another source's is in metres.
            k = np.array([1.0 / yaw_lever if c in yaw else 1.0 for c in src.columns.tolist()])
            if name == "intervals":
                k[:] = 1.0
            kept[name] = BoundSource(src.columns, src.lower - k * amount, src.upper + k * amount)
    lb = np.full(qp.n_variables, -np.inf)
    ub = np.full(qp.n_variables, np.inf)
    for src in kept.values():
        lb[src.columns] = np.maximum(lb[src.columns], src.lower)
        ub[src.columns] = np.minimum(ub[src.columns], src.upper)
    if keep.all():
        rows, A = qp.rows, qp.A
    else:
        new_index = np.cumsum(keep) - 1
        rows = {name: new_index[r] for name, r in qp.rows.items() if keep[r].all()}
        A, lower, upper = np.asfortranarray(qp.A[keep]), lower[keep], upper[keep]
    finite = [int(np.count_nonzero(np.isfinite(v))) for v in (lower, upper, lb, ub)]
    return replace(
        qp,
        A=A,
        lower=lower,
        upper=upper,
        lb=lb,
        ub=ub,
        rows=rows,
        bounds=kept if qp.bounds else {},
        n_constraints=sum(finite),  # one-sided inequalities, as QP.n_constraints counts
    )


def without(qp: QP, removed: Iterable[str]) -> QP:
    """The QP without the rows and bounds of the ``removed`` families (see :func:`relax`)."""
    return relax(qp, dict.fromkeys(removed, math.inf))


def elastic_qp(qp: QP, *, yaw_lever: float = YAW_LEVER) -> tuple[QP, tuple[str, ...]]:
    """The elastic problem of a QP: one slack per family, their sum minimised.

    Over ``(z, s)``: ``min Σ_f s_f + ε (½ zᵀ H z + gᵀ z) + ε_s ½ |s|²`` subject to
    ``lower_r - s_f <= A_r z <= upper_r + s_f`` for every row ``r`` of family ``f``,
    ``lower_c - k_c s_b <= z_c <= upper_c + k_c s_b`` for every bounded column ``c`` of bound
    source ``b`` (``k_c = 1/ℓ`` on a yaw, 1 otherwise) and ``s >= 0``. A two-sided row
    becomes two one-sided rows, the slack entering them with opposite signs.

    Args:
        qp: The problem.
        yaw_lever: ``ℓ`` [m/rad].

    Returns:
        The elastic :class:`QP` (``rows`` gives each family's rows; the last
        ``len(names)`` variables are the slacks [m]) and the family of each slack.
    """
    _check_lever(yaw_lever)
    names = families_of(qp)
    n, nf = qp.n_variables, len(names)
    sources = _sources(qp)
    family = np.full(qp.A.shape[0], -1)  # (m,) slack of each row
    for i, name in enumerate(names):
        if name in qp.rows:
            family[qp.rows[name]] = i
    up = np.flatnonzero(np.isfinite(qp.upper) & (family >= 0))
    down = np.flatnonzero(np.isfinite(qp.lower) & (family >= 0))
    yaw = set(sources["intervals"].columns.tolist()) if "intervals" in sources else set()
    bound_rows = [  # (slack, column, k_c, bound, +1 for an upper bound, -1 for a lower)
        (i, c, 1.0 / yaw_lever if c in yaw else 1.0, value, sign)
        for i, name in enumerate(names)
        if name in sources
        for c, lo, hi in zip(
            sources[name].columns.tolist(),
            sources[name].lower.tolist(),
            sources[name].upper.tolist(),
            strict=True,
        )
        for value, sign in ((hi, 1.0), (lo, -1.0))
        if math.isfinite(value)
    ]
    nu, nd, nb = len(up), len(down), len(bound_rows)
    A = np.zeros((nu + nd + nb, n + nf), order="F")  # qpmad reads it column-major
    A[:nu, :n] = qp.A[up]
    A[nu : nu + nd, :n] = qp.A[down]
    A[np.arange(nu), n + family[up]] = -1.0
    A[nu + np.arange(nd), n + family[down]] = 1.0
    lower = np.full(nu + nd + nb, -np.inf)
    upper = np.full(nu + nd + nb, np.inf)
    upper[:nu] = qp.upper[up]
    lower[nu : nu + nd] = qp.lower[down]
    row_family = np.concatenate([family[up], family[down], np.zeros(nb, int)])
    for r, (i, c, k, value, sign) in enumerate(bound_rows, start=nu + nd):
        A[r, c] = 1.0
        A[r, n + i] = -sign * k
        (upper if sign > 0 else lower)[r] = value
        row_family[r] = i
    order = np.argsort(row_family, kind="stable")
    split = np.cumsum(np.bincount(row_family, minlength=nf))[:-1]

    eps, eps_s = _REGULARISATION, _SLACK_REGULARISATION
    H = np.zeros((n + nf, n + nf))
    H[:n, :n] = eps * qp.H
    H[n:, n:] = eps_s * np.eye(nf)
    factor = np.zeros((n + nf, n + nf))  # inverse Cholesky factor of H, still triangular
    factor[:n, :n] = qp.hessian_factor / math.sqrt(eps)
    factor[n:, n:] = np.eye(nf) / math.sqrt(eps_s)
    elastic = QP(
        H=H,
        g=np.concatenate([eps * qp.g, np.ones(nf)]),
        A=A,
        lower=lower,
        upper=upper,
        lb=np.concatenate([np.full(n, -np.inf), np.zeros(nf)]),
        ub=np.full(n + nf, np.inf),
        rows=dict(zip(names, np.split(order, split), strict=True)),
        hessian_factor=factor,
        n_constraints=nu + nd + nb + nf,
    )
    return elastic, names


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


def _sources(qp: QP) -> dict[str, BoundSource]:
    """The QP's bound sources; one named ``"bounds"`` when the QP does not say."""
    if qp.bounds:
        return qp.bounds
    cols = np.flatnonzero(np.isfinite(qp.lb) | np.isfinite(qp.ub))
    return {_BOUNDS: BoundSource(cols, qp.lb[cols], qp.ub[cols])} if len(cols) else {}


def _check_lever(yaw_lever: float) -> None:
    if not (isinstance(yaw_lever, (int, float)) and math.isfinite(yaw_lever) and yaw_lever > 0):
        raise ConfigError(
            f"yaw_lever = {yaw_lever!r} is invalid: it must be a finite number > 0 [m/rad]",
            field="yaw_lever",
            value=yaw_lever,
        )
