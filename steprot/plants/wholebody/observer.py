"""The controller's CoM observer: a Kalman filter on the commanded motion, delay compensated.

What the sensing hands the controller (:class:`~steprot.plants.wholebody.estimator.SensedCom`)
is the CoM position and velocity, noisy and ``delay`` IK steps old. :class:`ComObserver` runs,
per horizontal axis, a steady-state Kalman filter on one of two models of ``x = (c, ċ)``:

- ``prediction = "cop"`` (the default): the linear inverted pendulum driven by the measured
  CoP ``p`` (the soles' normal forces, what the ankle force-torque sensors give),
  ``c̈ = ω² (c − p)``, exactly discretised over the IK step:
  ``x⁺ = A x + b p``, ``A = [[ch, sh/ω], [ω sh, ch]]``, ``b = [1 − ch, −ω sh]``
  (``ch = cosh ωdt``, ``sh = sinh ωdt``). The physics predicts the CoM, whatever the IK or
  the servos did;
- ``prediction = "command"``: the double integrator driven by the commanded CoM acceleration
  ``a`` (the reference's velocity change over the IK step, so that the reference's velocity
  jumps at MPC periods are inputs too), ``x⁺ = F x + B a``, ``F = [[1, dt], [0, 1]]``,
  ``B = [dt²/2, dt]``: the IK tracks the reference on stiff position servos, so the command
  predicts the robot's motion.

Either way with white process noise of acceleration ``σ_a`` (what the model does not explain)
and the measurement ``z = x + v``, ``v`` of standard deviations ``σ_p``, ``σ_v`` (the sensing
noise and the estimator's own error). The filter runs ``delay`` steps behind, where its
measurements are (the CoP measured with them); its output is that estimate propagated
forward through the double integrator with the commanded accelerations since
(:meth:`ComObserver.estimate`), so that the controller acts on a prediction of the state now
rather than on an old one.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np


def pendulum(dt: float, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` of the linear inverted pendulum over ``dt`` [s]: ``x⁺ = A x + b p``.

    ``x = (c, ċ)`` per axis, ``p`` the CoP held over the step, ``omega`` = √(g/h) [1/s].
    """
    ch, sh = math.cosh(omega * dt), math.sinh(omega * dt)
    return np.array([[ch, sh / omega], [omega * sh, ch]]), np.array([1.0 - ch, -omega * sh])


def steady_gain(
    dt: float,
    sigma_a: float,
    sigma_p: float,
    sigma_v: float,
    *,
    transition: np.ndarray | None = None,
    iterations: int = 2000,
) -> np.ndarray:
    """(2, 2) the steady-state Kalman gain of a model of ``(c, ċ)`` with both measured.

    Args:
        dt: Step [s].
        sigma_a: Process noise, white acceleration [m/s²]; > 0.
        sigma_p: Position measurement noise [m].
        sigma_v: Velocity measurement noise [m/s].
        transition: (2, 2) the model's state transition; ``None``: the double integrator.
        iterations: Riccati iterations (the filter converges in tens to hundreds).

    Returns:
        ``K`` such that ``x̂ ← x̂⁻ + K (z − x̂⁻)``.
    """
    if sigma_p == 0.0 and sigma_v == 0.0:
        return np.eye(2)  # exact measurements (the simulator's CoM, delayed only)
    F = np.array([[1.0, dt], [0.0, 1.0]]) if transition is None else transition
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
    physics, ``delay`` steps old) and, on the pendulum, the CoP measured with it;
    :meth:`estimate` is the state now.

    Args:
        dt: The IK period [s].
        delay: Age of the measurements, in IK steps (>= 0).
        sigma_a: Process noise [m/s²].
        sigma_p: Position measurement noise [m].
        sigma_v: Velocity measurement noise [m/s].
        omega: The pendulum's ω = √(g/h) [1/s]: the filter predicts on the pendulum driven
            by the measured CoP; ``None``: on the commanded accelerations.
    """

    def __init__(
        self,
        dt: float,
        delay: int,
        sigma_a: float,
        sigma_p: float,
        sigma_v: float,
        *,
        omega: float | None = None,
    ) -> None:
        self.dt, self.delay = dt, delay
        self.F = np.array([[1.0, dt], [0.0, 1.0]])
        self.B = np.array([0.5 * dt * dt, dt])
        self.pendulum = None if omega is None else pendulum(dt, omega)
        transition = None if self.pendulum is None else self.pendulum[0]
        self.K = steady_gain(dt, sigma_a, sigma_p, sigma_v, transition=transition)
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

    def measure(self, z: np.ndarray, cop: np.ndarray | None = None) -> None:
        """One measurement (2, 2): rows position [m] and velocity [m/s], ``delay`` steps old.

        The filter steps to the measurement's time — on the pendulum with ``cop`` (2,) [m],
        the CoP measured with it (the commanded motion without it), else with the oldest
        command not yet used (none before the first command) — then corrects.
        """
        z = np.asarray(z, dtype=float)
        if self.x is None:
            self.x = z.copy()
            return
        a = self.inputs.popleft() if len(self.inputs) > self.delay else np.zeros(2)
        if self.pendulum is not None and cop is not None:
            A, b = self.pendulum
            x_pred = A @ self.x + np.outer(b, np.asarray(cop, dtype=float))
        else:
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
