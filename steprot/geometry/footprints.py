"""Footprints: rotated sole rectangles in the ground plane, their corners and their gap.

One separating-axis test serves every check of feet against each other: the whole-body
monitor (soles closer than a gap), the swing's outward bow, the footprint overlaps of the
reduced runs. A pose is ``(x, y, yaw)`` of the rectangle's centre [m, m, rad].
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt


def rectangle_corners(pose: npt.ArrayLike, length: float, width: float) -> np.ndarray:
    """Corners of a centred rectangle at a planar pose, counter-clockwise, shape (4, 2) [m].

    Args:
        pose: (x, y, yaw) of the centre [m, m, rad].
        length: Size along the rectangle's x axis [m].
        width: Size along its y axis [m].
    """
    p = np.asarray(pose, dtype=float)
    half = 0.5 * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * [length, width]
    c, s = np.cos(p[2]), np.sin(p[2])
    return half @ np.array([[c, s], [-s, c]]) + p[:2]


def rectangle_gap(
    pose_a: npt.ArrayLike, pose_b: npt.ArrayLike, *, length: float, width: float
) -> float:
    """Separating gap between two equal centred rectangles in the plane [m].

    Args:
        pose_a: (x, y, yaw) of the first rectangle's centre [m, m, rad].
        pose_b: (x, y, yaw) of the second one.
        length: Rectangle size along its x axis [m].
        width: Rectangle size along its y axis [m].

    Returns:
        The largest gap along a separating axis (the four edge normals): positive when
        apart (a lower bound of their distance), zero when touching, and minus the smallest
        penetration depth along those axes when they overlap.
    """
    ax, ay, ayaw = (float(v) for v in np.asarray(pose_a, dtype=float).reshape(3))
    bx, by, byaw = (float(v) for v in np.asarray(pose_b, dtype=float).reshape(3))
    hl, hw = 0.5 * length, 0.5 * width
    c0, s0, c1, s1 = math.cos(ayaw), math.sin(ayaw), math.cos(byaw), math.sin(byaw)
    dx, dy = bx - ax, by - ay
    # Separating-axis test on each rectangle's x and y axes. On an axis u, a centred
    # rectangle projects to its centre ± (hl |u·x| + hw |u·y|); the gap is the centres'
    # distance along u minus both half-extents. Scalar arithmetic: this runs at the IK rate.
    cos_d, sin_d = c0 * c1 + s0 * s1, s0 * c1 - c0 * s1  # cos, sin of (ayaw - byaw)
    ac, as_ = abs(cos_d), abs(sin_d)
    r_b_on_a = (hl * ac + hw * as_, hl * as_ + hw * ac)  # b's half-extents on a's x, y
    gaps = (
        abs(c0 * dx + s0 * dy) - hl - r_b_on_a[0],
        abs(-s0 * dx + c0 * dy) - hw - r_b_on_a[1],
        abs(c1 * dx + s1 * dy) - hl - r_b_on_a[0],  # a's half-extents on b's axes are equal
        abs(-s1 * dx + c1 * dy) - hw - r_b_on_a[1],
    )
    return max(gaps)


def overlap_depth(
    pose_a: npt.ArrayLike, pose_b: npt.ArrayLike, *, length: float, width: float
) -> float:
    """How deep two equal rectangles are in each other [m]: 0 when apart or touching.

    The smallest penetration along the separating axes, ``max(0, -rectangle_gap)``.
    """
    return max(0.0, -rectangle_gap(pose_a, pose_b, length=length, width=width))


def landing_overlaps(
    poses: npt.ArrayLike, *, length: float, width: float, tolerance: float
) -> tuple[int, float]:
    """Footprint overlaps of a walk: consecutive footsteps whose real soles intersect.

    Leg crossing (2) keeps consecutive centres ``w`` apart along the previous foot's
    normal whatever the yaws; rotated feet still overlap by
    ``(l/2) sin Δψ − (w/2)(1 − cos Δψ)`` at that distance, which the distance ``d`` of (5)
    exists to prevent. The one definition of the reduced runs and the whole-body walks.

    Args:
        poses: (S, 3) footsteps in the order they were stood on, ``(x, y, yaw)`` as landed.
        length: Real sole length [m].
        width: Real sole width [m].
        tolerance: Depth counted as round-off [m].

    Returns:
        The landings that overlap their predecessor by more than ``tolerance``, and the
        deepest overlap [m] (0 if none).
    """
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    depths = [
        overlap_depth(a, b, length=length, width=width) for a, b in zip(p[:-1], p[1:], strict=True)
    ]
    return sum(d > tolerance for d in depths), max(depths, default=0.0)
