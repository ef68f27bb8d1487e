"""Swing-foot trajectory between two planar footstep poses (x, y, yaw).

Timing: the horizontal motion and the yaw follow a minimum-jerk profile ``s(t)`` (zero
velocity and acceleration at lift-off and touch-down), the height follows
``lift_height * sin²(π t / T)``. The height rises quadratically while ``s`` rises cubically,
so the foot leaves the floor before it moves sideways. The planar path bows away from the
stance foot by ``bow`` at mid-swing so that the swing sole's footprint clears the stance sole
in the plane, not only in 3D (MuJoCo can miss an overlap when the lifted sole passes over the
other). Pure numpy.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

import numpy as np
import numpy.typing as npt

from steprot.errors import ConfigError
from steprot.geometry.constraints import Side
from steprot.geometry.footprints import rectangle_gap
from steprot.geometry.rotation import wrap_angle
from steprot.mpc.plan import Footstep
from steprot.plants.mujoco.robot import SoleGeometry

if TYPE_CHECKING:
    from steprot.plants.wholebody.settings import WalkSettings


def mean_yaw(yaw_a: float, yaw_b: float) -> float:
    """Circular mean of two yaws [rad] (the bisector of the shorter arc)."""
    return float(yaw_a + 0.5 * wrap_angle(yaw_b - yaw_a))


def pose_matrix(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """Homogeneous transform of a flat pose: translation (x, y, z) [m], rotation yaw [rad].

    Returns:
        ``T_world_frame``, shape (4, 4).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    # Built in one call: this runs several times per IK tick (np.eye + slicing is 3x slower).
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])


_Phase = TypeVar("_Phase", float, np.ndarray)


def min_jerk(phase: _Phase) -> _Phase:
    """Minimum-jerk profile ``s(φ) = 10φ³ − 15φ⁴ + 6φ⁵`` for φ in [0, 1], of a float or array.

    One expression for both: the IK-rate callers pass floats (numpy's per-call overhead on
    tiny arrays costs more than the arithmetic), the path samplers arrays.
    """
    return phase**3 * (10.0 - 15.0 * phase + 6.0 * phase**2)


def _min_jerk(phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk profile :func:`min_jerk` and ds/dφ, for φ in [0, 1]."""
    ds = 30.0 * phase**2 * (1.0 - phase) ** 2
    return min_jerk(phase), ds


@dataclass(frozen=True)
class SwingTrajectory:
    """Swing-foot pose over one step, from lift-off (t = 0) to touch-down (t = duration).

    Attributes:
        start: Lift-off footstep (x, y, yaw) [m, m, rad], shape (3,).
        end: Touch-down footstep (x, y, yaw), shape (3,).
        duration: Swing time [s].
        lift_height: Maximum sole height above the floor, reached at mid-swing [m].
        bow: Planar offset of the path at mid-swing, perpendicular to the step [m]; positive
            to the left of the travel direction. See :func:`outward_bow`.
        hold: The planar motion and the yaw end this long before touch-down [s]; the sole
            then only descends. 0: they end with it.
    """

    start: np.ndarray
    end: np.ndarray
    duration: float
    lift_height: float = 0.05
    bow: float = 0.0
    hold: float = 0.0

    def __post_init__(self) -> None:
        for name in ("start", "end"):
            value = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ConfigError(
                    f"SwingTrajectory.{name} must be a finite (x, y, yaw), got {value}",
                    field=name,
                    value=value,
                )
            object.__setattr__(self, name, value)
        if not self.duration > 0.0:
            raise ConfigError(
                f"SwingTrajectory.duration must be > 0 s, got {self.duration}",
                field="duration",
                value=self.duration,
            )
        if not 0.0 <= self.hold < self.duration:
            raise ConfigError(
                f"SwingTrajectory.hold must be in [0, duration = {self.duration}) s, got "
                f"{self.hold}",
                field="hold",
                value=self.hold,
            )
        if not self.lift_height >= 0.0:
            raise ConfigError(
                f"SwingTrajectory.lift_height must be >= 0 m, got {self.lift_height}",
                field="lift_height",
                value=self.lift_height,
            )

    @property
    def planar_duration(self) -> float:
        """Time from lift-off to the end of the planar motion and the yaw [s]."""
        return self.duration - self.hold

    @property
    def delta_yaw(self) -> float:
        """Signed yaw change along the shorter arc [rad]."""
        return float(wrap_angle(self.end[2] - self.start[2]))

    @property
    def lateral(self) -> np.ndarray:
        """Unit vector of positive ``bow``: left of the travel direction, shape (2,).

        For a pure turn in place (no travel) it is the start foot's left (+y) axis.
        """
        travel = self.end[:2] - self.start[:2]
        norm = np.linalg.norm(travel)
        if norm < 1e-9:
            return np.array([-np.sin(self.start[2]), np.cos(self.start[2])])
        return np.array([-travel[1], travel[0]]) / norm

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Swing pose and velocity at times ``t`` (clipped to [0, duration]).

        Args:
            t: Times since lift-off [s], scalar or shape (K,).

        Returns:
            ``pose`` (x, y, z, yaw) [m, m, m, rad] and its time derivative [m/s, rad/s],
            each of shape (K, 4) (or (4,) for a scalar ``t``).
        """
        t_arr = np.asarray(t, dtype=float)
        phase = np.clip(t_arr / self.duration, 0.0, 1.0)  # (K,) of the height
        planar = self.planar_duration
        s, ds = _min_jerk(np.clip(t_arr / planar, 0.0, 1.0))
        ds = ds * (self.duration / planar)  # ds/dt in units of 1/duration
        # Bow profile sin(πs): broad, so the offset is already there while the foot turns
        # near the stance foot's heel or toe; ds/dt = 0 keeps the end velocities zero.
        bump = np.sin(np.pi * s)
        dbump = np.pi * np.cos(np.pi * s) * ds
        travel = self.end[:2] - self.start[:2]
        xy = self.start[:2] + s[..., None] * travel + self.bow * bump[..., None] * self.lateral
        dxy = ds[..., None] * travel + self.bow * dbump[..., None] * self.lateral
        z = self.lift_height * np.sin(np.pi * phase) ** 2
        dz = self.lift_height * np.pi * np.sin(2.0 * np.pi * phase)
        yaw = self.start[2] + s * self.delta_yaw
        dyaw = ds * self.delta_yaw
        inside = (t_arr >= 0.0) & (t_arr <= self.duration)
        pose = np.concatenate([xy, z[..., None], yaw[..., None]], axis=-1)
        velocity = np.concatenate([dxy, dz[..., None], dyaw[..., None]], axis=-1)
        velocity = velocity * (inside[..., None] / self.duration)
        return pose, velocity

    def planar_path(self, t: np.ndarray) -> np.ndarray:
        """(K, 2) planar sole position at the times ``t`` (K,) since lift-off [m].

        The ``xy`` of :meth:`sample`, in the same arithmetic, without the height, the yaw
        and the velocities (the swing feed-forward asks for paths every MPC step).
        """
        s = min_jerk(np.clip(np.asarray(t, dtype=float) / self.planar_duration, 0.0, 1.0))
        bump = np.sin(np.pi * s)
        travel = self.end[:2] - self.start[:2]
        return self.start[:2] + s[..., None] * travel + self.bow * bump[..., None] * self.lateral

    def T_world_swing(self, t: float) -> np.ndarray:
        """Swing-foot frame (sole centre on the sole plane) at time ``t`` [s], shape (4, 4)."""
        return pose_matrix(*self.pose_at(t))

    def pose_at(self, t: float) -> tuple[float, float, float, float]:
        """``(x, y, z, yaw)`` of :meth:`sample` at one time [s].

        In scalar arithmetic: this runs at the IK rate, where numpy's per-call overhead on
        (4,) arrays costs more than the arithmetic.
        """
        phase = min(max(t / self.duration, 0.0), 1.0)
        u = min(max(t / self.planar_duration, 0.0), 1.0)
        s = min_jerk(u)
        bump = self.bow * math.sin(math.pi * s)
        x0, y0, yaw0 = self._start_xyyaw
        dx, dy, lx, ly, dyaw = self._geometry
        z = self.lift_height * math.sin(math.pi * phase) ** 2
        return x0 + s * dx + bump * lx, y0 + s * dy + bump * ly, z, yaw0 + s * dyaw

    def retarget(self, end: npt.ArrayLike, t0: float) -> Retargeted:
        """The same swing sent to another touch-down pose from time ``t0`` on.

        See :class:`Retargeted`.
        """
        return Retargeted(self, np.asarray(end, dtype=float) - self.end, t0)

    @property
    def _start_xyyaw(self) -> tuple[float, float, float]:
        return float(self.start[0]), float(self.start[1]), float(self.start[2])

    @functools.cached_property
    def _geometry(self) -> tuple[float, float, float, float, float]:
        """Travel (dx, dy), unit lateral (lx, ly) and yaw change, as floats."""
        travel, lateral = self.end[:2] - self.start[:2], self.lateral
        return (
            float(travel[0]),
            float(travel[1]),
            float(lateral[0]),
            float(lateral[1]),
            self.delta_yaw,
        )


class Retargeted:
    """A swing whose touch-down pose changed in mid-swing, without a jump of the foot.

    The target moves from the old path to the new end with a minimum-jerk blend over the
    swing's remaining time: ``pose(t) = base(t) + change · h((t − t0)/(T − t0))``, ``h``
    rising from 0 to 1 with zero velocity at both ends. Rebuilding the swing from the
    lift-off pose instead moves the foot's target at once by ``s(t)`` times the change
    (90 % of it late in the swing), which the servos cannot follow: the foot then lands off.

    Args:
        base: The swing so far.
        change: ``(dx, dy, dyaw)`` of the new touch-down pose from the base's [m, m, rad].
        t0: Time of the change, since lift-off [s].
    """

    duration: float
    planar_duration: float

    def __init__(self, base: SwingTrajectory | Retargeted | Retimed, change: np.ndarray, t0: float):
        self.base = base
        self.change = (float(change[0]), float(change[1]), float(change[2]))
        self.duration = float(base.duration)
        self.planar_duration = float(base.planar_duration)
        self.t0 = min(max(t0, 0.0), self.planar_duration)
        self.end: np.ndarray = np.asarray(base.end, dtype=float) + np.asarray(change, dtype=float)

    def pose_at(self, t: float) -> tuple[float, float, float, float]:
        """``(x, y, z, yaw)`` at time ``t`` since lift-off [s]."""
        x, y, z, yaw = self.base.pose_at(t)
        rest = self.planar_duration - self.t0
        u = 1.0 if rest <= 1e-9 else min(max((t - self.t0) / rest, 0.0), 1.0)
        h = min_jerk(u)
        dx, dy, dyaw = self.change
        return x + h * dx, y + h * dy, z, yaw + h * dyaw

    def planar_path(self, t: np.ndarray) -> np.ndarray:
        """(K, 2) planar sole position at the times ``t`` (K,) since lift-off [m]."""
        rest = self.planar_duration - self.t0
        u = np.ones_like(t) if rest <= 1e-9 else np.clip((t - self.t0) / rest, 0.0, 1.0)
        h = min_jerk(u)
        return self.base.planar_path(t) + h[:, None] * np.array(self.change[:2])

    def T_world_swing(self, t: float) -> np.ndarray:
        """Swing-foot frame at time ``t`` [s], shape (4, 4)."""
        return pose_matrix(*self.pose_at(t))

    def retarget(self, end: npt.ArrayLike, t0: float) -> Retargeted:
        """Sent to another touch-down pose again, from ``t0`` on."""
        return Retargeted(self, np.asarray(end, dtype=float) - self.end, t0)


class Retimed:
    """A swing whose touch-down came sooner in mid-swing: the rest of it, played faster.

    The MPC cut the step short (:attr:`~steprot.mpc.plan.Plan.cut`): the swing's clock
    jumped from ``t_from`` to ``t_to`` while the foot was where the swing had it at
    ``t_from``. From ``t_to`` on, the rest of the swing (``t_from`` to touch-down, its
    height included) is played in the time left, so the foot's target does not jump:
    ``pose(t) = base(t_from + (t − t_to) (T − t_from) / (T − t_to))``. Before ``t_to`` (the
    path so far, which the swing feed-forward samples) it is the base shifted by
    ``t_to − t_from``. A retarget (:meth:`retarget`) blends to its new end over at least
    half the time left, whatever the base's ``hold``.

    Args:
        base: The swing so far.
        t_from: The swing's time when the step was cut, since lift-off [s].
        t_to: Its time after the cut (``> t_from``, ``< duration``) [s].
    """

    duration: float
    planar_duration: float

    def __init__(self, base: SwingTrajectory | Retargeted | Retimed, t_from: float, t_to: float):
        duration = float(base.duration)
        if not 0.0 <= t_from < t_to < duration:
            raise ValueError(
                f"Retimed: need 0 <= t_from < t_to < duration, got {t_from}, {t_to}, {duration}"
            )
        self.base, self.t_from, self.t_to = base, float(t_from), float(t_to)
        self.duration = duration
        self.rate = (duration - t_from) / (duration - t_to)
        rest = max(float(base.planar_duration) - t_from, 0.0) / self.rate
        self.planar_duration = t_to + max(rest, 0.5 * (duration - t_to))
        self.end: np.ndarray = np.asarray(base.end, dtype=float)

    def _base_time(self, t: float) -> float:
        if t < self.t_to:
            return t - (self.t_to - self.t_from)
        return self.t_from + (t - self.t_to) * self.rate

    def pose_at(self, t: float) -> tuple[float, float, float, float]:
        """``(x, y, z, yaw)`` at time ``t`` since lift-off [s]."""
        return self.base.pose_at(self._base_time(t))

    def planar_path(self, t: np.ndarray) -> np.ndarray:
        """(K, 2) planar sole position at the times ``t`` (K,) since lift-off [m]."""
        t = np.asarray(t, dtype=float)
        warped = np.where(
            t < self.t_to,
            t - (self.t_to - self.t_from),
            self.t_from + (t - self.t_to) * self.rate,
        )
        return self.base.planar_path(warped)

    def T_world_swing(self, t: float) -> np.ndarray:
        """Swing-foot frame at time ``t`` [s], shape (4, 4)."""
        return pose_matrix(*self.pose_at(t))

    def retarget(self, end: npt.ArrayLike, t0: float) -> Retargeted:
        """Sent to another touch-down pose, from ``t0`` on (:class:`Retargeted`)."""
        return Retargeted(self, np.asarray(end, dtype=float) - self.end, t0)


def min_planar_gap(
    trajectory: SwingTrajectory,
    stance: npt.ArrayLike,
    *,
    length: float,
    width: float,
    samples: int = 101,
) -> float:
    """Smallest footprint gap between the swing and stance soles along the swing [m].

    Args:
        trajectory: The swing.
        stance: Stance footstep (x, y, yaw) [m, m, rad].
        length: Sole length [m].
        width: Sole width [m].
        samples: Number of evenly spaced instants checked.

    Returns:
        The minimum of :func:`rectangle_gap` over the sampled swing (negative on overlap).
    """
    poses, _ = trajectory.sample(np.linspace(0.0, trajectory.duration, samples))
    return min(rectangle_gap(p[[0, 1, 3]], stance, length=length, width=width) for p in poses)


def outward_bow(
    start: npt.ArrayLike,
    end: npt.ArrayLike,
    stance: npt.ArrayLike,
    *,
    length: float,
    width: float,
    clearance: float = 0.02,
    max_bow: float = 0.15,
    samples: int = 101,
) -> float:
    """Smallest bow away from the stance foot giving a planar clearance along the swing.

    The direction is the side of the travel line opposite the stance foot. If the straight
    path already clears, the bow is 0. The search stops at ``max_bow``; when even that does
    not reach the clearance (for example when the end poses themselves are too close), it
    returns ``max_bow`` and the caller should check :func:`min_planar_gap`.

    Args:
        start: Lift-off footstep (x, y, yaw) [m, m, rad].
        end: Touch-down footstep (x, y, yaw).
        stance: Stance footstep (x, y, yaw).
        length: Sole length [m].
        width: Sole width [m].
        clearance: Required footprint gap [m].
        max_bow: Largest bow tried [m].
        samples: Instants of the swing checked (see :func:`min_planar_gap`).

    Returns:
        Signed bow for :class:`SwingTrajectory` [m].
    """
    straight = SwingTrajectory(np.asarray(start), np.asarray(end), duration=1.0, lift_height=0.0)
    stance_arr = np.asarray(stance, dtype=float)
    side = np.dot(stance_arr[:2] - 0.5 * (straight.start[:2] + straight.end[:2]), straight.lateral)
    sign = -1.0 if side > 0.0 else 1.0

    def gap(bow: float) -> float:
        trial = SwingTrajectory(straight.start, straight.end, 1.0, 0.0, sign * bow)
        return min_planar_gap(trial, stance_arr, length=length, width=width, samples=samples)

    if gap(0.0) >= clearance:
        return 0.0
    if gap(max_bow) < clearance:
        return sign * max_bow
    lo, hi = 0.0, max_bow
    for _ in range(30):  # bisection to 1e-10 m
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if gap(mid) >= clearance else (mid, hi)
    return sign * hi


Swing = SwingTrajectory | Retargeted | Retimed
"""A swing the walker can follow: planned from lift-off, retargeted or cut short since."""


def swing_to(
    nxt: Footstep,
    landed: dict[Side, np.ndarray],
    duration: float,
    settings: WalkSettings,
    sole: SoleGeometry,
) -> tuple[Side, SwingTrajectory]:
    """The swing of the foot that lands on ``nxt``, from its landed pose: ``(side, swing)``.

    It bows outwards when the straight path would pass closer than ``swing_clearance`` to
    the stance sole (the robot's ``sole``).
    """
    tracking = settings.tracking
    end = np.array([*nxt.position, nxt.yaw])
    start = landed[nxt.side]
    bow = outward_bow(
        start,
        end,
        landed[nxt.side.other],
        length=sole.length,
        width=sole.width,
        clearance=tracking.swing_clearance,
        samples=25,
    )
    return nxt.side, SwingTrajectory(
        start, end, duration, tracking.lift_height, bow, tracking.touchdown_hold
    )
