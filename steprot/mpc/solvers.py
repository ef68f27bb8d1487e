"""QP solvers behind one interface, with failures mapped to a status.

Every solver installed for :mod:`qpsolvers` can be used by name (``qpsolvers`` receives the
rows one-sided and the yaw intervals as bounds). Two exact dual active-set solvers are called
directly instead, because they accept the Hessian's inverse Cholesky factor, which the MPC
precomputes per step phase, and skip the conversion layer:

- ``qpmad`` (through ``pyqpmad``, the default): two-sided rows and simple bounds natively;
- ``quadprog``: the rows one-sided, bounds as rows.
"""

from __future__ import annotations

import functools
import logging
import time
import warnings
from dataclasses import dataclass

import numpy as np

from steprot.errors import SolverError
from steprot.mpc.plan import QPStatus
from steprot.mpc.qp import QP, one_sided

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class QPResult:
    """Outcome of a QP solve.

    Attributes:
        status: Optimal, infeasible or failed.
        x: Solution, or ``None``.
        solve_time: Wall time of the solve, screening included [s].
        message: Solver's message when it did not succeed.
    """

    status: QPStatus
    x: np.ndarray | None
    solve_time: float
    message: str = ""


_SCREENING_ROUNDS = 4
_FEASIBILITY_TOL = 1e-7  # [m]; interior-point backends stop within 1e-6


def solve(
    qp: QP,
    solver: str,
    *,
    warm_start: np.ndarray | None = None,
    screening: float | None = None,
) -> QPResult:
    """Solve a QP with the named solver; never raises for an infeasible problem.

    With ``screening`` and a ``warm_start``, the solver first sees only the rows whose slack
    at the warm start is below ``screening`` (the others are far from active in a receding
    horizon); the solution is then checked against every row, violated rows are added and
    the reduced QP solved again, until no row is violated. The result is the full QP's
    optimum (unique, H being positive definite): a relaxation's optimum that satisfies all
    rows is optimal for all rows, and an infeasible subset means an infeasible whole.

    Args:
        qp: The problem.
        solver: Solver name (see :func:`available_solvers`).
        warm_start: A point to measure the slacks at, e.g. the previous solution shifted.
        screening: Slack threshold [m]; ``None`` solves all rows.

    Returns:
        The :class:`QPResult`.

    Raises:
        SolverError: The solver is not available.
    """
    t0 = time.perf_counter()
    if screening is None or warm_start is None:
        res = _solve_rows(qp, qp.A, qp.lower, qp.upper, solver)
        return QPResult(res.status, res.x, time.perf_counter() - t0, res.message)
    az = qp.A @ warm_start
    keep = np.minimum(qp.upper - az, az - qp.lower) < screening
    for _ in range(_SCREENING_ROUNDS):
        res = _solve_rows(qp, qp.A[keep], qp.lower[keep], qp.upper[keep], solver)
        if res.status is QPStatus.INFEASIBLE:
            return QPResult(res.status, None, time.perf_counter() - t0, res.message)
        if res.status is not QPStatus.OPTIMAL or res.x is None:
            break
        az = qp.A @ res.x
        violated = (az - qp.upper > _FEASIBILITY_TOL) | (qp.lower - az > _FEASIBILITY_TOL)
        if not violated.any():
            return QPResult(QPStatus.OPTIMAL, res.x, time.perf_counter() - t0)
        keep |= violated
    res = _solve_rows(qp, qp.A, qp.lower, qp.upper, solver)
    return QPResult(res.status, res.x, time.perf_counter() - t0, res.message)


def _solve_rows(
    qp: QP, A: np.ndarray, lower: np.ndarray, upper: np.ndarray, solver: str
) -> QPResult:
    """Solve with the rows ``lower <= A z <= upper`` (a subset of the QP's) and its bounds."""
    if solver == "qpmad":
        return _solve_qpmad(qp, A, lower, upper)
    G, h = one_sided(A, lower, upper, qp.lb, qp.ub)
    if solver == "quadprog":
        return _solve_quadprog(qp.hessian_factor, qp.g, G, h)
    return _solve_qpsolvers(qp.H, qp.g, G, h, solver)


class _QpmadWorkspace:
    """One qpmad solver per process, its workspace reserved for the largest QP seen."""

    def __init__(self) -> None:
        import pyqpmad

        self.solver = pyqpmad.Solver()
        self.params = pyqpmad.SolverParameters()
        self.params.hessian_type = pyqpmad.HESSIAN_INVERTED_CHOLESKY_FACTOR
        self.n_variables = 0
        self.n_rows = 0

    def reserve(self, n_variables: int, n_rows: int) -> None:
        """Make room for a QP of this size: no allocation inside the solves that follow."""
        if n_variables == self.n_variables and n_rows <= self.n_rows:
            return
        # Room for more rows than now: the pedestrians in view vary from call to call.
        rows = max(n_rows, 2 * self.n_rows if n_variables == self.n_variables else 0, 256)
        self.solver.reserve(n_variables, n_variables, rows)
        self.n_variables, self.n_rows = n_variables, rows


@functools.cache
def _qpmad_workspace() -> _QpmadWorkspace:
    """The process's qpmad workspace, made on first use (pyqpmad is imported lazily)."""
    return _QpmadWorkspace()


def _solve_qpmad(qp: QP, A: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> QPResult:
    import pyqpmad

    work = _qpmad_workspace()
    work.reserve(qp.n_variables, A.shape[0])
    solver, params = work.solver, work.params
    x = np.zeros(qp.n_variables)
    factor = np.array(qp.hessian_factor, order="F")  # qpmad overwrites it (a fresh copy)
    t0 = time.perf_counter()
    try:
        status = solver.solve(
            x, factor, qp.g, qp.lb, qp.ub, np.asfortranarray(A), lower, upper, params
        )
    except RuntimeError as e:
        msg = str(e)
        kind = QPStatus.INFEASIBLE if "nfeasible" in msg else QPStatus.FAILED
        return QPResult(kind, None, time.perf_counter() - t0, msg)
    dt = time.perf_counter() - t0
    if status != pyqpmad.OK:
        return QPResult(QPStatus.FAILED, None, dt, f"qpmad returned {status}")
    return QPResult(QPStatus.OPTIMAL, x, dt)


def _solve_quadprog(factor: np.ndarray, g: np.ndarray, G: np.ndarray, h: np.ndarray) -> QPResult:
    import quadprog

    t0 = time.perf_counter()
    try:
        # quadprog: min ½xᵀGx - aᵀx s.t. Cᵀx >= b; factorized=True passes R⁻¹ for G.
        x = quadprog.solve_qp(factor, -g, -G.T, -h, 0, True)[0]
    except ValueError as e:
        dt = time.perf_counter() - t0
        msg = str(e)
        status = QPStatus.INFEASIBLE if "inconsistent" in msg else QPStatus.FAILED
        return QPResult(status, None, dt, msg)
    return QPResult(QPStatus.OPTIMAL, x, time.perf_counter() - t0)


def _solve_qpsolvers(
    H: np.ndarray, g: np.ndarray, G: np.ndarray, h: np.ndarray, solver: str
) -> QPResult:
    import qpsolvers

    problem = qpsolvers.Problem(H, g, G, h)
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            # Backends warn about sparse conversions and about the infeasible problems that
            # this function reports as a status anyway.
            warnings.simplefilter("ignore")
            solution = qpsolvers.solve_problem(problem, solver=solver)
    except qpsolvers.SolverNotFound as e:
        raise SolverError(f"QP solver {solver!r} is not available: {e}") from e
    except Exception as e:  # noqa: BLE001 - a backend's own failure is an outcome, not a crash
        dt = time.perf_counter() - t0
        log.debug("solver %s raised %r", solver, e)
        return QPResult(QPStatus.FAILED, None, dt, repr(e))
    dt = time.perf_counter() - t0
    if solution.found and solution.x is not None and np.all(np.isfinite(solution.x)):
        # Interior-point solvers stop at a tolerance: accept small violations only.
        viol = float(np.max(G @ solution.x - h, initial=0.0))
        if viol <= 1e-6:
            return QPResult(QPStatus.OPTIMAL, np.asarray(solution.x), dt)
        return QPResult(QPStatus.FAILED, None, dt, f"solution violates a row by {viol:.2e}")
    # qpsolvers reports no reason: an infeasible problem and a failure look alike.
    return QPResult(QPStatus.INFEASIBLE, None, dt, f"{solver} found no solution")
