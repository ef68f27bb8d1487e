"""Pedestrians for the collision constraints (13): field of view and prediction, compiled.

The rule is :mod:`steprot.geometry.field_of_view`'s; the half-planes themselves are rows of
the QP (:func:`steprot.mpc.rows.fill_pedestrian_rows`).
"""

from __future__ import annotations

import numpy as np

from steprot.mpc import kernels


def pedestrians_in_view(
    com: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    sample_times: np.ndarray,
    fov_radius: float,
) -> np.ndarray:
    """Pedestrians within the field of view, predicted at constant velocity.

    The rule of :func:`steprot.geometry.field_of_view.in_view` and ``predict``, in one
    compiled pass (this runs at every MPC step).

    Args:
        com: (2,) current CoM [m].
        positions: (K, 2) current pedestrian positions [m].
        velocities: (K, 2) their velocities [m/s].
        sample_times: (N,) times of the horizon samples from now [s].
        fov_radius: Radius ``R`` of the field of view [m].

    Returns:
        (K_fov, N, 2) predicted positions of those in view [m].
    """
    return kernels.predict_in_view(
        np.ascontiguousarray(com, dtype=float),
        np.ascontiguousarray(positions, dtype=float),
        np.ascontiguousarray(velocities, dtype=float),
        np.ascontiguousarray(sample_times, dtype=float),
        float(fov_radius),
    )
