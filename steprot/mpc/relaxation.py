"""Relaxing a QP's constraint families: moved bounds, removed families, the elastic problem.

A constraint family is a key of :attr:`QP.rows` or a source of the variable bounds in
:attr:`QP.bounds`. Amounts are in metres, but in radians for the yaw ``"intervals"``; a
bound source in metres that bounds a yaw (the first step's box) moves it by the amount over
the lever ``ℓ`` [m/rad], the distance from the foot centre at which a yaw change ``δθ`` moves
a point by ``ℓ δθ``. :mod:`steprot.mpc.diagnosis` uses these to say why a QP is infeasible.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import replace

import numpy as np

from steprot.errors import ConfigError
from steprot.mpc.qp import QP, BoundSource

__all__ = [
    "BALANCE",
    "YAW_LEVER",
    "buffer_pedestrians",
    "elastic_qp",
    "families_of",
    "relax",
    "soften",
    "soften_pedestrians",
    "without",
]

BALANCE = ("cop", "com", "capture")
"""The row families that keep the robot balanced: the CoP (3), the CoM box (10), the
terminal capture point (15)/(16)."""

YAW_LEVER = 0.1
"""Default ``ℓ`` [m/rad]: about half a foot's length."""
_REGULARISATION = 1e-6  # weight of the QP's own objective in the elastic one
_SLACK_REGULARISATION = 1e-6  # [1/m], weight of ½ s_f²
_BOUNDS = "bounds"  # the one bound source of a QP built without QP.bounds (columns in [m])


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
        amounts: Family → relaxation [m], [rad] for ``"intervals"`` (the units of
            :attr:`~steprot.mpc.diagnosis.Diagnosis.relaxed`); ``inf`` deletes the family's
            rows and drops its bounds.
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
        bound_sources=kept if qp.bounds else {},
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

    eps = _REGULARISATION
    H, factor = _with_slacks(qp, eps, nf, _SLACK_REGULARISATION)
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


def _with_slacks(qp: QP, scale: float, k: int, quadratic: float) -> tuple[np.ndarray, np.ndarray]:
    """Hessian over ``(z, s)`` of ``scale ½ zᵀHz + quadratic ½ ‖s‖²``, and its factor.

    ``s`` are ``k`` slacks appended to the QP's variables; the factor is the inverse Cholesky
    factor the solvers take, block diagonal like the Hessian, so still triangular.
    """
    n = qp.n_variables
    H = np.zeros((n + k, n + k))
    H[:n, :n] = scale * qp.H
    H[n:, n:] = quadratic * np.eye(k)
    factor = np.zeros((n + k, n + k))
    factor[:n, :n] = qp.hessian_factor / math.sqrt(scale)
    factor[n:, n:] = np.eye(k) / math.sqrt(quadratic)
    return H, factor


def _sources(qp: QP) -> dict[str, BoundSource]:
    """The QP's bound sources: :attr:`QP.bounds`, or one named ``"bounds"`` if it has none."""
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


def soften_pedestrians(
    qp: QP, horizon: int, *, weight: float = 1e3, quadratic: float = 1e3
) -> tuple[QP, int]:
    """The QP with its pedestrian half-planes (13) made soft, every other row kept hard.

    One slack ``s_k >= 0`` per pedestrian in view relaxes its ``horizon`` rows,
    ``A_r z - s_k <= upper_r``: how far the plan may come inside that pedestrian's safety
    distance [m]. The objective is the QP's plus ``weight Σ s_k + quadratic ½ Σ s_k²``.
    Balance (CoP, CoM box, capture point), leg crossing, the step limits and the bounds stay
    as they are: a plan of this QP keeps the robot balanced and gets as far from the crowd
    as that allows.

    Args:
        qp: A walking QP (its ``"pedestrians"`` rows one-sided, ``horizon`` per pedestrian).
        horizon: The MPC's samples ``N``.
        weight: Cost of a metre of intrusion [1/m].
        quadratic: Cost of its square [1/m²] (> 0: qpmad needs a positive definite Hessian).

    Returns:
        The soft QP (its last ``K`` variables the slacks) and ``K``.
    """
    rows = qp.rows.get("pedestrians", np.zeros(0, int))
    k = len(rows) // horizon
    if k == 0:
        return qp, 0
    n = qp.n_variables
    A = np.zeros((qp.A.shape[0], n + k), order="F")
    A[:, :n] = qp.A
    A[rows, n + np.arange(len(rows)) // horizon] = -1.0
    return _penalised(qp, A, qp.lower, qp.upper, k, weight, quadratic), k


def buffer_pedestrians(
    qp: QP, horizon: int, buffer: float, *, weight: float, quadratic: float
) -> tuple[QP, int]:
    """The QP with a soft copy of its pedestrian half-planes (13), ``buffer`` further out.

    Every row of the QP stays as it is, the pedestrian rows at ``D`` hard; each of them gets
    a copy ``A_r z - s_k <= upper_r - buffer``, one slack ``s_k >= 0`` per pedestrian in view
    over its ``horizon`` rows: how much of the buffer the plan gives up against that
    pedestrian [m], never more than all of it, as ``D`` stays hard. The objective is the
    QP's plus ``weight Σ s_k + quadratic ½ Σ s_k²``. The copies are the ``"buffer"`` rows.

    Args:
        qp: A walking QP (its ``"pedestrians"`` rows one-sided, ``horizon`` per pedestrian).
        horizon: The MPC's samples ``N``.
        buffer: How far beyond ``D`` the copies keep [m].
        weight: Cost of a metre of buffer given up [1/m].
        quadratic: Cost of its square [1/m²] (> 0: qpmad needs a positive definite Hessian).

    Returns:
        The QP (its last ``K`` variables the slacks) and ``K``; ``qp`` itself and 0 without
        pedestrians.
    """
    rows = qp.rows.get("pedestrians", np.zeros(0, int))
    k = len(rows) // horizon
    if k == 0:
        return qp, 0
    n, m, r = qp.n_variables, qp.A.shape[0], len(rows)
    A = np.zeros((m + r, n + k), order="F")
    A[:m, :n] = qp.A
    A[m:, :n] = qp.A[rows]
    A[m + np.arange(r), n + np.arange(r) // horizon] = -1.0
    lower = np.concatenate([qp.lower, np.full(r, -np.inf)])
    upper = np.concatenate([qp.upper, qp.upper[rows] - buffer])
    soft = _penalised(qp, A, lower, upper, k, weight, quadratic)
    return replace(
        soft,
        rows={**qp.rows, "buffer": m + np.arange(r)},
        n_constraints=qp.n_constraints + r + k,
    ), k


def soften(
    qp: QP, families: Iterable[str], *, weight: float = 1e3, quadratic: float = 1e3
) -> tuple[QP, int]:
    """The QP with the rows of some families soft, one slack per row and side.

    A row ``lower_r <= A_r z <= upper_r`` of a softened family becomes
    ``A_r z - s <= upper_r`` and ``A_r z + s' >= lower_r`` (each finite side its own slack
    ``>= 0`` [m]); the objective is the QP's plus ``weight Σ s + quadratic ½ Σ s²``. Every
    other row and every bound is kept hard, so the solution violates only those families,
    and only as much and where the objective finds cheapest.

    Args:
        qp: The problem.
        families: Keys of :attr:`QP.rows` to soften (a family the QP lacks is skipped).
        weight: Cost of a metre of violation [1/m].
        quadratic: Cost of its square [1/m²] (> 0: qpmad needs a positive definite Hessian).

    Returns:
        The soft QP (its last ``k`` variables the slacks) and ``k``.
    """
    rows = [qp.rows[name] for name in families if name in qp.rows]
    chosen = np.concatenate(rows) if rows else np.zeros(0, int)
    up = chosen[np.isfinite(qp.upper[chosen])]
    down = chosen[np.isfinite(qp.lower[chosen])]
    k = len(up) + len(down)
    if k == 0:
        return qp, 0
    n, m = qp.n_variables, qp.A.shape[0]
    # A two-sided row is split: its upper side stays in place, its lower side is a new row.
    A = np.zeros((m + len(down), n + k), order="F")
    A[:m, :n] = qp.A
    A[m:, :n] = qp.A[down]
    lower = np.concatenate([qp.lower, qp.lower[down]])
    upper = np.concatenate([qp.upper, np.full(len(down), np.inf)])
    lower[down] = -np.inf  # the softened rows' lower sides live in the new rows
    A[up, n + np.arange(len(up))] = -1.0
    A[m + np.arange(len(down)), n + len(up) + np.arange(len(down))] = 1.0
    return _penalised(qp, A, lower, upper, k, weight, quadratic), k


def _penalised(
    qp: QP,
    A: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    k: int,
    weight: float,
    quadratic: float,
) -> QP:
    """``qp`` over ``(z, s)`` with ``k`` slacks ``s >= 0`` appended, its rows ``A``.

    The objective is the QP's plus ``weight Σ s + quadratic ½ Σ s²``; the rows (the QP's
    with their slack columns, and any added) and their bounds are the caller's.
    """
    H, factor = _with_slacks(qp, 1.0, k, quadratic)
    return QP(
        H=H,
        g=np.concatenate([qp.g, np.full(k, weight)]),
        A=A,
        lower=lower,
        upper=upper,
        lb=np.concatenate([qp.lb, np.zeros(k)]),
        ub=np.concatenate([qp.ub, np.full(k, np.inf)]),
        rows=qp.rows,
        hessian_factor=factor,
        n_constraints=qp.n_constraints + k,
    )
