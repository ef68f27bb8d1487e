"""Planar geometry of footsteps: rotations, safe linear and original nonlinear constraints."""

from steprot.geometry.constraints import (
    Side,
    adapted_distance,
    critical_interval,
    reduced_sizes,
)
from steprot.geometry.rotation import rotation, rotation_derivative, wrap_angle

__all__ = [
    "Side",
    "adapted_distance",
    "critical_interval",
    "reduced_sizes",
    "rotation",
    "rotation_derivative",
    "wrap_angle",
]
