"""Footstep, CoP and CoM constraints of the paper, as functions of points.

Each constraint is written as a *margin*: a value that is non-negative exactly when the
constraint holds, with the unit of a distance [m]. The original constraints, which depend
nonlinearly on a foot's yaw ``theta``, are eqs. (2), (6), (10) and (15); their *safe*
replacements (4), (8), (11) and (16) only depend on the two ends of a rotation interval
``(theta_lo, theta_hi)`` and are linear in the positions. A point satisfying a safe
constraint satisfies the original one for every yaw in the interval.

Conventions (docs/design.md, "Constraints"):
- ``side`` is +1 for a left foot and -1 for a right foot (:class:`Side`).
- The leg-crossing normal ``n_j`` points, in foot j's frame, to the side where foot j+1 goes:
  ``(0, +1)`` after a right foot, ``(0, -1)`` after a left foot, i.e. ``(0, -side_j)``.
- The CoM box of eq. (10) spans ``[0, W]`` laterally above a right support foot and
  ``[-W, 0]`` above a left one (the CoM stays on the inner side).
- Vectors are expressed in the support foot's frame as ``R(theta)^T (p - s)``: the paper's
  ``R(theta)^T p - s`` misses the brackets.

Points may carry leading batch dimensions: ``p`` of shape ``(..., 2)`` gives margins of
shape ``(...)``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from steprot.errors import ConfigError


class Side(enum.IntEnum):
    """Which foot; the value is the sign of the foot's lateral side."""

    LEFT = 1
    RIGHT = -1

    @property
    def other(self) -> Side:
        """The opposite foot."""
        return Side(-int(self))

    @property
    def label(self) -> str:
        """``"left"`` or ``"right"``: the side in file names, joint names and messages."""
        return self.name.lower()


def critical_interval(foot_length: float, foot_width: float) -> float:
    """Critical length of a rotation interval, eq. (3) [rad].

    Args:
        foot_length: Foot length ``l`` [m].
        foot_width: Foot width ``w`` [m], smaller than ``l``.

    Returns:
        ``2 asin(w / l)``: intervals at least this long make eq. (5) meaningless.
    """
    return 2.0 * math.asin(min(foot_width / foot_length, 1.0))


_ANGLE_ROUNDOFF = 1e-9  # [rad]


def check_interval(dtheta: float, foot_length: float, foot_width: float) -> None:
    """Reject a rotation interval length outside ``[0, critical_interval)``.

    Raises:
        ConfigError: ``dtheta`` is negative or not below the critical interval, eq. (3).
    """
    crit = critical_interval(foot_length, foot_width)
    # Δθ given in degrees at the edge reaches Δθ_c only to round-off (radians(60) is 3e-16
    # below 2 asin(1/2)): anything within 1e-9 rad of it counts as equal.
    if not 0.0 <= dtheta < crit - _ANGLE_ROUNDOFF:
        raise ConfigError(
            f"dtheta = {math.degrees(dtheta):.3g} deg is out of range: the rotation interval "
            f"must satisfy 0 <= dtheta < 2 asin(w/l) = {math.degrees(crit):.4g} deg for a "
            f"{foot_length} x {foot_width} m foot (eq. 3); choose a smaller dtheta",
            field="dtheta",
            value=dtheta,
        )


def adapted_distance(
    dtheta: float, foot_length: float, foot_width: float, *, separation: float | None = None
) -> float:
    """Minimal distance between consecutive feet centres, eq. (5) [m].

    Eq. (5) equals ``w/2 + (w/2) cos(dtheta) + (l/2) sin(dtheta)``: the lateral offset at which
    a foot rotated by ``dtheta`` relative to its neighbour no longer reaches it. With a
    ``separation`` larger than ``w`` (a robot whose legs need more room), the same rotation
    allowance is added to that separation instead of ``w``.

    Args:
        dtheta: Length of the rotation interval ``Δθ`` [rad].
        foot_length: ``l`` [m].
        foot_width: ``w`` [m].
        separation: Minimal lateral distance between feet centres at ``Δθ = 0`` [m];
            defaults to ``w`` (the paper).

    Returns:
        ``d`` [m].
    """
    check_interval(dtheta, foot_length, foot_width)
    base = foot_width if separation is None else separation
    half = 0.5 * dtheta
    return base + 0.5 * (foot_length - foot_width * math.tan(half)) * math.sin(dtheta)


def reduced_sizes(dtheta: float, length: float, width: float) -> tuple[float, float]:
    """Rectangle shrunk so that it is safe for any rotation in an interval, eqs. (7), (9), (12).

    Args:
        dtheta: Length of the rotation interval ``Δθ`` [rad].
        length: Length of the rectangle (``l`` for a foot, ``L`` for the CoM box) [m].
        width: Width of the rectangle (``w`` for a foot, ``W`` for the CoM box) [m].

    Returns:
        ``(length - Δl, width - Δw)`` with ``Δx = x (1 - cos(Δθ/2))``.
    """
    c = math.cos(0.5 * dtheta)
    return length * c, width * c


def _local(points: npt.ArrayLike, origin: npt.ArrayLike, theta: npt.ArrayLike) -> np.ndarray:
    """Express world points in a frame at ``origin`` with yaw ``theta``: ``R^T (p - s)``."""
    d = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
    th = np.asarray(theta, dtype=float)
    c, s = np.cos(th), np.sin(th)
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)


def rectangle_margin(
    points: npt.ArrayLike,
    centre: npt.ArrayLike,
    theta: npt.ArrayLike,
    length: float,
    width: float,
) -> np.ndarray:
    """Distance-like margin of points inside a rotated, centred rectangle, eqs. (6), (15).

    Args:
        points: Points ``p`` [m], shape ``(..., 2)``.
        centre: Rectangle centre ``s`` [m], shape ``(..., 2)``.
        theta: Rectangle yaw [rad], shape ``(...)``.
        length: Size along the rectangle's x axis [m].
        width: Size along its y axis [m].

    Returns:
        ``min(l/2 - |x'|, w/2 - |y'|)`` with ``(x', y') = R(θ)^T (p - s)``; ``>= 0`` inside.
    """
    q = _local(points, centre, theta)
    return np.minimum(0.5 * length - np.abs(q[..., 0]), 0.5 * width - np.abs(q[..., 1]))


def com_box_margin(
    com: npt.ArrayLike,
    foot: npt.ArrayLike,
    theta: npt.ArrayLike,
    side: npt.ArrayLike,
    stride_length: float,
    stride_width: float,
) -> np.ndarray:
    """Margin of the CoM kinematic box above a support foot, eq. (10).

    Args:
        com: CoM position ``c`` [m], shape ``(..., 2)``.
        foot: Support foot position ``s_j`` [m], shape ``(..., 2)``.
        theta: Support foot yaw [rad], shape ``(...)``.
        side: Support foot side, +1 left / -1 right, shape ``(...)``.
        stride_length: ``L`` [m]; the box spans ``[-L/2, L/2]`` along the foot.
        stride_width: ``W`` [m]; the box spans ``[0, W]`` towards the other foot.

    Returns:
        The smallest slack of the four inequalities [m]; ``>= 0`` inside.
    """
    q = _local(com, foot, theta)
    y_in = -np.asarray(side, dtype=float) * q[..., 1]  # lateral offset towards the other foot
    return np.minimum.reduce([0.5 * stride_length - np.abs(q[..., 0]), y_in, stride_width - y_in])


def leg_crossing_margin(
    next_foot: npt.ArrayLike,
    foot: npt.ArrayLike,
    theta: npt.ArrayLike,
    side: npt.ArrayLike,
    distance: float,
) -> np.ndarray:
    """Margin of the leg-crossing half-plane, eq. (2) (with ``distance = w``) or one end of (4).

    Args:
        next_foot: Position of foot j+1 ``s_{j+1}`` [m], shape ``(..., 2)``.
        foot: Position of foot j ``s_j`` [m], shape ``(..., 2)``.
        theta: Yaw of foot j [rad], shape ``(...)``.
        side: Side of foot j, +1 left / -1 right, shape ``(...)``.
        distance: Minimal distance along the rotated normal [m] (``w`` in (2), ``d`` in (4)).

    Returns:
        ``(R(θ_j) n_j)^T (s_{j+1} - s_j) - distance``; ``>= 0`` when satisfied.
    """
    q = _local(next_foot, foot, theta)
    return -np.asarray(side, dtype=float) * q[..., 1] - distance


def safe_margin(
    margin_fn: Callable[..., np.ndarray],
    interval: tuple[float, float],
    *args: Any,
    **kwargs: Any,
) -> np.ndarray:
    """Safe version of a rotated constraint: the smaller margin at both interval ends.

    ``safe_margin(rectangle_margin, (lo, hi), p, s, l_hat, w_hat)`` is eq. (8) (and (16) for
    the capture point), ``safe_margin(com_box_margin, ...)`` with ``Ŵ`` is eq. (11), and
    ``safe_margin(leg_crossing_margin, ...)`` with ``d`` is eq. (4). Every margin function
    takes ``(point, reference, theta, ...)``; the interval ends are inserted as ``theta``.
    """
    lo, hi = interval
    first, second, *rest = args
    return np.minimum(
        margin_fn(first, second, lo, *rest, **kwargs),
        margin_fn(first, second, hi, *rest, **kwargs),
    )


def pedestrian_margin(
    com: npt.ArrayLike, pedestrian: npt.ArrayLike, normal: npt.ArrayLike, distance: float
) -> np.ndarray:
    """Margin of the linearised pedestrian half-plane ``n^T (c - m) >= D``, from eq. (13).

    Args:
        com: CoM position [m], shape ``(..., 2)``.
        pedestrian: Predicted pedestrian position ``m`` [m], shape ``(..., 2)``.
        normal: Unit normal ``n`` pointing from the pedestrian to the side the CoM keeps.
        distance: Safety distance ``D`` [m].

    Returns:
        ``n^T (c - m) - D`` [m].
    """
    diff = np.asarray(com, dtype=float) - np.asarray(pedestrian, dtype=float)
    return np.sum(np.asarray(normal, dtype=float) * diff, axis=-1) - distance
