"""What the viewer draws, as plain data: shared by the live view, the replay and the export.

A :class:`SceneGeometry` holds the sizes that do not change during a run (feet, CoM box,
safety distance, field of view); a :class:`SceneFrame` is one instant (robot, pedestrians,
footsteps, previews). Neither knows about viser.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from steprot.geometry.constraints import reduced_sizes
from steprot.mpc.plan import Plan
from steprot.mpc.settings import MPCSettings
from steprot.resources import DEFAULT_ROBOT


@dataclass(frozen=True)
class FootView:
    """A footstep as drawn.

    Attributes:
        x: Sole centre x [m].
        y: Sole centre y [m].
        yaw: Yaw [rad].
        side: +1 left, -1 right.
        interval: Rotation interval ``(θ_lo, θ_hi)`` [rad], eq. (19); ``None`` when unknown
            or when the foot is fixed.
    """

    x: float
    y: float
    yaw: float
    side: int
    interval: tuple[float, float] | None = None

    @property
    def rotates(self) -> bool:
        """Whether the interval has a length worth drawing (> 0.01°)."""
        return self.interval is not None and self.interval[1] - self.interval[0] > 2e-4


PUSH_HOLD = 0.5
"""A push is shown this long after it ends [s], so that it is seen at playback speed."""


@dataclass(frozen=True)
class PushView:
    """A push as drawn: while it acts and for :data:`PUSH_HOLD` after.

    Attributes:
        at_s: When it started [s].
        duration_s: How long it lasted [s].
        dv: Its velocity change of the whole robot, world frame (x, y) [m/s].
        acting: Whether the push still acts at the frame's time (else it is held).
    """

    at_s: float
    duration_s: float
    dv: tuple[float, float]
    acting: bool

    @property
    def speed(self) -> float:
        """``‖Δv‖`` [m/s]."""
        return math.hypot(*self.dv)


def pushes_shown(
    time_s: float, at_s: np.ndarray, duration_s: np.ndarray, dv: np.ndarray
) -> tuple[PushView, ...]:
    """The pushes shown at a time: started at or before it, ended less than PUSH_HOLD ago.

    Args:
        time_s: The frame's time [s].
        at_s: Start of each push [s], shape (P,).
        duration_s: Length of each push [s], shape (P,).
        dv: Velocity change of each push [m/s], shape (P, 2).
    """
    t = time_s + 1e-9  # a frame logged at the push's start may read 1e-12 s early
    return tuple(
        PushView(float(t0), float(d), (float(v[0]), float(v[1])), bool(t < t0 + d))
        for t0, d, v in zip(at_s, duration_s, dv, strict=True)
        if t0 <= t < t0 + d + PUSH_HOLD
    )


@dataclass(frozen=True)
class SceneGeometry:
    """Sizes fixed over a run.

    Attributes:
        foot: Real sole ``(l, w)`` [m].
        reduced_foot: Reduced sole ``(l̂, ŵ)`` of the safe constraints, eqs. (7), (9) [m].
        com_box: CoM box ``(L, W)`` of eq. (10), reduced to ``(L̂, Ŵ)`` for the safe method [m].
        com_height: CoM height ``h`` [m].
        safety_distance: ``D`` [m].
        fov_radius: ``R`` [m].
        pedestrian_radius: Cylinder radius [m].
        pedestrian_height: Cylinder height [m].
        robot: The robot folder whose meshes are drawn (``robots/<robot>/``).
    """

    foot: tuple[float, float] = (0.25, 0.125)
    reduced_foot: tuple[float, float] = (0.25, 0.125)
    com_box: tuple[float, float] = (0.3, 0.3)
    com_height: float = 0.8
    safety_distance: float = 1.0
    fov_radius: float = 4.0
    pedestrian_radius: float = 0.25
    pedestrian_height: float = 1.7
    robot: str = DEFAULT_ROBOT

    @classmethod
    def from_settings(
        cls,
        settings: MPCSettings,
        *,
        pedestrian_radius: float = 0.25,
        pedestrian_height: float = 1.7,
        robot: str = DEFAULT_ROBOT,
    ) -> SceneGeometry:
        """The geometry of an MPC configuration (reduced sizes from its Δθ)."""
        r = settings.robot
        box = (r.stride_length, r.stride_width)
        if settings.method == "safe":
            box = reduced_sizes(settings.dtheta, *box)
        return cls(
            foot=(r.foot_length, r.foot_width),
            reduced_foot=settings.reduced_foot,
            com_box=box,
            com_height=r.com_height,
            safety_distance=settings.safety_distance,
            fov_radius=settings.fov_radius,
            pedestrian_radius=pedestrian_radius,
            pedestrian_height=pedestrian_height,
            robot=robot,
        )


@dataclass(frozen=True)
class RobotPose:
    """Full-robot pose.

    Attributes:
        qpos: MuJoCo qpos of Talos (free joint x y z qw qx qy qz, then the joints).
    """

    qpos: np.ndarray


@dataclass(frozen=True)
class SceneFrame:
    """One instant of a run.

    Attributes:
        time: Time [s] (negative while settling).
        com: CoM position [m], shape (3,).
        robot: Full-robot pose, or ``None`` to draw the robot as its CoM point.
        pedestrians: Pedestrian positions [m], shape (K, 2).
        support: The current support foot, or ``None``.
        planned: The MPC's free footsteps (with their intervals when known).
        executed: Footsteps the robot stood on so far, oldest first.
        com_preview: Planned CoM over the horizon [m], shape (N + 1, 2), or ``None``.
        cop_preview: Planned CoP over the horizon [m], shape (N + 1, 2), or ``None``.
        com_trail: CoM path walked so far [m], shape (P, 2), or ``None``.
        infeasible_causes: When the latest MPC step was infeasible, the constraint families
            that made it so (:mod:`steprot.mpc.diagnosis`); empty otherwise.
        infeasible_by: How far that QP was from feasible, the sum of its least relaxation
            [m] (:func:`~steprot.mpc.diagnosis.total_relaxation`); 0 otherwise or unknown.
        fallback: What that step executed instead (:func:`fallback_of`); empty when feasible.
        pushes: The pushes shown (:func:`pushes_shown`), drawn at the robot's base.
        com_estimated: (2,) the CoM position the controller acted on [m] (estimated,
            noisy, delayed), or ``None`` when it read the simulator's truth or the run does
            not say.
    """

    time: float
    com: np.ndarray
    robot: RobotPose | None = None
    pedestrians: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    support: FootView | None = None
    planned: tuple[FootView, ...] = ()
    executed: tuple[FootView, ...] = ()
    com_preview: np.ndarray | None = None
    cop_preview: np.ndarray | None = None
    com_trail: np.ndarray | None = None
    infeasible_causes: tuple[str, ...] = ()
    infeasible_by: float = 0.0
    fallback: str = ""
    pushes: tuple[PushView, ...] = ()
    com_estimated: np.ndarray | None = None


def fallback_of(plan: Plan) -> str:
    """What an MPC step executed when its QPs were infeasible, in words (:func:`fallback_words`)."""
    return fallback_words(plan.feasible, plan.relaxed, plan.without_pedestrians)


def fallback_words(feasible: bool, relaxed: bool, without_pedestrians: bool) -> str:
    """What a step executed, from the flags of a :class:`Plan` or of a walk log.

    ``""`` for a feasible step, else ``"plan without pedestrians"`` (the last resort),
    ``"relaxed plan"`` (a fallback's, e.g. the reduced safety distance) or ``"last plan"``
    (the last feasible one, the paper's).
    """
    if feasible:
        return ""
    if without_pedestrians:
        return "plan without pedestrians"
    return "relaxed plan" if relaxed else "last plan"


def foot_views(plan: Plan) -> tuple[FootView, tuple[FootView, ...]]:
    """Support foot and free footsteps of a plan, with their rotation intervals.

    Args:
        plan: An MPC plan.

    Returns:
        ``(support, planned)``.
    """
    views = [
        FootView(
            float(f.position[0]),
            float(f.position[1]),
            float(f.yaw),
            int(f.side),
            None if f.fixed else (float(f.interval[0]), float(f.interval[1])),
        )
        for f in plan.footsteps
    ]
    return views[0], tuple(views[1:])


def com_box_centre(foot: FootView, width: float) -> tuple[float, float]:
    """Centre of the CoM box of eq. (10) in the foot's frame [m].

    The box spans ``[0, W]`` laterally towards the other foot: inward of a right foot is +y.
    """
    return 0.0, -foot.side * 0.5 * width


def yaw_quaternion(yaw: float) -> np.ndarray:
    """Quaternion ``(w, x, y, z)`` of a rotation by ``yaw`` [rad] about z, shape (4,)."""
    return np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
