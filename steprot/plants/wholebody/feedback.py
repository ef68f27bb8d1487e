"""Capture-point (DCM) feedback on the IK's CoM target, walking and stopping.

The walker tracks the MPC's CoM through the IK; between MPC steps nothing else corrects the
robot, and an error of the pendulum's divergent component ``ξ = c + ċ/ω`` grows as ``e^{ωt}``
(≈ ×4 in half a step of Talos). :class:`DcmFeedback` moves the IK's CoM target against the
low-passed error of the measured ξ, proportionally: the walker hands it the IK's CoM without
the last correction (:attr:`DcmFeedback.offset`) as the base of the next MPC step, so the
correction is never integrated into the target.

:func:`partial_state` is the other half of the feedback: what the MPC is told of the measured
CoM state, most of a small error withheld, a stumble's excess passed on in full.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class PartialState(NamedTuple):
    """What :func:`partial_state` gives the MPC, and the error it was computed from."""

    state: np.ndarray  # (2, 3) per axis (c, ċ, c̈)
    capture_error: float  # [m] ‖Δξ‖ of the measured state against the nominal one


def partial_state(
    nominal: np.ndarray, measured: np.ndarray, share: float, limit: float, omega: float
) -> PartialState:
    """The CoM state the MPC starts from: ``nominal + K' (measured − nominal)``.

    ``K' = share`` while the capture-point error ``Δξ = Δc + Δċ/ω`` is at most ``limit``
    [m]; beyond it ``K' = share + (1 − share)(1 − limit/‖Δξ‖)``, so that the MPC is never
    kept more than ``(1 − share) · limit`` from the measured capture point and the excess
    reaches it in full. ``limit = inf``: ``K' = share`` always.

    Args:
        nominal: (2, 3) the executed plan's state now, per axis (c, ċ, c̈).
        measured: (2, 3) the measured state, per axis.
        share: ``K`` in [0, 1] (1: the measured state).
        limit: The capture-point error withheld at most, before scaling [m]; > 0 or inf.
        omega: The pendulum's ω = √(g/h) [1/s].
    """
    error = measured - nominal
    xi = float(np.hypot(*(error[:, 0] + error[:, 1] / omega)))
    gain = share
    if math.isfinite(limit) and xi > limit:
        gain += (1.0 - share) * (1.0 - limit / xi)
    return PartialState(nominal + gain * error, xi)


class DcmFeedback:
    """``offset = -k (ξ_measured - ξ_reference)``, low-passed, with a gain that slews.

    The gain changes (walking, stopping, fading out at the end of a stop) are slewed with the
    same time constant as the error, so that the IK's CoM target never jumps.

    Args:
        dt: Update period [s] (the IK's).
        filter_time: Time constant of the first-order low-pass on the error and the gain
            [s]; 0 disables it.
    """

    def __init__(self, dt: float, filter_time: float):
        self.alpha = dt / (filter_time + dt)
        self.error = np.zeros(2)  # low-passed ξ error [m]
        self.gain = 0.0  # slewed gain (dimensionless)
        self.offset = np.zeros(2)  # correction of the CoM target [m]

    def update(
        self, xi_error: np.ndarray, gain: float, *, alpha: float | None = None
    ) -> np.ndarray:
        """One step: filter the error (2,) [m] and the gain, return the offset (2,) [m].

        ``alpha`` replaces the filter's ``dt / (filter_time + dt)`` for this step.
        """
        a = self.alpha if alpha is None else alpha
        self.error += a * (np.asarray(xi_error, dtype=float) - self.error)
        self.gain += a * (gain - self.gain)
        self.offset = -self.gain * self.error
        return self.offset


def stop_fade(t_stand: float, hold: float, fade: float) -> float:
    """Weight of the stop's feedback ``t_stand`` [s] into a stop.

    1 until ``hold`` [s], then down linearly to 0 over ``fade`` [s].
    """
    return min(1.0, max(0.0, 1.0 - (t_stand - hold) / fade))
