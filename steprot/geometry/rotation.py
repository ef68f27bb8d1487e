"""Planar rotations."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def rotation(theta: float) -> np.ndarray:
    """Rotation matrix of a yaw angle.

    Args:
        theta: Yaw [rad].

    Returns:
        The (2, 2) matrix ``R(theta)`` mapping foot-frame vectors to the world frame.
    """
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def wrap_angle(theta: npt.ArrayLike) -> np.ndarray:
    """Wrap angles to ``[-pi, pi)`` [rad]."""
    return (np.asarray(theta, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
