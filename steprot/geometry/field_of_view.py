"""What a robot sees of moving points: a field of view and a constant-velocity prediction.

The crowd model and the MPC share this rule (pedestrians within ``R`` of the CoM count, and
are predicted at constant velocity); the MPC runs a compiled copy of it at every step
(:func:`steprot.mpc.pedestrians.pedestrians_in_view`), which the tests pin to this one.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def in_view(positions: npt.ArrayLike, centre: npt.ArrayLike, radius: float) -> np.ndarray:
    """(K,) mask of the (K, 2) positions within ``radius`` of ``centre`` (boundary in) [m]."""
    d = np.asarray(positions, dtype=float) - np.asarray(centre, dtype=float)
    return d[:, 0] ** 2 + d[:, 1] ** 2 <= radius * radius


def predict(
    positions: npt.ArrayLike, velocities: npt.ArrayLike, times: npt.ArrayLike
) -> np.ndarray:
    """Constant-velocity prediction: (K, N, 2) positions after each of the (N,) times [m].

    Args:
        positions: (K, 2) positions now [m].
        velocities: (K, 2) velocities [m/s].
        times: (N,) look-ahead times [s].
    """
    p = np.asarray(positions, dtype=float)
    v = np.asarray(velocities, dtype=float)
    return p[:, None, :] + np.asarray(times, dtype=float)[None, :, None] * v[:, None, :]
