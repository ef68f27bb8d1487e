"""What social navigation measures of a walk among pedestrians (CrowdNav, SocNavBench).

Measured at every MPC period's end from the robot's CoM path and the pedestrians as they
walked, the robot a disc of its profile's ``body_radius`` about its CoM:

- ``contact``: some pedestrian's body overlapped the robot's by more than
  :data:`CONTACT_TOLERANCE` (centre distance < pedestrian radius + robot radius − 1 mm;
  ORCA agents end up exactly touching, which is no contact). Kept apart from the loop's
  ``pedestrian_collisions`` (a pedestrian within ``D`` of the CoM).
- ``personal_space_s``: time some pedestrian's body was within :data:`PERSONAL_SPACE` of the
  robot's body.
- ``prediction_error_median_m`` / ``_p95_m``: how far the controller's constant-velocity
  prediction, made at each period start for each pedestrian in view, was from where the
  pedestrian was :data:`PREDICTION_AHEAD` later (0 for the paper's crowd).
- ``pedestrian_detour_m``: the pedestrians' mean extra path against the same crowd walked
  without the robot (0 for the paper's crowd, whose paths do not depend on it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from steprot.crowd.model import Crowd
from steprot.crowd.stepped import SteppedCrowd

CONTACT_TOLERANCE = 1e-3
"""[m] Bodies overlapping by less than this are touching, not in contact."""
PERSONAL_SPACE = 0.5
"""[m] Body-to-body distance under which a pedestrian is in the robot's personal space."""
PREDICTION_AHEAD = 1.0
"""[s] How far ahead the prediction error is measured."""


@dataclass(frozen=True)
class SocialMetrics:
    """The module docstring's figures for one walk.

    Attributes:
        crowd_model: The pedestrians' model (``[crowd] model``; ``""`` without a crowd).
        robot_visible: Whether they reacted to the robot.
        contact: Some pedestrian's body overlapped the robot's.
        contact_pedestrians: How many pedestrians did.
        min_body_gap_m: Smallest distance between the robot's body and a pedestrian's [m]
            (negative: overlapping); infinite without pedestrians.
        personal_space_s: [s].
        prediction_error_median_m: [m]; ``nan`` if nobody was in view.
        prediction_error_p95_m: [m]; ``nan`` likewise.
        pedestrian_detour_m: [m].
        crowd_cpu_s: CPU time spent stepping the crowd model [s] (0: the paper's crowd).
        goals: (K, 2) the pedestrians' goals [m], ``None`` when they have none (kept so that
            a walk log and the viewer can show them).
    """

    crowd_model: str
    robot_visible: bool
    contact: bool
    contact_pedestrians: int
    min_body_gap_m: float
    personal_space_s: float
    prediction_error_median_m: float
    prediction_error_p95_m: float
    pedestrian_detour_m: float
    crowd_cpu_s: float = 0.0
    goals: np.ndarray | None = None


NO_CROWD = SocialMetrics("", False, False, 0, math.inf, 0.0, math.nan, math.nan, 0.0)
"""The figures of a walk without pedestrians."""


def social_metrics(
    times: np.ndarray,
    com: np.ndarray,
    crowd: Crowd | SteppedCrowd | None,
    *,
    robot_radius: float,
    fov_radius: float,
) -> SocialMetrics:
    """The figures of a walk.

    Args:
        times: (P + 1,) the period boundaries, 0 first [s].
        com: (P + 1, 2+) the CoM at each of them [m].
        crowd: The pedestrians as they walked (a stepped crowd after its run), or ``None``.
        robot_radius: The robot's body radius [m].
        fov_radius: The controller's field of view ``R`` [m] (who is predicted).
    """
    times = np.asarray(times, dtype=float)
    com = np.asarray(com, dtype=float)[:, :2]
    if crowd is None or crowd.size == 0 or times.size == 0:
        return NO_CROWD
    peds = np.array([crowd.positions(float(t)) for t in times])  # (P + 1, K, 2)
    gap = np.linalg.norm(peds - com[:, None, :], axis=2) - crowd.radius - robot_radius
    touched = (gap < -CONTACT_TOLERANCE).any(axis=0)
    period = float(times[1] - times[0]) if times.size > 1 else 0.0
    close = (gap[1:] < PERSONAL_SPACE).any(axis=1)
    median, p95 = _prediction_errors(times, com, crowd, fov_radius)
    return SocialMetrics(
        crowd_model=crowd.name if isinstance(crowd, SteppedCrowd) else "constant_velocity",
        robot_visible=crowd.robot_visible if isinstance(crowd, SteppedCrowd) else False,
        contact=bool(touched.any()),
        contact_pedestrians=int(touched.sum()),
        min_body_gap_m=float(gap.min()),
        personal_space_s=period * int(close.sum()),
        prediction_error_median_m=median,
        prediction_error_p95_m=p95,
        pedestrian_detour_m=_detour(times, crowd),
        crowd_cpu_s=crowd.cpu_s if isinstance(crowd, SteppedCrowd) else 0.0,
        goals=None if crowd.goals is None else np.array(crowd.goals, dtype=float),
    )


def _prediction_errors(
    times: np.ndarray, com: np.ndarray, crowd: Crowd | SteppedCrowd, fov_radius: float
) -> tuple[float, float]:
    """Median and 95th percentile of the 1 s constant-velocity prediction's error [m]."""
    if isinstance(crowd, Crowd):
        return (0.0, 0.0) if _anyone_in_view(times, com, crowd, fov_radius) else _none()
    errors: list[np.ndarray] = []
    end = float(times[-1])
    for t, c in zip(times, com, strict=True):
        if t + PREDICTION_AHEAD > end + 1e-9:
            break
        seen = crowd.in_view(float(t), c, fov_radius)
        if not seen.any():
            continue
        predicted = crowd.positions(float(t)) + PREDICTION_AHEAD * crowd.velocity_at(float(t))
        actual = crowd.positions(float(t) + PREDICTION_AHEAD)
        errors.append(np.linalg.norm((predicted - actual)[seen], axis=1))
    if not errors:
        return _none()
    e = np.concatenate(errors)
    return float(np.median(e)), float(np.percentile(e, 95))


def _anyone_in_view(times: np.ndarray, com: np.ndarray, crowd: Crowd, radius: float) -> bool:
    return any(crowd.in_view(float(t), c, radius).any() for t, c in zip(times, com, strict=True))


def _none() -> tuple[float, float]:
    return math.nan, math.nan


def _detour(times: np.ndarray, crowd: Crowd | SteppedCrowd) -> float:
    """The pedestrians' mean extra path over ``times`` against walking without the robot."""
    if isinstance(crowd, Crowd) or not crowd.robot_visible:
        return 0.0
    alone = crowd.without_robot()
    far = np.array([1e6, 1e6])
    for t in times[:-1]:
        alone.advance(float(t), far, np.zeros(2))
    return float(np.mean(_path_lengths(times, crowd) - _path_lengths(times, alone)))


def _path_lengths(times: np.ndarray, crowd: Crowd | SteppedCrowd) -> np.ndarray:
    p = np.array([crowd.positions(float(t)) for t in times])
    return np.linalg.norm(np.diff(p, axis=0), axis=2).sum(axis=0)
