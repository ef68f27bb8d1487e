"""Planar geometry of footsteps: rotations, safe linear and original nonlinear constraints."""

from steprot.geometry.constraints import (
    Side,
    adapted_distance,
    critical_interval,
    reduced_sizes,
)
from steprot.geometry.rotation import rotation, wrap_angle

__all__ = [
    "Side",
    "adapted_distance",
    "critical_interval",
    "reduced_sizes",
    "rotation",
    "wrap_angle",
]
