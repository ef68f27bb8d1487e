"""The walking MPC: a Newton loop of QPs with rotation intervals updated by eq. (19)."""

from __future__ import annotations

import logging
import math
import time
from collections import deque
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from steprot.geometry.constraints import Side
from steprot.geometry.rotation import wrap_angle
from steprot.mpc.diagnosis import diagnose
from steprot.mpc.layout import Iterate, Support
from steprot.mpc.model import cop as cop_of
from steprot.mpc.pedestrians import pedestrians_in_view
from steprot.mpc.plan import Footstep, IterateReport, Plan, QPStatus, Violations
from steprot.mpc.qp import QP, QPBuilder
from steprot.mpc.relaxation import (
    BALANCE,
    buffer_pedestrians,
    soften,
    soften_pedestrians,
    without,
)
from steprot.mpc.schedule import step_start_sample
from steprot.mpc.settings import MPCSettings
from steprot.mpc.solvers import QPResult, solve

log = logging.getLogger(__name__)

QPObserver = Callable[[QP, QPResult], None]

_LOCK_BAND = 1e-9  # [m, rad] half-width of a locked variable's bounds
_TURNING_SPEED = 0.3  # [m/s] the alignment's strength for a heading target (turn in place)
_TURN_AHEAD = math.pi / 4  # [rad] farthest a heading target is aimed ahead of the support


_HELD_HEADING = math.radians(2.0)
"""[rad] A heading at most this far from the support foot's yaw is held: the footstep
reference of :attr:`MPCSettings.footstep_weight` counts."""


class _Problem(NamedTuple):
    """The inputs of one MPC step, shared by its Newton iterations.

    A named tuple: it is made at every step, inside the timed build.
    """

    phase: int
    state: np.ndarray  # (2, 3)
    support: Support
    reference: np.ndarray  # (2,) [m/s]
    iterate: Iterate  # the warm start (or the cold guess)
    warm: bool
    intervals: np.ndarray  # (J, 2) rotation intervals around the warm start
    first_step: tuple[np.ndarray, np.ndarray] | None  # step lock / retarget box
    pedestrians: np.ndarray  # (K_fov, N, 2) predicted, in view
    heading: np.ndarray  # (2,) velocity the feet align with [m/s]
    held: float | None  # the heading given [rad]: the footstep reference counts


class _Newton(NamedTuple):
    """What a step's Newton iterations gave."""

    reports: list[IterateReport]
    solution: Iterate | None  # the last iterate whose QP had a solution
    intervals: np.ndarray  # its rotation intervals, else those of the last QP tried
    iterate: Iterate  # the last iterate the QPs were built around


class _Cut(NamedTuple):
    """A step cut short (``early_touchdown``): the phase it was planned at, its iterations."""

    phase: int
    newton: _Newton
    without_pedestrians: bool  # the last resort's rows: the crowd left out


class WalkingMPC:
    """Walking MPC choosing CoM jerks, footstep positions and yaws (paper §IV).

    The controller keeps the previous solution as the warm start (the first Newton iterate)
    of the next call, shifted by one sample, and by one footstep after a step switch.

    Args:
        settings: MPC settings (method ``safe`` or ``sqp``, Δθ, I, solver, …).
    """

    def __init__(self, settings: MPCSettings | None = None):
        self.settings = settings or MPCSettings()
        self.builder = QPBuilder(self.settings)
        self.layout = self.builder.layout
        st = self.settings
        # The reduced_distance fallback's distances, largest first (its QPs are the step's
        # own with the pedestrian half-planes at each distance in turn).
        self._fallback_distances = (
            st.fallback_distances() if st.fallback == "reduced_distance" else ()
        )
        self._sample_times = st.sampling_time * np.arange(1, st.horizon + 1)
        self._no_guess = np.zeros((st.horizon, 2))  # no pedestrian in view: nothing to linearise
        self.qp_observers: list[QPObserver] = []
        """Called with every QP and its result (inspection, benchmarks, tests)."""
        # Last solution: (phase it was computed at, solution, failed calls since then).
        self._previous: tuple[int, Iterate, int] | None = None
        # The CoM states the last solution planned (sample 0: the state it started from).
        self._planned: np.ndarray | None = None
        # CoM at the last 2 S calls, oldest first, for the heading of the alignment term.
        self._past_com: deque[np.ndarray] = deque(maxlen=2 * self.settings.samples_per_step)

    def reset(self) -> None:
        """Forget the warm start."""
        self._previous = None
        self._planned = None
        self._past_com.clear()

    # ------------------------------------------------------------------ warm start
    def _warm_start(
        self, phase: int, support: Support, reference_velocity: np.ndarray
    ) -> tuple[Iterate, bool]:
        """First Newton iterate: the last solution shifted to now, else a cold guess.

        Calls are one sample apart; after infeasible calls the last solution is shifted by
        as many samples as have passed (the robot was executing it meanwhile).
        """
        st = self.settings
        prev = self._previous
        if prev is not None:
            phase0, old, calls = prev
            age = calls + 1  # samples since that solution
            elapsed = phase0 + age
            switches = elapsed // st.samples_per_step
            if (
                elapsed % st.samples_per_step == phase
                and switches <= st.free_steps - 1
                and (age < st.horizon)
            ):
                jerk = np.vstack([old.jerk[age:], np.repeat(old.jerk[-1:], age, axis=0)])
                steps, yaws = old.steps, old.yaws
                for _ in range(switches):  # free step 1 became the support
                    last = steps[-1] + (steps[-1] - steps[-2]) if len(steps) > 1 else steps[-1]
                    steps = np.vstack([steps[1:], last[None, :]])
                    yaws = np.concatenate([yaws[1:], yaws[-1:]])
                return Iterate(jerk=jerk, steps=steps.copy(), yaws=yaws.copy()), True
        # Cold start: zero jerk, feet alternating at the minimal separation, advanced at the
        # reference velocity, all with the support foot's yaw.
        j = np.arange(1, st.free_steps + 1)
        lateral = np.array([-np.sin(support.yaw), np.cos(support.yaw)])  # towards the left
        half_sep = 0.5 * st.robot.separation
        centre = support.position - support.side * half_sep * lateral
        sides = support.side * (-1.0) ** j  # side of each free step
        steps = (
            centre
            + np.outer(sides * half_sep, lateral)
            + np.outer(j * st.step_duration, reference_velocity)
        )
        return Iterate(
            jerk=np.zeros((st.horizon, 2)), steps=steps, yaws=np.full(st.free_steps, support.yaw)
        ), False

    # ------------------------------------------------------------------ step
    def step(
        self,
        state: npt.ArrayLike,
        support: Footstep,
        phase: int,
        reference_velocity: npt.ArrayLike,
        *,
        pedestrian_positions: npt.ArrayLike | None = None,
        pedestrian_velocities: npt.ArrayLike | None = None,
        time_s: float = 0.0,
        heading: float | None = None,
        side_steps: bool = True,
    ) -> Plan:
        """Run the I Newton iterations of one MPC step.

        An infeasible or failed QP ends the loop; the plan then holds the last iterate that
        had a solution (``feasible`` is False when none had). It is never raised.

        Args:
            state: (2, 3) CoM state (per axis position, velocity, acceleration).
            support: Current support foot (footstep 0, fixed).
            phase: Samples elapsed since the support foot was entered, ``0..S-1``.
            reference_velocity: (2,) CoM reference velocity ``ċ_ref`` [m/s].
            pedestrian_positions: (K, 2) pedestrians now [m]; only those within the field of
                view count.
            pedestrian_velocities: (K, 2) their constant velocities [m/s].
            time_s: Time of ``state`` [s], recorded in the plan.
            heading: A yaw the feet should turn to [rad] (e.g. to turn in place, where the
                velocity gives none); ``None``: the feet align with the motion (17).
            side_steps: Whether the footstep reference
                (:attr:`~steprot.mpc.settings.MPCSettings.footstep_weight`) may count under a
                held ``heading``: a reference that is the user's own velocity with the feet
                held forward (a script's walk segment), not one a navigator chose or a goto
                that faces its way.

        Returns:
            The :class:`Plan`.
        """
        problem, prep = self._problem(
            state,
            support,
            phase,
            reference_velocity,
            pedestrian_positions,
            pedestrian_velocities,
            heading,
            side_steps,
        )
        newton = self._buffered(problem, prep, time_s) or self._newton_loop(problem, prep, time_s)
        solution, plan_intervals = newton.solution, newton.intervals
        relaxed = False
        if solution is None and self.settings.fallback == "soft_pedestrians":
            solution = self._soft_solution()
            relaxed = solution is not None
        elif solution is None and self._fallback_distances:
            # The same iterations at each lower distance in turn, down to
            # fallback_distance: the first with a plan keeps the most room the state allows.
            # Their QPs are not the step's: its reports (the infeasibility count, the
            # diagnosis) stay those of the true D.
            closer = self._largest_distance_plan(problem, prep, time_s)
            if closer is not None:
                solution, plan_intervals, relaxed = closer.solution, closer.intervals, True
        without_pedestrians = False
        if (
            solution is None
            and self.settings.last_resort == "no_pedestrians"
            and problem.pedestrians.shape[0]
        ):
            # The same iterations without the crowd, balance and footsteps as they are; like
            # the fallback's, these QPs are not the step's.
            alone = problem._replace(pedestrians=problem.pedestrians[:0])
            walk_on = self._newton_loop(alone, prep, time_s, the_steps=False)
            if walk_on.solution is not None:
                solution, plan_intervals = walk_on.solution, walk_on.intervals
                relaxed = without_pedestrians = True
        cut = 0
        st = self.settings
        pushed = solution is None and self._pushed(problem.state)
        if pushed and st.early_touchdown is not None:
            quick = self._cut_step(problem, prep, time_s)
            if quick is not None:
                cut, phase = quick.phase - phase, quick.phase
                solution, plan_intervals = quick.newton.solution, quick.newton.intervals
                relaxed = without_pedestrians = quick.without_pedestrians
        if solution is None and pushed and st.soft_balance is not None:
            solution = self._soft_balance_solution()
            relaxed = solution is not None
        if solution is not None:
            self._previous = (phase, solution, 0)
            plan_iterate = solution
        else:
            if self._previous is not None:
                p0, old, age = self._previous
                self._previous = (p0, old, age + 1)
            plan_iterate = newton.iterate
        plan = self._plan(
            time_s,
            phase,
            problem.state,
            problem.support,
            plan_iterate,
            plan_intervals,
            newton.reports,
            solution is not None and not relaxed,
            relaxed,
            without_pedestrians,
            cut,
        )
        if solution is not None:
            self._planned = plan.states
        return plan

    def _buffered(self, problem: _Problem, prep: float, time_s: float) -> _Newton | None:
        """The step's iterations at ``D + pedestrian_buffer``, when they have a plan.

        With a ``pedestrian_buffer_weight`` the buffer's half-planes are soft and those at
        ``D`` hard, in one QP: it has a plan exactly when ``D`` has one.

        ``None`` without a buffer, without pedestrians in view, or when that plan is not to
        be had: the step is then solved at ``D``, whose QPs are its own (so these are not
        diagnosed, and an infeasible one is not counted).
        """
        st = self.settings
        if not st.pedestrian_buffer or not problem.pedestrians.shape[0]:
            return None
        soft = st.pedestrian_buffer_weight is not None
        roomy = self._newton_loop(
            problem,
            prep,
            time_s,
            distance=None if soft else st.safety_distance + st.pedestrian_buffer,
            the_steps=False,
            soft_buffer=soft,
        )
        return roomy if roomy.solution is not None else None

    def _largest_distance_plan(
        self, problem: _Problem, prep: float, time_s: float
    ) -> _Newton | None:
        """The step's iterations at the largest of the fallback's distances with a plan.

        Whether the first QP has a solution depends on the distance only through its
        pedestrian rows' bounds, which a smaller distance loosens: the distances with a plan
        are the tail of the descending list, found by bisection (at most 4 of 10 tried).
        """
        distances = self._fallback_distances
        lo, hi, best = 0, len(distances), None
        while lo < hi:
            mid = (lo + hi) // 2
            newton = self._newton_loop(
                problem, prep, time_s, distance=distances[mid], the_steps=False
            )
            if newton.solution is not None:
                best, hi = newton, mid
            else:
                lo = mid + 1
        return best

    def _cut_step(self, problem: _Problem, prep: float, time_s: float) -> _Cut | None:
        """The step's QPs with its touchdown 1, 2, … samples sooner (``early_touchdown``).

        Every balance and footstep constraint is kept, the first free step freed of the
        step lock and the retarget box (it has to move to catch the CoM), the pedestrian
        rows left out when the last resort gives them up. Like the fallback's, these QPs
        are not the step's own.

        Returns:
            The first cut with a solution, ``None`` when none has one.
        """
        st = self.settings
        assert st.early_touchdown is not None
        alone = st.last_resort == "no_pedestrians" and bool(problem.pedestrians.shape[0])
        base = problem._replace(first_step=None)
        if alone:
            base = base._replace(pedestrians=problem.pedestrians[:0])
        for phase in range(problem.phase + 1, st.samples_per_step - st.early_touchdown + 1):
            trial = base._replace(phase=phase)
            newton = self._newton_loop(trial, prep, time_s, the_steps=False)
            if newton.solution is not None:
                return _Cut(phase, newton, alone)
        return None

    def _pushed(self, state: np.ndarray) -> bool:
        """Whether a step without a plan was pushed off the last plan.

        When the capture point of ``state`` is more than
        :attr:`~steprot.mpc.settings.MPCSettings.soft_balance` from the one the last plan
        predicted for now, or there is no last plan; without ``soft_balance``, always. Then
        ``early_touchdown`` cuts the step and ``soft_balance`` plans with soft balance rows;
        a step the crowd leaves without a plan, on its plan, keeps the paper's rule.
        """
        threshold = self.settings.soft_balance
        if threshold is None:
            return True
        if self._planned is None or self._previous is None:
            return True
        samples = self._previous[2] + 1  # since the last plan started
        if samples >= len(self._planned):
            return True
        omega = self.settings.robot.omega
        predicted = self._planned[samples]
        error = (state[:, 0] - predicted[:, 0]) + (state[:, 1] - predicted[:, 1]) / omega
        return bool(np.hypot(*error) > threshold)

    def _problem(
        self,
        state: npt.ArrayLike,
        support: Footstep,
        phase: int,
        reference_velocity: npt.ArrayLike,
        pedestrian_positions: npt.ArrayLike | None,
        pedestrian_velocities: npt.ArrayLike | None,
        heading_target: float | None = None,
        side_steps: bool = True,
    ) -> tuple[_Problem, float]:
        """What every Newton iteration of this step shares: inputs, warm start, crowd.

        Returns:
            The problem and the time spent preparing what the QPs are built from (rotation
            intervals, step box, pedestrians in view, heading) [s], shared by the
            iterations' build times.
        """
        st = self.settings
        # Contiguous float arrays: the types the compiled row loops are loaded for.
        x0 = np.ascontiguousarray(state, dtype=float).reshape(2, 3)
        vref = np.ascontiguousarray(reference_velocity, dtype=float).reshape(2)
        sup = Support(
            np.ascontiguousarray(support.position, dtype=float),
            float(support.yaw),
            int(support.side),
        )
        peds = (
            np.zeros((0, 2))
            if pedestrian_positions is None
            else np.asarray(pedestrian_positions, dtype=float).reshape(-1, 2)
        )
        vels = (
            np.zeros_like(peds)
            if pedestrian_velocities is None
            else np.asarray(pedestrian_velocities, dtype=float).reshape(-1, 2)
        )
        iterate, warm = self._warm_start(phase, sup, vref)
        if not warm:
            self._past_com.clear()
        past = self._past_com
        past_com = past[0] if len(past) == past.maxlen else None
        past.append(x0[:, 0].copy())
        t0 = time.perf_counter()
        intervals = self._intervals(sup.yaw, iterate.yaws)
        first_step = self._first_step_box(phase, iterate, intervals[0]) if warm else None
        in_view = pedestrians_in_view(x0[:, 0], peds, vels, self._sample_times, st.fov_radius)
        if heading_target is None:
            heading = self.builder.heading_velocity(x0, past_com, vref)  # iterate-independent
        else:  # the feet turn to it as they would to a walk at least this fast
            # The alignment residual sin(φ - θ) also vanishes facing away (φ + π): a target
            # more than 90° off would turn the feet the wrong way; aim at most 45° ahead.
            ahead = float(wrap_angle(heading_target - sup.yaw))
            aim = sup.yaw + max(-_TURN_AHEAD, min(_TURN_AHEAD, ahead))
            speed = max(float(np.hypot(vref[0], vref[1])), _TURNING_SPEED)
            heading = speed * np.array([np.cos(aim), np.sin(aim)])
        # The footstep reference holds strides along a heading the feet face already; while
        # they turn to it, it does not count (its strides drifted a turning walk sideways).
        held = (
            heading_target
            if side_steps
            and heading_target is not None
            and abs(float(wrap_angle(heading_target - sup.yaw))) <= _HELD_HEADING
            else None
        )
        prep = time.perf_counter() - t0
        # The velocity term tracks the reference scaled by its gain; the feet still align
        # with the reference as asked.
        tracked = vref * st.reference_gain if st.reference_gain != 1.0 else vref
        problem = _Problem(
            phase,
            x0,
            sup,
            tracked,
            iterate,
            warm,
            intervals,
            first_step,
            in_view,
            heading,
            held,
        )
        return problem, prep

    def _newton_loop(
        self,
        problem: _Problem,
        prep: float,
        time_s: float,
        *,
        distance: float | None = None,
        the_steps: bool = True,
        soft_buffer: bool = False,
    ) -> _Newton:
        """The step's I Newton iterations; an infeasible or failed QP ends them.

        ``distance`` (default: ``safety_distance``) is what the pedestrian half-planes keep;
        ``the_steps`` says whether the QPs are the step's own, see :meth:`_newton_iteration`;
        ``soft_buffer`` adds the soft half-planes of ``pedestrian_buffer_weight``.
        """
        iterate, intervals = problem.iterate, problem.intervals
        reports: list[IterateReport] = []
        solution: Iterate | None = None
        solved = intervals
        for i in range(self.settings.iterations):
            report, intervals, found = self._newton_iteration(
                problem,
                iterate,
                solution,
                i,
                prep,
                distance=distance,
                the_steps=the_steps,
                soft_buffer=soft_buffer,
            )
            reports.append(report)
            if found is None:
                log.debug("MPC at t=%.2f: QP %s", time_s, report.status.value)
                break
            iterate = solution = found
            solved = intervals
        return _Newton(reports, solution, solved if solution is not None else intervals, iterate)

    def _newton_iteration(
        self,
        problem: _Problem,
        iterate: Iterate,
        solution: Iterate | None,
        i: int,
        prep: float,
        *,
        distance: float | None = None,
        the_steps: bool = True,
        soft_buffer: bool = False,
    ) -> tuple[IterateReport, np.ndarray, Iterate | None]:
        """Build and solve the QP of iteration ``i`` around ``iterate``.

        ``distance`` (default: ``safety_distance``) is what its pedestrian half-planes keep
        (the fallback's lower distances). Only the step's own QPs
        (``the_steps``) are kept as the last QP and diagnosed: a fallback's or the last
        resort's are not, so the step's reports (the infeasibility count, the diagnosis)
        stay those of the true D. ``soft_buffer`` adds a soft copy of the pedestrian
        half-planes ``pedestrian_buffer`` further out, at ``pedestrian_buffer_weight``
        (:func:`~steprot.mpc.relaxation.buffer_pedestrians`).

        Returns:
            Its report, the rotation intervals it used and its solution (``None`` when the
            QP had none).
        """
        st = self.settings
        t0 = time.perf_counter()
        # (19): the intervals follow the previous Newton iterate.
        intervals = self._intervals(problem.support.yaw, iterate.yaws) if i else problem.intervals
        x0 = problem.state
        if not problem.pedestrians.shape[0]:
            guess = self._no_guess
        elif problem.warm or solution is not None:
            guess = self.builder.com(x0, iterate)
        else:  # first call: extrapolate the CoM at the reference velocity (docs/design.md)
            guess = x0[:, 0] + self._sample_times[:, None] * problem.reference
        qp = self.builder.build(
            problem.phase,
            x0,
            problem.support,
            problem.reference,
            intervals,
            iterate,
            problem.pedestrians,
            guess,
            problem.heading,
            first_step=problem.first_step,
            footsteps=problem.held,
            distance=distance,
        )
        if the_steps:
            self._last_qp = qp
        slacks = 0
        if soft_buffer:
            w = st.pedestrian_buffer_weight
            assert w is not None  # soft_buffer is asked for only with a weight
            b = st.pedestrian_buffer
            qp, slacks = buffer_pedestrians(qp, st.horizon, b, weight=w, quadratic=w)
        t1 = time.perf_counter()
        warm_z = iterate.vector() if st.screening is not None and not slacks else None
        result = solve(qp, st.solver, warm_start=warm_z, screening=st.screening)
        build_time = t1 - t0 + prep / st.iterations
        for observer in self.qp_observers:
            observer(qp, result)
        if result.status is not QPStatus.OPTIMAL or result.x is None:
            relaxed, diagnosis_time = self._diagnose(qp, result.status) if the_steps else ({}, 0.0)
            report = IterateReport(
                result.status,
                build_time,
                result.solve_time,
                qp.n_constraints,
                None,
                tuple(relaxed.items()),
                diagnosis_time,
            )
            return report, intervals, None
        found = Iterate.from_vector(result.x[: self.layout.size], self.layout)
        violations = self.violations(x0, problem.support, found, problem.phase)
        report = IterateReport(
            QPStatus.OPTIMAL, build_time, result.solve_time, qp.n_constraints, violations
        )
        return report, intervals, found

    def _soft_solution(self) -> Iterate | None:
        """The last QP with its pedestrian half-planes soft (balance kept hard), solved."""
        # Infeasible without any pedestrian (k = 0): nothing to soften.
        return self._solved(*soften_pedestrians(self._last_qp, self.settings.horizon))

    def _soft_balance_solution(self) -> Iterate | None:
        """The last QP with its balance rows soft (every other constraint hard), solved.

        Without its pedestrian rows when the last resort gives them up: balance comes first.
        """
        qp = self._last_qp
        if self.settings.last_resort == "no_pedestrians" and len(qp.rows.get("pedestrians", ())):
            qp = without(qp, ["pedestrians"])
        return self._solved(*soften(qp, BALANCE))

    def _solved(self, soft: QP, k: int) -> Iterate | None:
        """A softened QP's solution without its ``k`` slacks.

        ``None`` when nothing was softened (``k = 0``) or the QP has no solution.
        """
        if not k:
            return None
        result = solve(soft, self.settings.solver)
        if result.status is not QPStatus.OPTIMAL or result.x is None:
            return None
        return Iterate.from_vector(result.x[: self.layout.size], self.layout)

    def _diagnose(self, qp: QP, status: QPStatus) -> tuple[dict[str, float], float]:
        """An infeasible QP's least relaxation (family → amount), and the time it took."""
        if not self.settings.diagnose or status is not QPStatus.INFEASIBLE:
            return {}, 0.0
        found = diagnose(qp, solver=self.settings.solver, sufficiency=False)
        return found.relaxed, found.diagnosis_time

    def _first_step_box(
        self, phase: int, warm: Iterate, interval: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Bounds on the swinging foot's target ``(x, y, θ)`` around the last plan's.

        The step lock holds it for the last ``step_lock`` samples before touchdown (bounds
        ±1e-9, not a degenerate lb = ub); before that, ``step_retarget`` lets each coordinate
        of its position (a box, per axis) and ``step_retarget_yaw`` its yaw move by at most
        that much per MPC step once the swing has started (phase ≥ 1). The held yaw is
        clipped into the step's rotation ``interval`` (θ_lo, θ_hi): after infeasible calls
        across a step switch the interval is centred on the measured support yaw, and the
        old yaw may lie outside it.
        """
        st = self.settings
        yaw = min(max(float(warm.yaws[0]), float(interval[0])), float(interval[1]))
        last = np.array([*warm.steps[0], yaw])
        if st.samples_per_step - phase <= st.step_lock:
            return last - _LOCK_BAND, last + _LOCK_BAND
        if phase >= 1 and (st.step_retarget is not None or st.step_retarget_yaw is not None):
            move = np.inf if st.step_retarget is None else st.step_retarget
            turn = np.inf if st.step_retarget_yaw is None else st.step_retarget_yaw
            reach = np.array([move, move, turn])
            return last - reach, last + reach
        return None

    def _intervals(self, support_yaw: float, yaws: np.ndarray) -> np.ndarray:
        """Rotation intervals (19): θ_j in θ*_{j-1} ± Δθ/2, θ*_0 the support yaw; (J, 2)."""
        half = 0.5 * self.settings.dtheta
        centres = [support_yaw, *yaws[:-1].tolist()]
        return np.array([[c - half, c + half] for c in centres])

    # ------------------------------------------------------------------ checks
    def violations(
        self, state: np.ndarray, support: Support, iterate: Iterate, phase: int
    ) -> Violations:
        """Largest violation of the original nonlinear constraints (2), (6), (10), (15) [m].

        Evaluated with the iterate's actual yaws, not the intervals: the SQP's rows
        linearised at the iterate itself are exact there, so this is one vectorised build
        (:meth:`QPBuilder.true_margins`); the tests compute the same point by point from the
        geometry functions.
        """
        margins = self.builder.true_margins(phase, state, support, iterate)
        return Violations(**{k: float(max(0.0, -v.min())) for k, v in margins.items()})

    def _plan(
        self,
        time_s: float,
        phase: int,
        state: np.ndarray,
        support: Support,
        iterate: Iterate,
        intervals: np.ndarray,
        reports: list[IterateReport],
        feasible: bool,
        relaxed: bool = False,
        without_pedestrians: bool = False,
        cut: int = 0,
    ) -> Plan:
        st = self.settings
        traj = self.builder.trajectory(state, iterate)
        states = np.empty((st.horizon + 1, 2, 3))
        states[0] = state
        states[1:, :, 0] = traj.com
        states[1:, :, 1] = traj.com_velocity
        states[1:, :, 2] = traj.com_acceleration
        cop = np.vstack([cop_of(state, st.robot.com_height, st.robot.gravity), traj.cop])
        side0 = Side(support.side)
        feet = [
            Footstep(
                support.position.copy(),
                support.yaw,
                side0,
                (support.yaw, support.yaw),
                step_start_sample(phase, st.samples_per_step, 0),
            )
        ]
        for j in range(st.free_steps):
            feet.append(
                Footstep(
                    iterate.steps[j].copy(),
                    float(iterate.yaws[j]),
                    side0 if j % 2 else side0.other,
                    (float(intervals[j, 0]), float(intervals[j, 1])),
                    step_start_sample(phase, st.samples_per_step, j + 1),
                )
            )
        return Plan(
            time=time_s,
            phase=phase,
            states=states,
            cop=cop,
            jerk=iterate.jerk.copy(),
            footsteps=tuple(feet),
            sample_step=self.builder.step_of_sample(phase).copy(),
            iterates=tuple(reports),
            feasible=feasible,
            relaxed=relaxed,
            without_pedestrians=without_pedestrians,
            cut=cut,
        )


__all__ = ["WalkingMPC"]
