"""How the MPC-driven robot follows a constant reference velocity: the navigator's robot model.

The walking MPC tracks its reference velocity only partly and only in the direction its feet
point: the feet turn through the alignment term alone, towards the heading velocity
``(1 - β) v̄ + β ċ_ref`` (``v̄`` the CoM's mean velocity over the last gait cycle, see
:meth:`steprot.mpc.qp.QPBuilder.heading_velocity`), at most ``Δθ/2`` per step, and
``sin²`` alignment is indifferent to walking forwards or backwards. In the feet's frame the
robot reaches a share of the reference (the gains) up to a forward, backward and a much
smaller lateral speed. This module rolls that out for many candidate references at once,
as a unicycle with a reverse gear, a lateral creep and first-order velocity lags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class Rollout:
    """Predicted robot motion under each candidate reference.

    Attributes:
        times: (T,) prediction times from now [s].
        positions: (C, T, 2) CoM positions [m].
        yaws: (C, T) feet yaw [rad].
    """

    times: np.ndarray
    positions: np.ndarray
    yaws: np.ndarray


@dataclass(frozen=True)
class MotionModel:
    """Parameters of the reduced robot model a navigator predicts with.

    Attributes:
        turn_rate: Largest rate of the feet yaw [rad/s], ``Δθ / 2`` per step.
        forward_speed: Largest speed along the feet [m/s].
        backward_speed: Largest speed against the feet [m/s].
        lateral_speed: Largest speed across the feet [m/s].
        longitudinal_gain: Share of the reference's component along the feet reached.
        lateral_gain: Share of the reference's component across the feet reached.
        heading_reference: Share ``β`` of the reference in the heading velocity.
        velocity_lag: Time constant of the CoM velocity [s].
        cycle_lag: Time constant standing in for the gait cycle's mean velocity [s].
    """

    turn_rate: float
    forward_speed: float
    backward_speed: float
    lateral_speed: float
    longitudinal_gain: float
    lateral_gain: float
    heading_reference: float
    velocity_lag: float
    cycle_lag: float

    def reached_velocity(self, yaw: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """Velocity the MPC settles at for a reference, the feet held at a yaw.

        Args:
            yaw: (C,) feet yaw [rad].
            reference: (C, 2) world-frame reference velocities [m/s].

        Returns:
            (C, 2) world-frame velocities [m/s].
        """
        yaw = np.asarray(yaw, dtype=float).reshape(-1)
        reference = np.asarray(reference, dtype=float).reshape(-1, 2)
        out = np.empty((yaw.shape[0], 2))
        for k in range(yaw.shape[0]):
            out[k] = _reached(yaw[k], reference[k, 0], reference[k, 1], self._params())
        return out

    def _params(self) -> np.ndarray:
        """The parameters in the order the compiled kernels read them."""
        return np.array(
            [
                self.turn_rate,
                self.forward_speed,
                self.backward_speed,
                self.lateral_speed,
                self.longitudinal_gain,
                self.lateral_gain,
                self.heading_reference,
                self.velocity_lag,
                self.cycle_lag,
            ]
        )

    def rollout(
        self,
        p_world_com: np.ndarray,
        v_world_com: np.ndarray,
        yaw: float,
        references: np.ndarray,
        times: np.ndarray,
    ) -> Rollout:
        """Roll the model out under constant references.

        Args:
            p_world_com: (2,) CoM position now [m].
            v_world_com: (2,) CoM velocity now, best the mean over the last gait cycle
                (the instantaneous velocity sways) [m/s].
            yaw: Feet (support foot) yaw now [rad].
            references: (C, 2) candidate world-frame reference velocities, each held over
                the horizon [m/s].
            times: (T,) increasing prediction times from now [s].

        Returns:
            The :class:`Rollout`.
        """
        refs = np.ascontiguousarray(references, dtype=float).reshape(-1, 2)
        times = np.ascontiguousarray(times, dtype=float).reshape(-1)
        p0 = np.ascontiguousarray(p_world_com, dtype=float).reshape(2)
        v0 = np.ascontiguousarray(v_world_com, dtype=float).reshape(2)
        positions, yaws = _rollout(p0, v0, float(yaw), refs, times, self._params())
        return Rollout(times, positions, yaws)


# The rollout steps 25 times over a few dozen candidates at every MPC step: as NumPy
# expressions on (C,) arrays that was some 2 ms, a tenth of the whole-body loop's time, so
# it is compiled (Numba, cached on disk like steprot.mpc.kernels). The arithmetic is the
# model's, written once per candidate.


# Indices into MotionModel._params().
(
    _TURN_RATE,
    _FORWARD,
    _BACKWARD,
    _LATERAL,
    _LONGITUDINAL_GAIN,
    _LATERAL_GAIN,
    _HEADING_REFERENCE,
    _VELOCITY_LAG,
    _CYCLE_LAG,
) = range(9)


@njit(cache=True)
def _wrap(angle: float) -> float:  # pragma: no cover - compiled
    """Wrap an angle to ``[-pi, pi)`` [rad], as :func:`steprot.geometry.rotation.wrap_angle`."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _reached(
    yaw: float, ref_x: float, ref_y: float, params: np.ndarray
) -> tuple[float, float]:  # pragma: no cover - compiled
    """World velocity reached for a reference with the feet at ``yaw`` (see the method)."""
    c, s = math.cos(yaw), math.sin(yaw)
    along = params[_LONGITUDINAL_GAIN] * (c * ref_x + s * ref_y)
    across = params[_LATERAL_GAIN] * (-s * ref_x + c * ref_y)
    along = min(max(along, -params[_BACKWARD]), params[_FORWARD])
    across = min(max(across, -params[_LATERAL]), params[_LATERAL])
    return c * along - s * across, s * along + c * across


@njit(cache=True)
def _rollout(
    p0: np.ndarray,
    v0: np.ndarray,
    yaw: float,
    refs: np.ndarray,
    times: np.ndarray,
    params: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """(C, T, 2) positions and (C, T) feet yaws of :meth:`MotionModel.rollout`."""
    n, n_times = refs.shape[0], times.shape[0]
    positions = np.empty((n, n_times, 2))
    yaws = np.empty((n, n_times))
    beta = params[_HEADING_REFERENCE]
    for k in range(n):
        px, py = p0[0], p0[1]
        vx, vy = v0[0], v0[1]
        mx, my = vx, vy
        theta = yaw
        previous = 0.0
        for i in range(n_times):
            dt = times[i] - previous
            previous = times[i]
            hx = (1.0 - beta) * mx + beta * refs[k, 0]
            hy = (1.0 - beta) * my + beta * refs[k, 1]
            # sin² alignment: the feet turn to the nearer of the heading and its opposite.
            error = _wrap(math.atan2(hy, hx) - theta)
            if abs(error) > 0.5 * math.pi:
                error = _wrap(error - math.pi)
            if math.hypot(hx, hy) > 1e-6:
                step = params[_TURN_RATE] * dt
                theta = theta + min(max(error, -step), step)
            gx, gy = _reached(theta, refs[k, 0], refs[k, 1], params)
            lag = min(1.0, dt / params[_VELOCITY_LAG])
            vx, vy = vx + lag * (gx - vx), vy + lag * (gy - vy)
            lag = min(1.0, dt / params[_CYCLE_LAG])
            mx, my = mx + lag * (vx - mx), my + lag * (vy - my)
            px, py = px + dt * vx, py + dt * vy
            positions[k, i, 0] = px
            positions[k, i, 1] = py
            yaws[k, i] = theta
    return positions, yaws
