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

from dataclasses import dataclass

import numpy as np

from steprot.geometry.rotation import wrap_angle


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
        c, s = np.cos(yaw), np.sin(yaw)
        along = c * reference[:, 0] + s * reference[:, 1]
        across = -s * reference[:, 0] + c * reference[:, 1]
        along = np.clip(self.longitudinal_gain * along, -self.backward_speed, self.forward_speed)
        across = np.clip(self.lateral_gain * across, -self.lateral_speed, self.lateral_speed)
        return np.column_stack([c * along - s * across, s * along + c * across])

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
        refs = np.asarray(references, dtype=float)
        n = refs.shape[0]
        pos = np.repeat(np.asarray(p_world_com, dtype=float)[None], n, axis=0)
        vel = np.repeat(np.asarray(v_world_com, dtype=float)[None], n, axis=0)
        mean = vel.copy()
        theta = np.full(n, float(yaw))
        positions = np.empty((n, times.shape[0], 2))
        yaws = np.empty((n, times.shape[0]))
        beta = self.heading_reference
        previous = 0.0
        for i, t in enumerate(times):
            dt = float(t) - previous
            previous = float(t)
            heading = (1.0 - beta) * mean + beta * refs
            target = np.arctan2(heading[:, 1], heading[:, 0])
            # sin² alignment: the feet turn to the nearer of the heading and its opposite.
            error = wrap_angle(target - theta)
            error = np.where(np.abs(error) > 0.5 * np.pi, wrap_angle(error - np.pi), error)
            moving = np.hypot(heading[:, 0], heading[:, 1]) > 1e-6
            step = self.turn_rate * dt
            theta = theta + np.where(moving, np.clip(error, -step, step), 0.0)
            goal = self.reached_velocity(theta, refs)
            vel = vel + min(1.0, dt / self.velocity_lag) * (goal - vel)
            mean = mean + min(1.0, dt / self.cycle_lag) * (vel - mean)
            pos = pos + dt * vel
            positions[:, i] = pos
            yaws[:, i] = theta
        return Rollout(np.asarray(times, dtype=float), positions, yaws)
