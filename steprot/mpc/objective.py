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
        self.hessian, self.factor = _blocks(hess_axis, layout)
        # The same with the footstep reference (used under a heading only).
        self._footstep = settings.footstep_weight
        with_steps = hess_axis.copy()
        with_steps[n:, n:] += self._footstep * np.eye(j)
        self._footstep_blocks = _blocks(with_steps, layout)
        self._step_time = settings.samples_per_step * settings.sampling_time
        self._footstep_offset = settings.footstep_offset
        # The velocity term tracks the scaled reference; the strides are the reference's,
        # within what the robot can follow.
        self._footstep_scale = 1.0 / settings.reference_gain
        self._footstep_reach = (
            _or_inf(settings.footstep_forward),
            _or_inf(settings.footstep_backward),
            _or_inf(settings.footstep_lateral),
        )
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
        support_side: int = 1,
        footsteps: float | None = None,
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
            support_side: Side of the support foot (+1 left, -1 right).
            footsteps: The step's heading [rad], under which the footstep reference counts
                (when :attr:`MPCSettings.footstep_weight` is positive); ``None``: it does not.

        Returns:
            ``(H, g, R⁻¹)``.
        """
        held = footsteps is not None and self._footstep > 0.0
        hessian, factor0 = self._footstep_blocks if held else (self.hessian, self.factor)
        g = np.empty(self._layout.size)
        H = hessian.copy()
        factor = factor0.copy(order="F")  # its own yaw diagonal (set below)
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
        if held and footsteps is not None:
            self._add_footstep_reference(
                g, support_position, support_side, reference_velocity, yaws, footsteps
            )
        return H, g, factor

    def _add_footstep_reference(
        self,
        g: np.ndarray,
        support_position: np.ndarray,
        support_side: int,
        reference_velocity: np.ndarray,
        yaws: np.ndarray,
        heading: float,
    ) -> None:
        """Gradient of ``w_s |s_j - (s_0 + Σ_{i<=j} T R(θ_i) v + (σ_j - σ_0) a n_j)|²``.

        ``v`` is the reference in the heading's frame, scaled along its direction into the
        box of :attr:`MPCSettings.footstep_forward`, ``footstep_backward`` and
        ``footstep_lateral`` (uncapped, fast walks were asked strides the CoM box (10)
        cannot follow, and fell), so each stride turns with its foot's yaw ``θ_i`` (the
        iterate's), and ``n_j = (-sin θ_j, cos θ_j)``. Anchored at the
        support foot, not at the CoM: targets that follow the CoM's sway follow the motion
        actually reached, and the drift settles short of the reference (docs/decisions.md).
        """
        j = yaws.shape[0]
        sides = support_side * (-1.0) ** np.arange(1, j + 1)
        cos, sin = np.cos(yaws), np.sin(yaws)
        normal = np.stack([-sin, cos], axis=1)
        world = self._footstep_scale * np.asarray(reference_velocity, dtype=float)
        ch, sh = np.cos(heading), np.sin(heading)
        fwd, left = ch * world[0] + sh * world[1], -sh * world[0] + ch * world[1]
        fwd, left = _within_reach(fwd, left, self._footstep_reach)
        strides = self._step_time * np.stack([cos * fwd - sin * left, sin * fwd + cos * left], 1)
        target = (
            np.asarray(support_position, dtype=float)[None, :]
            + np.cumsum(strides, axis=0)
            + ((sides - support_side) * self._footstep_offset)[:, None] * normal
        )
        for axis in range(2):
            g[self._layout.step(axis)] -= self._footstep * target[:, axis]


def _or_inf(limit: float | None) -> float:
    """A cap of :class:`MPCSettings`, ``inf`` for none [m/s]."""
    return float("inf") if limit is None else limit


def _within_reach(
    fwd: float, left: float, reach: tuple[float, float, float]
) -> tuple[float, float]:
    """``(fwd, left)`` scaled along its direction into the box ``reach`` [m/s].

    ``reach`` is ``(forward, backward, lateral)``, each positive or ``inf``.
    """
    forward, backward, lateral = reach
    scale = 1.0
    along = forward if fwd > 0.0 else backward
    if abs(fwd) > along:
        scale = along / abs(fwd)
    if abs(left) * scale > lateral:
        scale = lateral / abs(left)
    return fwd * scale, left * scale


def _blocks(hess_axis: np.ndarray, layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """The (n, n) Hessian of both axes' blocks and its ``R⁻¹`` (yaw block empty)."""
    factor_axis = np.linalg.inv(np.linalg.cholesky(hess_axis).T)
    m = layout.axis_size
    hessian = np.zeros((layout.size, layout.size))
    factor = np.zeros((layout.size, layout.size))
    for axis in range(2):
        block = slice(axis * m, (axis + 1) * m)
        hessian[block, block] = hess_axis
        factor[block, block] = factor_axis
    return hessian, factor
