"""Building the QP of one Newton iteration of the walking OCP, eqs. (17)–(20).

The QP is::

    min ½ zᵀ H z + gᵀ z   s.t.   lower <= A z <= upper,   lb <= z <= ub

over the decision vector of :class:`~steprot.mpc.layout.Layout` (42 entries for N = 18,
J = 2); the yaw intervals (19) are the bounds ``lb, ub``. What depends only on the step phase
and the support side is computed once (:class:`PhaseObjective`, :class:`RowTemplate`); a
build fills in the state, the iterate and the pedestrians. Building is separate from solving
so that tests can inspect the matrices; ``QP.rows`` names the rows of every constraint
family. ``QP.G, QP.h`` give the same constraints one-sided, ``G z <= h``, for solvers that
want that form.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from steprot.mpc import kernels
from steprot.mpc.layout import Iterate, Layout, Support
from steprot.mpc.model import prediction
from steprot.mpc.objective import PhaseObjective
from steprot.mpc.rows import RowTemplate, angles, fill_footstep_rows, fill_pedestrian_rows
from steprot.mpc.settings import MPCSettings

__all__ = ["QP", "BoundSource", "Iterate", "IterateTrajectory", "Layout", "QPBuilder", "Support"]


BoundInputs = tuple[
    np.ndarray, np.ndarray, np.ndarray, "tuple[npt.ArrayLike, npt.ArrayLike] | None"
]
"""What :attr:`QP.bounds` is made from: yaw columns, intervals (J, 2), first-step columns, box."""


class BoundSource(NamedTuple):
    """The bounds one source puts on some variables: ``lower <= z[columns] <= upper``.

    A named tuple: two are made at every build, which a frozen dataclass makes slower.

    Attributes:
        columns: (k,) variable indices.
        lower: (k,) lower bounds [m or rad], ``-inf`` where free.
        upper: (k,) upper bounds [m or rad], ``+inf`` where free.
    """

    columns: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


@dataclass(frozen=True)
class QP:
    """A convex QP with two-sided rows and simple bounds.

    Attributes:
        H: Hessian, (n, n), positive definite.
        g: Linear term, (n,).
        A: Constraint rows, (m, n).
        lower: Lower bounds of the rows, (m,), ``-inf`` where one-sided.
        upper: Upper bounds of the rows, (m,).
        lb: Lower bounds of the variables, (n,), ``-inf`` where free.
        ub: Upper bounds of the variables, (n,), ``+inf`` where free.
        rows: Row indices (into ``A``) of the families ``"cop"``, ``"com"``, ``"capture"``,
            ``"crossing"`` and ``"pedestrians"``; the yaw intervals are the bounds.
        hessian_factor: Upper-triangular ``R⁻¹`` with ``H = Rᵀ R``.
        n_constraints: Number of one-sided inequalities (finite bounds), the paper's count.
        bound_sources: Where ``lb, ub`` come from, given explicitly (a relaxed QP); see
            :attr:`bounds`.
        bound_inputs: What :attr:`bounds` is made from when first asked (a built QP: making
            it at every build would cost the MPC's hot path for the rare infeasible QP).

    :attr:`bounds` names the sources of ``lb, ub``: ``"intervals"``, the yaw intervals (19)
    [rad], and ``"first_step"``, the first free step's box (step lock, retarget limit) on its
    ``(x, y, θ)`` [m, m, rad]; ``lb, ub`` are their intersection.
    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    rows: dict[str, np.ndarray]
    hessian_factor: np.ndarray
    n_constraints: int
    bound_sources: dict[str, BoundSource] | None = None
    bound_inputs: BoundInputs | None = None

    @cached_property
    def bounds(self) -> dict[str, BoundSource]:
        """Where ``lb, ub`` come from (see the class docstring), made when first asked."""
        if self.bound_sources is not None:
            return self.bound_sources
        if self.bound_inputs is None:
            return {}
        yaw_columns, intervals, first_columns, first_step = self.bound_inputs
        sources = {"intervals": BoundSource(yaw_columns, intervals[:, 0], intervals[:, 1])}
        if first_step is not None:
            low = np.asarray(first_step[0], dtype=float)
            sources["first_step"] = BoundSource(
                first_columns, low, np.asarray(first_step[1], dtype=float)
            )
        return sources

    @property
    def n_variables(self) -> int:
        """Number of decision variables."""
        return int(self.g.shape[0])

    @cached_property
    def one_sided(self) -> tuple[np.ndarray, np.ndarray]:
        """``(G, h)`` with every finite bound as a row of ``G z <= h``."""
        return one_sided(self.A, self.lower, self.upper, self.lb, self.ub)

    @property
    def G(self) -> np.ndarray:
        """One-sided constraint matrix (see :attr:`one_sided`)."""
        return self.one_sided[0]

    @property
    def h(self) -> np.ndarray:
        """One-sided bounds (see :attr:`one_sided`)."""
        return self.one_sided[1]

    def objective(self, z: np.ndarray) -> float:
        """Value ``½ zᵀ H z + gᵀ z``."""
        return float(0.5 * z @ self.H @ z + self.g @ z)


def one_sided(
    A: np.ndarray, lower: np.ndarray, upper: np.ndarray, lb: np.ndarray, ub: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Stack two-sided rows and bounds into ``G z <= h`` (finite sides only)."""
    up, lo = np.isfinite(upper), np.isfinite(lower)
    eye = np.eye(A.shape[1])
    bu, bl = np.isfinite(ub), np.isfinite(lb)
    G = np.vstack([A[up], -A[lo], eye[bu], -eye[bl]])
    h = np.concatenate([upper[up], -lower[lo], ub[bu], -lb[bl]])
    return G, h


@dataclass(frozen=True)
class IterateTrajectory:
    """What an iterate's jerks do from the initial state, at samples 1..N.

    Attributes:
        com: (N, 2) CoM [m].
        com_velocity: (N, 2) [m/s].
        com_acceleration: (N, 2) [m/s^2].
        cop: (N, 2) CoP [m].
        capture: (2,) capture point at sample N [m].
    """

    com: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    cop: np.ndarray
    capture: np.ndarray


class QPBuilder:
    """Builds the QP of a Newton iteration, for the safe method or the SQP.

    Args:
        settings: MPC settings.
    """

    def __init__(self, settings: MPCSettings):
        self.settings = settings
        kernels.warm_up()  # the compiled row loops, loaded now rather than in the first build
        r = settings.robot
        self.pred = prediction(settings.sampling_time, settings.horizon, r.com_height, r.gravity)
        self.layout = Layout(settings.horizon, settings.free_steps)
        s = settings.samples_per_step
        self.objectives = [PhaseObjective(settings, self.pred, self.layout, k) for k in range(s)]
        # One template per (phase, support side): the CoM box's inner side alternates.
        self.templates = {
            (k, side): RowTemplate(settings, self.pred, k, side)
            for k in range(s)
            for side in (1, -1)
        }
        self._rows_cache: dict[tuple[int, int, int], dict[str, np.ndarray]] = {}
        # The original constraints at the iterate's own yaw: the SQP's rows, exact there,
        # on the whole foot (the CoP tightening is a planning margin, not a constraint).
        if settings.method == "sqp" and not settings.cop_tightening:
            self._true_templates = self.templates
        else:
            true = replace(settings, method="sqp", cop_tightening=0.0)
            self._true_templates = {
                key: RowTemplate(true, self.pred, key[0], key[1]) for key in self.templates
            }
        self._lb = np.full(self.layout.size, -np.inf)
        self._ub = np.full(self.layout.size, np.inf)
        lay = self.layout
        self._yaw_columns = lay.yaw
        # (x, y, yaw) columns of the first free step, for its box (step lock, retarget).
        self._first_step_columns = [lay.step(0).start, lay.step(1).start, lay.yaw.start]
        self._yaw_indices = np.arange(lay.yaw.start, lay.yaw.stop)  # for QP.bounds
        self._first_step_indices = np.array(self._first_step_columns)

    def step_of_sample(self, phase: int) -> np.ndarray:
        """(N,) footstep index under each sample at a phase."""
        return self.objectives[phase].step

    def build(
        self,
        phase: int,
        state: np.ndarray,
        support: Support,
        reference_velocity: np.ndarray,
        intervals: np.ndarray,
        iterate: Iterate,
        pedestrians: np.ndarray,
        guess: np.ndarray,
        heading_velocity: np.ndarray,
        *,
        first_step: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
        footsteps: float | None = None,
        distance: float | None = None,
    ) -> QP:
        """Build the QP of one Newton iteration.

        Safe method (18): the CoP (8), CoM (11), capture-point (16) and leg-crossing (4)
        constraints of every free step at both ends of its rotation interval, with the
        reduced sizes (7), (9), (12) and the distance (5); none involves the yaw variables.
        SQP (20): the original (6), (10), (15) and (2) at the iterate's yaw, linearised in the
        yaw. Both: exact constraints on the fixed support foot, the pedestrian half-planes
        (13) and the yaw intervals (19).

        Args:
            phase: Samples elapsed in the current support phase.
            state: (2, 3) initial CoM state.
            support: Fixed support foot.
            reference_velocity: (2,) [m/s].
            intervals: (J, 2) rotation interval ``(θ_lo, θ_hi)`` of each free step [rad].
            iterate: Linearisation point.
            pedestrians: (K, N, 2) predicted pedestrians in the field of view [m].
            guess: (N, 2) CoM trajectory the pedestrian half-planes are linearised around
                (their normals point from each pedestrian to it) [m].
            heading_velocity: (2,) velocity the feet are aligned with [m/s].
            first_step: ``(lower, upper)``, each ``(x, y, θ)``, a box the first free step
                must stay in (``±inf`` where free), on top of its yaw interval: the step
                lock and the retarget limit of :class:`MPCSettings`; ``None`` leaves it free.
            footsteps: The step's heading [rad], under which the footstep reference of the
                objective counts (:attr:`MPCSettings.footstep_weight`); ``None``: it does not.
            distance: The distance the pedestrian half-planes keep [m], plus the settings'
                ``pedestrian_margin``; ``None``: the settings' ``safety_distance`` (the
                fallback's QPs lower it).

        Returns:
            The :class:`QP`.
        """
        st = self.settings
        H, g, factor = self.objectives[phase].build(
            state,
            support.position,
            reference_velocity,
            iterate.yaws,
            heading_velocity,
            support.side,
            footsteps,
        )
        template = self.templates[(phase, support.side)]
        A, lower, upper = self._constraint_rows(
            template,
            state,
            support,
            intervals,
            iterate,
            pedestrians,
            guess,
            (st.safety_distance if distance is None else distance) + st.pedestrian_margin,
        )
        lb, ub, n_bounds = self._bounds(intervals, first_step)
        n_ped = pedestrians.shape[0] * st.horizon
        key = (phase, support.side, n_ped)
        rows = self._rows_cache.get(key)
        if rows is None:
            rows = self._rows_cache[key] = self._rows(template, n_ped, st.free_steps)
        return QP(
            H=H,
            g=g,
            A=A,
            lower=lower,
            upper=upper,
            lb=lb,
            ub=ub,
            rows=rows,
            hessian_factor=factor,
            n_constraints=template.n_one_sided + n_ped + n_bounds,
            bound_inputs=(self._yaw_indices, intervals, self._first_step_indices, first_step),
        )

    def _constraint_rows(
        self,
        template: RowTemplate,
        state: np.ndarray,
        support: Support,
        intervals: np.ndarray,
        iterate: Iterate,
        pedestrians: np.ndarray,
        guess: np.ndarray,
        distance: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``A, lower, upper``: the template's rows, then the pedestrian rows at ``distance``."""
        st, lay = self.settings, self.layout
        n_foot = template.n_rows
        total = n_foot + pedestrians.shape[0] * st.horizon
        A = np.zeros((total, lay.size), order="F")  # qpmad reads it column-major
        lower = np.empty(total)
        upper = np.empty(total)
        angle = angles(st, support, intervals, iterate)
        sqp_point = iterate if st.method == "sqp" else None
        fill_footstep_rows(template, lay, A, lower, upper, angle, state, support, sqp_point)
        if pedestrians.shape[0]:
            fill_pedestrian_rows(
                self.pred,
                lay,
                A,
                lower,
                upper,
                n_foot,
                state,
                pedestrians,
                guess,
                distance,
            )
        return A, lower, upper

    def _bounds(
        self,
        intervals: np.ndarray,
        first_step: tuple[npt.ArrayLike, npt.ArrayLike] | None,
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """``lb, ub`` and their number of finite sides."""
        lb = self._lb.copy()
        ub = self._ub.copy()
        yaw = self._yaw_columns
        lb[yaw] = intervals[:, 0]
        ub[yaw] = intervals[:, 1]
        n_bounds = 2 * self.settings.free_steps  # finite bounds: the yaw intervals
        if first_step is not None:
            cols = self._first_step_columns
            lb[cols] = np.maximum(lb[cols], first_step[0])
            ub[cols] = np.minimum(ub[cols], first_step[1])
            n_bounds = int(np.isfinite(lb).sum() + np.isfinite(ub).sum())
        return lb, ub, n_bounds

    @staticmethod
    def _rows(template: RowTemplate, n_ped: int, j: int) -> dict[str, np.ndarray]:
        rows = dict(template.family_rows)
        rows["pedestrians"] = np.arange(template.n_rows, template.n_rows + n_ped)
        return rows

    def heading_velocity(
        self, state: np.ndarray, past_com: np.ndarray | None, reference_velocity: np.ndarray
    ) -> np.ndarray:
        """Velocity the feet are aligned with: the last gait cycle's mean and the reference.

        ``v̄ = (1 - β) (c_now - c_past) / (2 S τ) + β ċ_ref`` with ``β =``
        :attr:`Weights.heading_reference` and ``c_past`` the CoM ``2 S`` samples ago. Over a
        full cycle the lateral sway of the gait cancels whatever its phase. Choices measured
        to fail on a straight walk (docs/design.md, "Objective"): the instantaneous velocity
        of (17) makes the yaw follow the sway (±5°); windows reaching into the plan lean
        towards the last foot, where the plan always stops (yaw rocking -14°/+1°); the past
        cycle alone is neutrally stable, so the start's lateral transient left a steady 1°
        heading. The reference share restores the heading. Until the controller has seen a
        cycle, the reference stands in.

        Args:
            state: (2, 3) current state.
            past_com: (2,) CoM ``2 S`` samples ago [m], or ``None``.
            reference_velocity: (2,) [m/s].

        Returns:
            (2,) velocity [m/s].
        """
        ref = np.asarray(reference_velocity, dtype=float)
        if past_com is None:
            return ref
        cycle = 2 * self.settings.samples_per_step * self.settings.sampling_time
        beta = self.settings.weights.heading_reference
        return (1.0 - beta) * (state[:, 0] - past_com) / cycle + beta * ref

    def true_margins(
        self, phase: int, state: np.ndarray, support: Support, iterate: Iterate
    ) -> dict[str, np.ndarray]:
        """Margins of the original constraints (2), (6), (10), (15) at an iterate [m].

        Returns:
            Per family (``"cop"``, ``"com"``, ``"crossing"``, ``"capture"``) the margins
            ``b - d(θ + o)ᵀ (q - s)`` of its rows, non-negative where satisfied.
        """
        t = self._true_templates[(phase, support.side)]
        A = np.zeros((t.n_rows, self.layout.size), order="F")  # as in a build
        lower = np.empty(t.n_rows)
        upper = np.empty(t.n_rows)
        angle = np.concatenate([[support.yaw], iterate.yaws])
        fill_footstep_rows(t, self.layout, A, lower, upper, angle, state, support, iterate)
        az = A @ iterate.vector()
        margin = np.minimum(upper - az, az - lower)
        return {name: margin[rows] for name, rows in t.family_rows.items()}

    def com(self, state: np.ndarray, iterate: Iterate) -> np.ndarray:
        """(N, 2) CoM of an iterate at samples 1..N [m]."""
        return self.pred.pos_state @ state.T + self.pred.pos_jerk @ iterate.jerk

    def trajectory(self, state: np.ndarray, iterate: Iterate) -> IterateTrajectory:
        """CoM, velocity, acceleration, CoP (samples 1..N) and terminal capture point."""
        p = self.pred
        jerk = iterate.jerk  # (N, 2)
        com = p.pos_state @ state.T + p.pos_jerk @ jerk
        vel = p.vel_state @ state.T + p.vel_jerk @ jerk
        acc = p.acc_state @ state.T + p.acc_jerk @ jerk
        cop = p.cop_state @ state.T + p.cop_jerk @ jerk
        capture = state @ p.capture_state + p.capture_jerk @ jerk
        return IterateTrajectory(com, vel, acc, cop, capture)
