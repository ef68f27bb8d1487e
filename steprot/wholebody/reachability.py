"""Where Talos can put its next foot: a Placo reachability sweep and the polygon fitted to it.

**Setup.** The right (stance) sole centre at the origin, yaw 0; the left foot's target
``(x, y, Δψ)`` in that frame; the CoM at the height ``h`` of the reduced model; the trunk
upright at the feet's mean yaw (as the walker keeps it). One :class:`ReachProbe` check runs
Placo's IK (:class:`~steprot.wholebody.ik.WholeBodyIK`: hard feet, soft CoM and trunk,
joint limits) from a nominal double-support pose to the target in stages, and accepts it
only if the IK really got there (:class:`ReachCriteria`): Placo does not raise on an
unreachable hard target, it returns a pose with drifted feet.

**CoM at touchdown.** The MPC constrains the CoM of the sample before a step switch to the
stance foot's box (10) and that of the switching sample, which belongs to the new foot, to
the new foot's box: the swing lands between the two, so its CoM lies in
``box(stance) ∩ box(next)`` (lateral ``[0, W]`` towards the other foot, ``±L/2`` along each
foot). A step is reached only if the IK reaches it for **every vertex** of that intersection
(:func:`touchdown_coms`): the extreme CoMs the MPC may command, the CoM over the stance
sole among them for the usual lateral spacings. The walker lands the swing 0.05 s before the
switching sample (2-3 cm of CoM travel, which the polygon's margin covers). Steps longer
than ``L`` or wider than ``2W`` make the two boxes disjoint: the next box is then grown just
enough to touch (the least total lengthening and widening), which puts the CoM on the
stance box's edge nearest the next foot. The MPC cannot plan such steps with these boxes,
but the region then says what the legs can do with the CoM as near as it can be to where
the MPC would put it.

**Swing.** The swing to a step must be reachable too: the walker's swing (minimum-jerk
travel, 5 cm sin² lift) moves the foot out faster than the CoM, which accelerates as a
pendulum from the stance sole; lifting a foot that is out to the side steepens the leg. Each
step is therefore also checked at a few phases of the swing from the side-by-side stand
pose, with the CoM of a first step from standing (:func:`check_step`): in MuJoCo, lateral
steps beyond ≈ 0.55 m from rest ran the swing ankle roll into its limit mid-swing, while
their touchdown poses were reached with room to spare. And the other foot must be able to
leave: after a wide step, lifting the trailing foot while the CoM moves over the new foot
ran the trailing ankle roll into its limit; each step is checked at the start of that next
swing too.

**Sweep.** Rays from a point inside the region, per relative yaw: the target steps outward
until a check fails, then bisects (:func:`sweep`). Rays towards the stance foot stop at the
lateral line ``y = separation``: the leg-crossing constraint (4), with ``d`` of (5), keeps
the feet apart, not the region.

**Fit.** :func:`fit_region` takes the measured reach (the smallest radius over the yaws),
erodes it by a margin and fits a convex polygon with at most ``max_vertices`` vertices
inside it, every outer edge with ``b ≥ 0`` (:mod:`steprot.geometry.inscribe`,
:mod:`steprot.geometry.region`).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt
from scipy.optimize import linprog

from steprot.errors import ConfigError, SolverError, SteprotError
from steprot.geometry.constraints import Side
from steprot.geometry.inscribe import inscribed_polygon
from steprot.geometry.region import StepRegion
from steprot.sim import talos
from steprot.wholebody.ik import IKSettings, WholeBodyIK

logger = logging.getLogger(__name__)

KNEES = ("leg_left_4_joint", "leg_right_4_joint")


def _pose(x: float, y: float, yaw: float, z: float = 0.0) -> np.ndarray:
    """Flat foot frame: translation (x, y, z) [m], yaw [rad], shape (4, 4)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])


def swing_poses(
    start: npt.ArrayLike, end: npt.ArrayLike, phases: npt.ArrayLike, lift_height: float
) -> np.ndarray:
    """Swing-foot poses of the walker's profile at phases of the swing, straight path.

    The profile of :class:`steprot.wholebody.swing.SwingTrajectory` (kept in step with it
    by a test): minimum-jerk travel and yaw ``s(φ) = 10φ³ − 15φ⁴ + 6φ⁵``, height
    ``lift_height sin²(πφ)``.

    Args:
        start: Lift-off (x, y, yaw) [m, m, rad].
        end: Touch-down (x, y, yaw).
        phases: Fractions of the swing time φ in [0, 1], (K,).
        lift_height: Sole height at mid-swing [m].

    Returns:
        (K, 4) poses (x, y, z, yaw).
    """
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    phi = np.clip(np.asarray(phases, dtype=float), 0.0, 1.0)[:, None]
    s = phi**3 * (10.0 - 15.0 * phi + 6.0 * phi**2)
    xy_yaw = a + s * (b - a)  # (K, 3); yaws within ±30 deg: no wrapping needed
    z = lift_height * np.sin(np.pi * phi) ** 2
    return np.hstack([xy_yaw[:, :2], z, xy_yaw[:, 2:]])


def _clip(polygon: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Part of a convex polygon (K, 2) where ``normalᵀ p ≤ offset`` (Sutherland-Hodgman)."""
    if len(polygon) == 0:
        return polygon
    side = polygon @ normal - offset  # (K,) > 0 outside
    out = []
    for k in range(len(polygon)):
        a, b = polygon[k], polygon[(k + 1) % len(polygon)]
        sa, sb = side[k], side[(k + 1) % len(polygon)]
        if sa <= 0.0:
            out.append(a)
        if (sa < 0.0 < sb) or (sb < 0.0 < sa):
            out.append(a + (sa / (sa - sb)) * (b - a))
    return np.array(out).reshape(-1, 2)


def _box_halfplanes(
    centre: np.ndarray, yaw: float, along: tuple[float, float], across: tuple[float, float]
) -> list[tuple[np.ndarray, float]]:
    """Half-planes of a box ``along ∈ [lo, hi]``, ``across ∈ [lo, hi]`` in a foot's frame."""
    ex = np.array([math.cos(yaw), math.sin(yaw)])
    ey = np.array([-math.sin(yaw), math.cos(yaw)])
    c = np.asarray(centre, dtype=float)
    return [
        (ex, along[1] + ex @ c),
        (-ex, -along[0] - ex @ c),
        (ey, across[1] + ey @ c),
        (-ey, -across[0] - ey @ c),
    ]


def _least_growth(q: np.ndarray, yaw: float, half: float, width: float) -> tuple[float, float]:
    """Growth (along, across) [m] of the next CoM box that makes it touch the stance box.

    The least total growth (an LP over the CoM and the two growths): a step longer than
    ``L`` lengthens the box, one wider than ``2W`` widens it. (Widening or lengthening
    first instead puts the CoM far behind or beside a rotated foot to save millimetres.)
    """
    ex = np.array([math.cos(yaw), math.sin(yaw)])
    ey = np.array([-math.sin(yaw), math.cos(yaw)])
    # Variables (c_x, c_y, along, across); rows: the next box grown, in its own frame.
    a_ub = np.array([[*ex, -1.0, 0.0], [*-ex, -1.0, 0.0], [*ey, 0.0, -1.0], [*-ey, 0.0, -1.0]])
    b_ub = np.array([half + ex @ q, half - ex @ q, ey @ q, width - ey @ q])
    bounds = [(-half, half), (0.0, width), (0.0, None), (0.0, None)]
    result = linprog([0.0, 0.0, 1.0, 1.0], A_ub=a_ub, b_ub=b_ub, bounds=bounds)
    if not result.success:  # pragma: no cover - the LP is always feasible and bounded
        raise SteprotError(f"CoM box growth LP failed: {result.message}")
    return float(result.x[2]), float(result.x[3])


def touchdown_coms(
    target: npt.ArrayLike,
    yaw: float,
    stride_length: float,
    stride_width: float,
) -> np.ndarray:
    """CoMs the MPC may command when the left foot lands at ``target`` (module docstring).

    Args:
        target: Left (next) foot centre in the right stance foot's frame [m], (2,).
        yaw: Its yaw relative to the stance foot [rad].
        stride_length: CoM box length ``L`` [m] (``±L/2`` along each foot).
        stride_width: CoM box width ``W`` [m] (``[0, W]`` towards the other foot).

    Returns:
        Vertices of ``box(stance) ∩ box(next)``, (K, 2) [m] in the stance frame. When they
        are disjoint, the next box is lengthened and widened just enough to touch
        (:func:`_least_growth`).
    """
    half = 0.5 * stride_length
    stance = np.array([[-half, 0.0], [half, 0.0], [half, stride_width], [-half, stride_width]])
    q = np.asarray(target, dtype=float)

    def meet(along: float, across: float) -> np.ndarray:
        poly = stance
        # The left foot's box is on its inner (right, -y) side.
        sides = _box_halfplanes(
            q, yaw, (-half - along, half + along), (-stride_width - across, across)
        )
        for n, b in sides:
            poly = _clip(poly, n, b)
        return poly

    poly = meet(0.0, 0.0)
    if len(poly) == 0:
        along, across = _least_growth(q, yaw, half, stride_width)
        poly = meet(along + 1e-6, across + 1e-6)  # the LP meets its rows to ~1e-9
    keep = [p for k, p in enumerate(poly) if all(np.linalg.norm(p - r) > 1e-4 for r in poly[:k])]
    return np.array(keep)


@dataclass(frozen=True)
class ReachCriteria:
    """When an IK solution counts as reaching a step.

    Attributes:
        foot_position: Largest foot position residual (either foot) [m].
        foot_angle: Largest foot orientation residual [rad].
        com_position: Largest CoM residual [m] (the CoM task is soft).
        trunk_angle: Largest trunk orientation error from upright at the target yaw [rad].
        joint_margin: Smallest distance of every leg joint from its limits [rad]: room for
            the servos' tracking error (≈ 1e-3 rad at kp 30000) and the feedback; the
            polygon's margin in position adds more.
        knee_bend: Smallest knee angle [rad] (0 is straight: near it the leg is singular and
            steps oscillate and stop short).
        stages: The target moves from the nominal pose in this many equal stages.
        iterations: IK iterations per stage; the last stage gets twice as many.
    """

    foot_position: float = 1e-3
    foot_angle: float = math.radians(0.1)
    com_position: float = 2e-3
    trunk_angle: float = math.radians(1.0)
    joint_margin: float = 0.02
    knee_bend: float = 0.2
    stages: int = 4
    iterations: int = 8

    def __post_init__(self) -> None:
        for name in ("foot_position", "foot_angle", "com_position", "trunk_angle"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(
                    f"ReachCriteria.{name} must be > 0, got {getattr(self, name)}", field=name
                )
        for name in ("joint_margin", "knee_bend"):
            if not getattr(self, name) >= 0.0:
                raise ConfigError(
                    f"ReachCriteria.{name} must be >= 0 rad, got {getattr(self, name)}",
                    field=name,
                )
        for name in ("stages", "iterations"):
            if getattr(self, name) < 1:
                raise ConfigError(
                    f"ReachCriteria.{name} must be >= 1, got {getattr(self, name)}", field=name
                )


@dataclass(frozen=True)
class ReachCheck:
    """One IK check of a step with one CoM.

    Attributes:
        reached: Every criterion holds.
        limit: What failed first ("" when reached): ``"foot residual"``, ``"CoM residual"``,
            ``"trunk tilt"``, ``"joint <name>"``, ``"knee <name> straight"``.
        foot_error: Largest foot position residual [m].
        com_error: CoM residual [m].
        joint: The leg joint closest to a limit.
        joint_margin: Its distance from that limit [rad].
    """

    reached: bool
    limit: str
    foot_error: float
    com_error: float
    joint: str
    joint_margin: float


class ReachProbe:
    """Placo IK checks of the next foot's pose, right stance foot at the origin.

    Args:
        com_height: CoM height above the soles [m].
        criteria: When the IK counts as reaching.
        ik: A whole-body IK to use (its state is overwritten); by default a new one without
            velocity limits (a static reach, not a motion).

    Raises:
        SteprotError: The Talos model files are missing, or the nominal pose is not reached.
    """

    def __init__(
        self,
        com_height: float = 0.80,
        criteria: ReachCriteria | None = None,
        *,
        ik: WholeBodyIK | None = None,
    ):
        self.com_height = com_height
        self.criteria = criteria or ReachCriteria()
        model = talos.load_model()
        names = talos.actuated_joint_names(model)
        self.ik = ik or WholeBodyIK(
            settings=IKSettings(velocity_limits=False), actuated_joint_names=names
        )
        names = self.ik.joint_map.mujoco_names
        self._legs = np.array([names.index(n) for n in talos.LEG_JOINT_NAMES])
        self._knees = np.array([names.index(n) for n in KNEES])
        lower, upper = self.ik.joint_limits()
        self._lower, self._upper = lower[self._legs], upper[self._legs]
        key = model.key(talos.STAND_KEYFRAME)
        qpos = key.qpos[talos.joint_qpos_indices(model, names)]
        self.ik.set_state(key.qpos[:7], qpos)
        self.ik.set_posture(qpos)
        # Shift the base so that the right sole centre is at the origin.
        base = self.ik.free_joint_qpos()
        base[:2] -= self.ik.T_world_foot(Side.RIGHT)[:2, 3]
        self.ik.set_free_joint_qpos(base)
        left = self.ik.T_world_foot(Side.LEFT)[:2, 3]
        self.nominal_foot = np.array([left[0], left[1], 0.0])
        """The stand pose's left foot (x, y, yaw) the stages start from [m, m, rad]."""
        self.nominal_com = np.array([0.0, 0.5 * left[1]])
        for _ in range(200):
            self._solve(self.nominal_foot, self.nominal_com)
        check = self._check(self.nominal_foot, self.nominal_com)
        if not check.reached:
            raise SteprotError(f"the nominal pose at h = {com_height} m is not reached: {check}")
        self._q_nominal = np.array(self.ik.robot.state.q)

    def _solve(self, foot: np.ndarray, com: np.ndarray, lift: float = 0.0) -> None:
        try:
            self.ik.solve(
                _pose(float(foot[0]), float(foot[1]), float(foot[2]), lift),
                _pose(0.0, 0.0, 0.0),
                np.array([com[0], com[1], self.com_height]),
                0.5 * float(foot[2]),
                0.01,
            )
        except SolverError:
            pass  # a failed QP leaves the state where it was: the residuals will show it

    def _check(self, foot: np.ndarray, com: np.ndarray, lift: float = 0.0) -> ReachCheck:
        cr, ik = self.criteria, self.ik
        res = ik.errors(
            _pose(float(foot[0]), float(foot[1]), float(foot[2]), lift),
            _pose(0.0, 0.0, 0.0),
            [*com, self.com_height],
        )
        R_trunk = np.asarray(ik.robot.get_T_world_frame(talos.TRUNK_FRAME))[:3, :3]
        R_target = _pose(0.0, 0.0, 0.5 * float(foot[2]))[:3, :3]
        cos_trunk = 0.5 * (np.trace(R_target.T @ R_trunk) - 1.0)
        trunk = math.acos(min(1.0, max(-1.0, cos_trunk)))
        q = ik.joint_positions()
        margins = np.minimum(q[self._legs] - self._lower, self._upper - q[self._legs])
        tight = int(np.argmin(margins))
        joint = talos.LEG_JOINT_NAMES[tight]
        knee = int(np.argmin(q[self._knees]))
        if res.max_foot_position > cr.foot_position or res.max_foot_angle > cr.foot_angle:
            limit = "foot residual"
        elif res.com_position > cr.com_position:
            limit = "CoM residual"
        elif trunk > cr.trunk_angle:
            limit = "trunk tilt"
        elif margins[tight] < cr.joint_margin:
            limit = f"joint {joint}"
        elif q[self._knees][knee] < cr.knee_bend:
            limit = f"knee {KNEES[knee]} straight"
        else:
            limit = ""
        return ReachCheck(
            not limit, limit, res.max_foot_position, res.com_position, joint, float(margins[tight])
        )

    def check(self, target: npt.ArrayLike, com: npt.ArrayLike, *, lift: float = 0.0) -> ReachCheck:
        """Whether the IK reaches the left foot at ``target`` with the CoM at ``com``.

        Args:
            target: Left foot (x, y, yaw) in the right foot's frame [m, m, rad].
            com: Horizontal CoM (x, y) in that frame [m] (at :attr:`com_height`).
            lift: Height of the left sole above the floor [m] (a swing pose).

        Returns:
            The check of the pose the IK converged to from the nominal pose.
        """
        foot = np.asarray(target, dtype=float).reshape(3)
        c = np.asarray(com, dtype=float).reshape(2)
        self.ik.robot.state.q = self._q_nominal.copy()
        self.ik.robot.update_kinematics()
        cr = self.criteria
        for stage in range(1, cr.stages + 1):
            s = stage / cr.stages
            foot_s = self.nominal_foot + s * (foot - self.nominal_foot)
            com_s = self.nominal_com + s * (c - self.nominal_com)
            for _ in range(cr.iterations * (2 if stage == cr.stages else 1)):
                self._solve(foot_s, com_s, s * lift)
        return self._check(foot, c, lift)


@dataclass(frozen=True)
class SweepSettings:
    """Conditions and resolution of a reachability sweep.

    Attributes:
        com_height: CoM height ``h`` [m] (the reduced model's).
        stride_length: CoM box ``L`` [m], see :func:`touchdown_coms`.
        stride_width: CoM box ``W`` [m].
        separation: Inner lateral line ``y = separation`` the rays stop at [m] (the feet
            spacing of the leg-crossing constraint at Δθ = 0).
        swing_time: Single-support time of a step [s] (the walker's 0.8 s step minus its
            0.1 s double support).
        lift_height: Swing sole height at mid-swing [m] (the walker's).
        swing_phases: Fractions of the swing at which the swing pose is checked.
        double_support: Time both feet are down at a step switch [s] (the walker's).
        liftoff_phases: Fractions of the next swing at which the trailing foot's lift-off
            is checked.
        gravity: [m/s²], for the pendulum's CoM during the swing.
        yaws: Relative yaws of the next foot the reach is measured at [rad].
        directions: Number of rays, evenly spaced in angle.
        origin: Where the rays start, inside the region [m] (x, y).
        step: Step along a ray before the bisection [m].
        resolution: Bisection resolution [m].
        max_radius: Longest ray [m].
    """

    com_height: float = 0.80
    stride_length: float = 0.30
    stride_width: float = 0.30
    separation: float = 0.20
    swing_time: float = 0.7
    lift_height: float = 0.05
    swing_phases: tuple[float, ...] = (0.4, 0.55, 0.7, 0.85)
    double_support: float = 0.1
    liftoff_phases: tuple[float, ...] = (0.15, 0.3)
    gravity: float = 9.81
    yaws: tuple[float, ...] = tuple(math.radians(7.5 * k) for k in range(-4, 5))
    directions: int = 48
    origin: tuple[float, float] = (0.0, 0.30)
    step: float = 0.02
    resolution: float = 0.0025
    max_radius: float = 0.9

    def __post_init__(self) -> None:
        if not self.origin[1] > self.separation:
            raise ConfigError(
                f"SweepSettings.origin {self.origin} must lie beyond the inner line "
                f"y = separation = {self.separation} m",
                field="origin",
            )
        if self.directions < 8 or not self.yaws:
            raise ConfigError(
                "SweepSettings needs >= 8 directions and at least one yaw", field="directions"
            )

    @property
    def yaw_range(self) -> tuple[float, float]:
        """Smallest and largest measured relative yaw [rad]."""
        return min(self.yaws), max(self.yaws)


@dataclass(frozen=True)
class ReachRay:
    """Where one ray of the sweep stopped.

    Attributes:
        origin: Where the ray starts, in the stance frame [m] (x, y).
        angle: Its direction [rad].
        yaw: Relative yaw of the next foot [rad].
        radius: Distance reached from the origin [m].
        limit: Why it stopped: a :attr:`ReachCheck.limit`, ``"inner line"`` or
            ``"max radius"``.
        com: The CoM whose check failed [m] (x, y), NaN when none failed.
    """

    origin: tuple[float, float]
    angle: float
    yaw: float
    radius: float
    limit: str
    com: tuple[float, float] = (math.nan, math.nan)

    @property
    def point(self) -> np.ndarray:
        """The ray's end point [m], (2,)."""
        u = np.array([math.cos(self.angle), math.sin(self.angle)])
        return np.asarray(self.origin, dtype=float) + self.radius * u


@dataclass(frozen=True)
class ReachSweep:
    """All rays of a sweep, and the measured reach they give.

    Attributes:
        settings: The sweep's conditions.
        criteria: The reach criteria it used.
        rays: One per (origin, direction, yaw).
    """

    settings: SweepSettings
    criteria: ReachCriteria
    rays: tuple[ReachRay, ...] = field(repr=False)

    def _around(self, rays: Sequence[ReachRay]) -> list[ReachRay]:
        """Rays sorted by the angle of their end point around the sweep's origin."""
        o = self.settings.origin
        return sorted(rays, key=lambda r: math.atan2(r.point[1] - o[1], r.point[0] - o[0]))

    def points(self, yaw: float) -> np.ndarray:
        """End points (R, 2) [m] of the rays at one yaw, around the origin."""
        rays = self._around([r for r in self.rays if math.isclose(r.yaw, yaw)])
        return np.array([r.point for r in rays])

    def reach(self) -> tuple[np.ndarray, list[ReachRay]]:
        """Per ray, the shortest over the yaws: end points (D, 2) around the origin, and rays."""
        shortest: dict[tuple[float, float, float], ReachRay] = {}
        for r in self.rays:
            key = (*r.origin, r.angle)
            if key not in shortest or r.radius < shortest[key].radius:
                shortest[key] = r
        rays = self._around(list(shortest.values()))
        return np.array([r.point for r in rays]), rays

    def within(self, yaw: float) -> ReachSweep:
        """The same sweep restricted to relative yaws ``|Δψ| ≤ yaw`` [rad]."""
        yaws = tuple(y for y in self.settings.yaws if abs(y) <= yaw + 1e-12)
        if not yaws:
            raise ConfigError(
                f"no yaw of the sweep is within ±{math.degrees(yaw):g} deg; measured: "
                f"{[round(math.degrees(y), 3) for y in self.settings.yaws]}",
                field="yaw",
                value=yaw,
            )
        rays = tuple(r for r in self.rays if abs(r.yaw) <= yaw + 1e-12)
        return ReachSweep(dataclasses.replace(self.settings, yaws=yaws), self.criteria, rays)

    def save(self, path: str | Path) -> Path:
        """Write the sweep to an ``.npz`` file (rays as arrays, settings as JSON)."""
        p = Path(path)
        np.savez(
            p,
            origin=np.array([r.origin for r in self.rays]).reshape(-1, 2),
            angle=np.array([r.angle for r in self.rays]),
            yaw=np.array([r.yaw for r in self.rays]),
            radius=np.array([r.radius for r in self.rays]),
            limit=np.array([r.limit for r in self.rays]),
            com=np.array([r.com for r in self.rays]).reshape(-1, 2),
            settings=json.dumps(dataclasses.asdict(self.settings)),
            criteria=json.dumps(dataclasses.asdict(self.criteria)),
        )
        return p

    @classmethod
    def load(cls, path: str | Path) -> ReachSweep:
        """Read a sweep written by :meth:`save`.

        Raises:
            ConfigError: The file is missing or is not a saved sweep.
        """
        try:
            with np.load(Path(path)) as f:
                st = json.loads(str(f["settings"]))
                for key in ("yaws", "origin", "swing_phases", "liftoff_phases"):
                    if key in st:
                        st[key] = tuple(st[key])
                columns = (f["origin"], f["angle"], f["yaw"], f["radius"], f["limit"], f["com"])
                rays = tuple(
                    ReachRay(
                        (float(o[0]), float(o[1])),
                        float(a),
                        float(y),
                        float(r),
                        str(lim),
                        (float(c[0]), float(c[1])),
                    )
                    for o, a, y, r, lim, c in zip(*columns, strict=True)
                )
                criteria = ReachCriteria(**json.loads(str(f["criteria"])))
        except (OSError, KeyError, ValueError, TypeError) as e:
            raise ConfigError(f"{path} is not a saved reachability sweep: {e}") from e
        return cls(SweepSettings(**st), criteria, rays)


def check_step(
    probe: ReachProbe, target: npt.ArrayLike, settings: SweepSettings
) -> tuple[bool, str, np.ndarray]:
    """Whether the next foot can land at a pose, swing there, and the other foot leave.

    At touchdown, with every CoM of :func:`touchdown_coms`. Along the swing, the walker's
    swing profile (:func:`swing_poses`) from the stand pose's foot (side by side), with the
    CoM of a first step from standing: the pendulum from rest with the CoP at the stance
    sole centre, ``c(t) = c_td cosh(ωt) / cosh(ωT)``, ``c_td`` the touchdown CoMs' centre.
    That is where the CoM lags the swing foot most: measured in MuJoCo, lateral steps
    beyond ≈ 0.55 m fail there (the swing ankle roll), not at touchdown. At lift-off of
    the next swing: the trailing (old stance) foot seen from the new one, mirrored into
    this frame, lifted at the start of its swing, while the CoM moves from ``c_td`` over
    the new foot as in a stop on it (``c_td e^{−ωt}``, the capture point on the new sole)
    and the trailing foot swings in beside it; in MuJoCo the trailing ankle roll reached
    its limit there after 0.48 m side steps.

    Args:
        probe: The IK probe.
        target: Next foot (x, y, yaw) in the stance frame [m, m, rad].
        settings: CoM boxes, swing and double support of the sweep.

    Returns:
        ``(reached, limit, com)``: the first failing check's limit (prefixed ``"swing "``
        along the swing, ``"lift-off "`` at the next lift-off) and CoM (NaN if none).
    """
    st = settings
    t = np.asarray(target, dtype=float)
    coms = touchdown_coms(t[:2], float(t[2]), st.stride_length, st.stride_width)
    for com in coms:
        result = probe.check(t, com)
        if not result.reached:
            return False, result.limit, com
    omega = math.sqrt(st.gravity / probe.com_height)
    c_td = coms.mean(axis=0)
    poses = swing_poses(probe.nominal_foot, t, st.swing_phases, st.lift_height)
    for phase, pose in zip(st.swing_phases, poses, strict=True):
        com = c_td * math.cosh(omega * phase * st.swing_time) / math.cosh(omega * st.swing_time)
        result = probe.check(pose[[0, 1, 3]], com, lift=float(pose[2]))
        if not result.reached:
            return False, f"swing {result.limit}", com
    # The old stance foot and the CoM in the new foot's frame, mirrored (y -> -y): the new
    # foot becomes a right stance foot at the origin, the old one a left foot with yaw Δψ.
    c, s = math.cos(t[2]), math.sin(t[2])
    to_new = np.array([[c, s], [s, -c]])  # mirror @ R(Δψ)ᵀ
    back, c_back = to_new @ -t[:2], to_new @ (c_td - t[:2])
    # Its swing closes beside the new foot (the stand pose), as when stopping on it.
    poses = swing_poses([*back, t[2]], probe.nominal_foot, st.liftoff_phases, st.lift_height)
    for phase, pose in zip(st.liftoff_phases, poses, strict=True):
        com = c_back * math.exp(-omega * (st.double_support + phase * st.swing_time))
        result = probe.check(pose[[0, 1, 3]], com, lift=float(pose[2]))
        if not result.reached:
            return False, f"lift-off {result.limit}", com
    return True, "", np.full(2, np.nan)


def sweep(
    probe: ReachProbe,
    settings: SweepSettings | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> ReachSweep:
    """Measure how far the next foot reaches along rays, at every yaw (module docstring).

    Args:
        probe: The IK probe (its CoM height should be ``settings.com_height``).
        settings: Rays, yaws and CoM boxes.
        progress: Called with ``(rays done, rays in all)`` after every ray.

    Returns:
        The sweep.

    Raises:
        SteprotError: The origin itself is not reached at some yaw.
    """
    st = settings or SweepSettings()
    o = np.asarray(st.origin, dtype=float)
    angles = 2.0 * math.pi * np.arange(st.directions) / st.directions
    # Rays from the origin, capped at the inner line, and two along the inner line itself
    # (the inner corners, which the origin's rays cross at a grazing angle).
    plan: list[tuple[np.ndarray, float, float, str]] = []
    for angle in angles:
        cap, capped_by = st.max_radius, "max radius"
        if math.sin(angle) < -1e-12 and (o[1] - st.separation) / -math.sin(angle) < cap:
            cap, capped_by = (o[1] - st.separation) / -math.sin(angle), "inner line"
        plan.append((o, float(angle), cap, capped_by))
    inner = np.array([0.0, st.separation])
    plan += [
        (inner, 0.0, st.max_radius, "max radius"),
        (inner, math.pi, st.max_radius, "max radius"),
    ]
    rays: list[ReachRay] = []
    total = len(st.yaws) * len(plan)
    for yaw in st.yaws:
        for start in (o, inner):
            ok, limit, _ = check_step(probe, [*start, yaw], st)
            if not ok:
                raise SteprotError(
                    f"the sweep's start {start.tolist()} is not reached at yaw "
                    f"{math.degrees(yaw):.1f} deg ({limit}); move it inside the region"
                )
        for start, angle, cap, capped_by in plan:
            rays.append(_march(probe, st, start, angle, float(yaw), cap, capped_by))
            if progress is not None:
                progress(len(rays), total)
        logger.info("yaw %.1f deg swept", math.degrees(yaw))
    return ReachSweep(st, probe.criteria, tuple(rays))


def _march(
    probe: ReachProbe,
    st: SweepSettings,
    start: np.ndarray,
    angle: float,
    yaw: float,
    cap: float,
    capped_by: str,
) -> ReachRay:
    """Step out along one ray until a check fails, then bisect."""
    u = np.array([math.cos(angle), math.sin(angle)])
    origin = (float(start[0]), float(start[1]))
    good = 0.0
    for r in [*np.arange(st.step, cap, st.step), cap]:
        ok, limit, com = check_step(probe, [*(start + r * u), yaw], st)
        if ok:
            good = r
            continue
        bad = r
        while bad - good > st.resolution:
            mid = 0.5 * (good + bad)
            ok_mid, limit_mid, com_mid = check_step(probe, [*(start + mid * u), yaw], st)
            if ok_mid:
                good = mid
            else:
                bad, limit, com = mid, limit_mid, com_mid
        return ReachRay(origin, angle, yaw, good, limit, (float(com[0]), float(com[1])))
    return ReachRay(origin, angle, yaw, cap, capped_by)


def fit_region(
    sweep_result: ReachSweep,
    *,
    margin: float = 0.03,
    max_vertices: int = 8,
    normals: int = 36,
    resolution: float = 0.002,
) -> StepRegion:
    """Convex polygon inside the measured reach minus ``margin`` (module docstring).

    Args:
        sweep_result: The sweep; its shortest ray per direction over the yaws is the reach.
        margin: Distance kept from the measured reach [m].
        max_vertices: Most vertices of the polygon (the inner edge's two included).
        normals: Number of edge directions tried before the reduction.
        resolution: Raster cell size [m].

    Returns:
        The region for a right stance foot, valid for the sweep's yaw range.

    Raises:
        SteprotError: The sweep's origin is not inside the eroded reach, or no polygon with
            so few vertices keeps ``b ≥ 0``.
    """
    st = sweep_result.settings
    boundary, _ = sweep_result.reach()
    try:
        vertices = inscribed_polygon(
            boundary,
            separation=st.separation,
            margin=margin,
            seed=st.origin,
            max_vertices=max_vertices,
            normals=normals,
            resolution=resolution,
        )
    except ValueError as e:
        raise SteprotError(f"cannot fit the step region to the sweep: {e}") from e
    return StepRegion(vertices, st.yaw_range)
