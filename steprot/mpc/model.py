"""The reduced dynamic model of the paper's eq. (1): a CoM triple integrator per axis.

The state of one horizontal axis is ``x = (c, ċ, c̈)`` and the input is the jerk, held
constant over a sample; the CoP ``p = c - (h/g) c̈`` is the output. Both axes share the same
matrices, so arrays below are per axis and a state is stored as ``(2, 3)``: axis x then y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt


def discretise(tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of the triple integrator, eq. (1).

    Args:
        tau: Sampling time [s].

    Returns:
        ``(A, B)``, shapes (3, 3) and (3,), with ``x+ = A x + B c⃛``.
    """
    a = np.array([[1.0, tau, tau**2 / 2.0], [0.0, 1.0, tau], [0.0, 0.0, 1.0]])
    b = np.array([tau**3 / 6.0, tau**2 / 2.0, tau])
    return a, b


def integrate(state: npt.ArrayLike, jerk: npt.ArrayLike, tau: float) -> np.ndarray:
    """Apply a constant jerk over one sample, exactly.

    Args:
        state: ``(2, 3)`` state (per axis: position [m], velocity [m/s], acceleration [m/s^2]).
        jerk: ``(2,)`` jerk [m/s^3].
        tau: Duration [s].

    Returns:
        The ``(2, 3)`` state after ``tau``.
    """
    a, b = discretise(tau)
    x = np.asarray(state, dtype=float)
    return x @ a.T + np.outer(np.asarray(jerk, dtype=float), b)


def cop(state: npt.ArrayLike, com_height: float, gravity: float) -> np.ndarray:
    """CoP ``p = c - (h/g) c̈`` of eq. (1), shape ``(..., 2)`` for states ``(..., 2, 3)`` [m]."""
    x = np.asarray(state, dtype=float)
    return x[..., 0] - (com_height / gravity) * x[..., 2]


def capture_point(state: npt.ArrayLike, com_height: float, gravity: float) -> np.ndarray:
    """Capture point ``ξ = c + sqrt(h/g) ċ`` of eq. (14), shape ``(..., 2)`` [m]."""
    x = np.asarray(state, dtype=float)
    return x[..., 0] + np.sqrt(com_height / gravity) * x[..., 1]


@dataclass(frozen=True)
class Prediction:
    """Condensed prediction over a horizon: every quantity is ``S @ x0 + U @ jerks``.

    For samples ``i = 1..N`` (the state after ``i`` jerks), per axis:

    Attributes:
        pos_state, pos_jerk: CoM position, shapes (N, 3) and (N, N).
        vel_state, vel_jerk: CoM velocity.
        acc_state, acc_jerk: CoM acceleration.
        cop_state, cop_jerk: CoP.
        capture_state, capture_jerk: Capture point at the last sample, shapes (3,) and (N,).
    """

    pos_state: np.ndarray
    pos_jerk: np.ndarray
    vel_state: np.ndarray
    vel_jerk: np.ndarray
    acc_state: np.ndarray
    acc_jerk: np.ndarray
    cop_state: np.ndarray
    cop_jerk: np.ndarray
    capture_state: np.ndarray
    capture_jerk: np.ndarray


def prediction(tau: float, horizon: int, com_height: float, gravity: float) -> Prediction:
    """Build the condensed prediction matrices of eq. (1) over ``horizon`` samples.

    Args:
        tau: Sampling time [s].
        horizon: Number of samples ``N``.
        com_height: ``h`` [m].
        gravity: ``g`` [m/s^2].

    Returns:
        The :class:`Prediction`.
    """
    a, b = discretise(tau)
    n = horizon
    state = np.empty((n, 3, 3))  # A^i for i = 1..N
    jerk = np.zeros((n, 3, n))  # column m: effect of jerk m on sample i
    power = np.eye(3)
    impulse = [b]  # A^k B for k = 0..N-1
    for _ in range(n - 1):
        impulse.append(a @ impulse[-1])
    for i in range(n):
        power = a @ power
        state[i] = power
        for m in range(i + 1):
            jerk[i, :, m] = impulse[i - m]
    k = com_height / gravity
    t_c = np.sqrt(k)
    # Contiguous copies: the compiled row loops (kernels.py) read them row by row.
    contiguous = np.ascontiguousarray
    return Prediction(
        pos_state=contiguous(state[:, 0, :]),
        pos_jerk=contiguous(jerk[:, 0, :]),
        vel_state=contiguous(state[:, 1, :]),
        vel_jerk=contiguous(jerk[:, 1, :]),
        acc_state=contiguous(state[:, 2, :]),
        acc_jerk=contiguous(jerk[:, 2, :]),
        cop_state=state[:, 0, :] - k * state[:, 2, :],
        cop_jerk=jerk[:, 0, :] - k * jerk[:, 2, :],
        capture_state=state[-1, 0, :] + t_c * state[-1, 1, :],
        capture_jerk=jerk[-1, 0, :] + t_c * jerk[-1, 1, :],
    )
