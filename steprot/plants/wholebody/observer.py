"""The controller's CoM observer: a Kalman filter on the commanded motion, delay compensated.

What the sensing hands the controller (:class:`~steprot.plants.wholebody.estimator.SensedCom`)
is the CoM position and velocity, noisy and ``delay`` IK steps old. The controller knows what
it asked of the robot: the IK tracks the CoM reference on stiff position servos, so the
reference's acceleration predicts the robot's. :class:`ComObserver` runs, per horizontal axis,
the steady-state Kalman filter of the double integrator

    x = (c, ċ),  x⁺ = F x + B a,  F = [[1, dt], [0, 1]],  B = [dt²/2, dt],

with ``a`` the commanded CoM acceleration over the IK step (the reference's velocity change
divided by ``dt``, so that the reference's velocity jumps at MPC periods are inputs too),
white process noise of acceleration ``σ_a`` (what the commanded acceleration does not
explain: swing-leg dynamics, servo sag, the DCM correction) and the measurement ``z = x + v``,
``v`` of standard deviations ``σ_p``, ``σ_v`` (the sensing noise and the estimator's own
error). The filter runs ``delay`` steps behind, where its measurements are; its output is
that estimate propagated forward through the model with the commands applied since
(:meth:`ComObserver.estimate`), so that the controller acts on a prediction of the state
now rather than on an old one.
"""

from __future__ import annotations

from collections import deque

import numpy as np


def steady_gain(
    dt: float, sigma_a: float, sigma_p: float, sigma_v: float, *, iterations: int = 2000
) -> np.ndarray:
    """(2, 2) the steady-state Kalman gain of the double integrator with both measured.

    Args:
        dt: Step [s].
        sigma_a: Process noise, white acceleration [m/s²]; > 0.
        sigma_p: Position measurement noise [m].
        sigma_v: Velocity measurement noise [m/s].
        iterations: Riccati iterations (the filter converges in tens).

    Returns:
        ``K`` such that ``x̂ ← x̂⁻ + K (z − x̂⁻)``.
    """
    if sigma_p == 0.0 and sigma_v == 0.0:
        return np.eye(2)  # exact measurements (the simulator's CoM, delayed only)
    F = np.array([[1.0, dt], [0.0, 1.0]])
    G = np.array([[0.5 * dt * dt], [dt]])
    Q = sigma_a**2 * (G @ G.T)
    # A floor far below any sensor's, so that one exact coordinate keeps R invertible.
    R = np.diag([max(sigma_p, 1e-7) ** 2, max(sigma_v, 1e-6) ** 2])
    P = Q.copy()
    K = np.eye(2)
    for _ in range(iterations):
        Pm = F @ P @ F.T + Q
        K = Pm @ np.linalg.inv(Pm + R)
        P_next = (np.eye(2) - K) @ Pm
        if np.allclose(P_next, P, rtol=1e-12, atol=1e-18):
            break
        P = P_next
    return K


class ComObserver:
    """The CoM state from delayed, noisy measurements and the commanded motion (module doc).

    Call :meth:`command` once per IK step with the reference's CoM velocity for the end of
    the step, and :meth:`measure` with each new measurement (the one after that step's
    physics, ``delay`` steps old); :meth:`estimate` is the state now.

    Args:
        dt: The IK period [s].
        delay: Age of the measurements, in IK steps (>= 0).
        sigma_a: Process noise [m/s²].
        sigma_p: Position measurement noise [m].
        sigma_v: Velocity measurement noise [m/s].
    """

    def __init__(
        self, dt: float, delay: int, sigma_a: float, sigma_p: float, sigma_v: float
    ) -> None:
        self.dt, self.delay = dt, delay
        self.F = np.array([[1.0, dt], [0.0, 1.0]])
        self.B = np.array([0.5 * dt * dt, dt])
        self.K = steady_gain(dt, sigma_a, sigma_p, sigma_v)
        self.x: np.ndarray | None = None  # (2, 2) rows c, ċ; columns x, y; `delay` steps old
        # Accelerations (2,) of the steps since the filter's estimate, oldest first.
        self.inputs: deque[np.ndarray] = deque()
        self.velocity: np.ndarray | None = None  # (2,) the last commanded velocity [m/s]

    def command(self, velocity: np.ndarray) -> None:
        """The reference's CoM velocity (2,) [m/s] at the end of the IK step being taken."""
        v = np.asarray(velocity, dtype=float)
        a = np.zeros(2) if self.velocity is None else (v - self.velocity) / self.dt
        self.velocity = v.copy()
        self.inputs.append(a)

    def measure(self, z: np.ndarray) -> None:
        """One measurement (2, 2): rows position [m] and velocity [m/s], ``delay`` steps old.

        The filter steps to the measurement's time with the oldest command not yet used
        (none before the first command), then corrects.
        """
        z = np.asarray(z, dtype=float)
        if self.x is None:
            self.x = z.copy()
            return
        a = self.inputs.popleft() if len(self.inputs) > self.delay else np.zeros(2)
        x_pred = self.F @ self.x + np.outer(self.B, a)
        self.x = x_pred + self.K @ (z - x_pred)

    def estimate(self) -> np.ndarray:
        """(2, 2) the CoM position [m] and velocity [m/s] now: the filter's, propagated."""
        if self.x is None:
            raise RuntimeError("no CoM measurement yet: call measure() first")
        x = self.x.copy()
        for a in self.inputs:
            x = self.F @ x + np.outer(self.B, a)
        return x
