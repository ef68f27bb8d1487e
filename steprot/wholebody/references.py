"""Reference velocities for whole-body walks: constant, or turning at a constant rate."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from steprot.errors import ConfigError

Reference = Callable[[float], np.ndarray]


def turning_reference(
    speed: float, turn: float, rate: float, *, start: float = 0.8, heading: float = 0.0
) -> Reference:
    """Reference ``ċ_ref(t)`` of constant norm whose heading turns by ``turn``.

    Args:
        speed: Norm of the reference velocity [m/s].
        turn: Total heading change [rad], signed (positive: to the left).
        rate: Heading rate while turning [rad/s] (> 0).
        start: Time the turn starts [s].
        heading: Initial heading [rad].

    Returns:
        A function of time [s] giving the (2,) reference [m/s].

    Raises:
        ConfigError: A non-positive rate or a negative speed.
    """
    if not rate > 0.0:
        raise ConfigError(f"turn rate must be > 0 rad/s, got {rate}", field="rate", value=rate)
    if not speed >= 0.0:
        raise ConfigError(f"speed must be >= 0 m/s, got {speed}", field="speed", value=speed)

    def reference(t: float) -> np.ndarray:
        done = min(max(t - start, 0.0) * rate, abs(turn))
        psi = heading + math.copysign(done, turn)
        return speed * np.array([math.cos(psi), math.sin(psi)])

    return reference
