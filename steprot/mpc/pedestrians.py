"""Pedestrians for the collision constraints (13): field of view, prediction, half-planes."""

from __future__ import annotations

import numpy as np


def in_view(positions: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """(K,) mask of the positions within ``radius`` of ``centre`` (the field of view) [m]."""
    d = np.asarray(positions, dtype=float) - np.asarray(centre, dtype=float)
    return d[:, 0] ** 2 + d[:, 1] ** 2 <= radius * radius


def predict(positions: np.ndarray, velocities: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Constant-velocity prediction: (K, N, 2) positions after each of the (N,) times [m]."""
    return positions[:, None, :] + np.asarray(times)[None, :, None] * velocities[:, None, :]


def pedestrians_in_view(
    com: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    sample_times: np.ndarray,
    fov_radius: float,
) -> np.ndarray:
    """Pedestrians within the field of view, predicted at constant velocity.

    Args:
        com: (2,) current CoM [m].
        positions: (K, 2) current pedestrian positions [m].
        velocities: (K, 2) their velocities [m/s].
        sample_times: (N,) times of the horizon samples from now [s].
        fov_radius: Radius ``R`` of the field of view [m].

    Returns:
        (K_fov, N, 2) predicted positions of those in view [m].
    """
    if positions.shape[0] == 0:
        return np.zeros((0, sample_times.shape[0], 2))
    inside = in_view(positions, com, fov_radius)
    return predict(positions[inside], velocities[inside], sample_times)


def half_plane_normals(predicted: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Unit normals of the linearised half-planes (13), (K, N, 2).

    Each points from a predicted pedestrian to the CoM trajectory the constraints are
    linearised around (the previous plan shifted), so the half-plane ``nᵀ(c - m) >= D`` is
    tangent to the disc of radius ``D`` on the side the robot is.

    Args:
        predicted: (K, N, 2) predicted pedestrian positions [m].
        guess: (N, 2) CoM trajectory [m].
    """
    diff = guess[None, :, :] - predicted
    norm = np.sqrt(np.einsum("kid,kid->ki", diff, diff))
    if norm.size == 0 or norm.min() > 1e-9:
        return diff / norm[..., None]
    # Exactly on a pedestrian's predicted path: keep behind it (the crowd comes along -x).
    safe = np.maximum(norm, 1e-12)[..., None]
    return np.where(norm[..., None] > 1e-9, diff / safe, np.array([-1.0, 0.0]))
