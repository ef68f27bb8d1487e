"""The objective (17) of the walking OCP, Gauss-Newton in the footstep yaws.

Per axis, the velocity, CoP-to-foot-centre, jerk and terminal terms are linear least squares
in that axis' jerks and step coordinates, and their Hessian depends only on the step phase:
it and its inverse Cholesky factor are computed once per phase. Only the yaw block (the
linearised alignment term and a small regularisation) changes from build to build.
"""

from __future__ import annotations

import numpy as np

from steprot.mpc import kernels
from steprot.mpc.layout import Layout
from steprot.mpc.model import Prediction
from steprot.mpc.schedule import step_of_sample
from steprot.mpc.settings import MPCSettings


class PhaseObjective:
    """Phase-dependent part of the objective over the decision vector ``z``.

    Attributes:
        phase: Samples elapsed in the current support phase.
        step: (N,) footstep index under each sample (0 = fixed support).
        hessian: (n, n) Hessian with an empty yaw block.
        factor: (n, n) upper-triangular ``R⁻¹`` of ``hessian`` (yaw block empty).
        grad_state: (N + J, 3) gradient of one axis per unit initial state of that axis.
        grad_support: (N + J,) gradient per unit support-foot coordinate.
        grad_reference: (N + J,) gradient per unit reference velocity.
    """

    def __init__(self, settings: MPCSettings, pred: Prediction, layout: Layout, phase: int):
        n, j = settings.horizon, settings.free_steps
        w = settings.weights
        self.phase = phase
        self.step = step_of_sample(phase, n, settings.samples_per_step, j)
        on_free = self.step > 0
        select = np.zeros((n, j))  # picks s_j of each sample's free footstep
        select[np.nonzero(on_free)[0], self.step[on_free] - 1] = 1.0
        # Residual maps over one axis' variables [jerks (N), steps (J)].
        vel = np.hstack([pred.vel_jerk, np.zeros((n, j))])
        cop = np.hstack([pred.cop_jerk, -select])
        term = np.concatenate([pred.cop_jerk[-1] - pred.capture_jerk, np.zeros(j)])
        hess_axis = (
            w.velocity * vel.T @ vel + w.cop * cop.T @ cop + w.terminal * np.outer(term, term)
        )
        hess_axis[:n, :n] += w.jerk * np.eye(n)
        factor_axis = np.linalg.inv(np.linalg.cholesky(hess_axis).T)
        m = layout.axis_size
        self.hessian = np.zeros((layout.size, layout.size))
        self.factor = np.zeros((layout.size, layout.size))
        for axis in range(2):
            block = slice(axis * m, (axis + 1) * m)
            self.hessian[block, block] = hess_axis
            self.factor[block, block] = factor_axis
        self.grad_state = (
            w.velocity * vel.T @ pred.vel_state
            + w.cop * cop.T @ pred.cop_state
            + w.terminal * np.outer(term, pred.cop_state[-1] - pred.capture_state)
        )
        self.grad_support = -w.cop * cop.T @ (~on_free).astype(float)
        self.grad_reference = -w.velocity * vel.T @ np.ones(n)
        self._layout = layout
        self._alignment = w.alignment * settings.samples_per_step
        self._regularisation = w.yaw_regularisation

    def build(
        self,
        state: np.ndarray,
        support_position: np.ndarray,
        reference_velocity: np.ndarray,
        yaws: np.ndarray,
        heading_velocity: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Hessian, gradient and Hessian factor of (17) at an iterate.

        The alignment residual ``cos θ_j v̄_y - sin θ_j v̄_x`` of each free step is linearised
        in ``θ_j`` at the iterate's yaw, with ``v̄`` the heading velocity (see
        :meth:`steprot.mpc.qp.QPBuilder.heading_velocity`): the feet follow the motion, the
        motion is not bent towards the feet. It counts once per sample of a step.

        Args:
            state: (2, 3) initial CoM state.
            support_position: (2,) fixed support foot [m].
            reference_velocity: (2,) [m/s].
            yaws: (J,) the iterate's yaws [rad].
            heading_velocity: (2,) velocity the feet align with [m/s].

        Returns:
            ``(H, g, R⁻¹)``.
        """
        g = np.empty(self._layout.size)
        H = self.hessian.copy()
        factor = self.factor.copy(order="F")  # its own yaw diagonal (set below)
        kernels.fill_objective(
            self.grad_state,
            self.grad_support,
            self.grad_reference,
            state,
            support_position,
            reference_velocity,
            yaws,
            heading_velocity,
            self._alignment,
            self._regularisation,
            g,
            H,
            factor,
        )
        return H, g, factor
