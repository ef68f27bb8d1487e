"""Typed settings of the walking MPC: robot geometry, horizon, method and weights.

Defaults are the paper's Table I (robot) and Table II (Δθ = 30°, I = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Literal

import numpy as np

from steprot.errors import ConfigError, require_number
from steprot.geometry.constraints import adapted_distance, check_interval, reduced_sizes
from steprot.geometry.region import StepRegion
from steprot.mpc.registry import check_solver

Method = Literal["safe", "sqp"]
METHODS: tuple[str, ...] = ("safe", "sqp")
FALLBACKS: tuple[str, ...] = ("last_plan", "soft_pedestrians", "reduced_distance")
LAST_RESORTS: tuple[str, ...] = ("last_plan", "no_pedestrians")


def _require_choice(obj: object, name: str, valid: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in valid:
        raise ConfigError(
            f"{type(obj).__name__}.{name} = {value!r} is unknown; valid: {', '.join(valid)}",
            field=name,
            value=value,
        )


def _require_positive(obj: object, *names: str) -> None:
    for name in names:
        require_number(type(obj).__name__, name, getattr(obj, name), low=0.0, strict=True)


@dataclass(frozen=True)
class RobotParams:
    """Reduced-model description of a biped (paper Table I).

    Attributes:
        name: Label of the profile.
        com_height: CoM height ``h`` above the soles [m].
        gravity: Norm of gravity ``g`` [m/s^2].
        foot_length: Foot (sole) length ``l`` [m].
        foot_width: Foot (sole) width ``w`` [m].
        stride_length: CoM box length ``L`` [m], eq. (10).
        stride_width: CoM box width ``W`` [m], eq. (10).
        foot_separation: Minimal lateral distance between consecutive feet centres at
            ``Δθ = 0`` [m]; ``None`` means ``w`` as in eq. (2).
        step_forward: Largest forward offset of a foot from the previous one, along the
            previous foot [m]; ``None``: no limit (the paper has none: the CoM box bounds
            steps only indirectly).
        step_backward: Largest backward offset, likewise [m].
        step_width: Largest lateral distance between consecutive feet centres [m]; the
            paper's CoM box allows up to about 2 W.
        capture_margin: Distance the terminal capture point (15)/(16) keeps inside the last
            foot's edges [m]; 0 in the paper. A full robot stopping with its capture point on
            the heel edge tips over it.
        step_region: Where the next foot may land in the previous foot's frame, a convex
            polygon (:class:`~steprot.geometry.region.StepRegion`, for a right previous
            foot, mirrored for a left one); ``None``: no such limit (the paper). Its inner
            edge is the leg crossing (2)/(4); the others are safe at both interval ends.
    """

    name: str = "paper"
    com_height: float = 0.80
    gravity: float = 9.81
    foot_length: float = 0.25
    foot_width: float = 0.125
    stride_length: float = 0.30
    stride_width: float = 0.30
    foot_separation: float | None = None
    step_forward: float | None = None
    step_backward: float | None = None
    step_width: float | None = None
    capture_margin: float = 0.0
    step_region: StepRegion | None = None

    def __post_init__(self) -> None:
        _require_positive(
            self,
            "com_height",
            "gravity",
            "foot_length",
            "foot_width",
            "stride_length",
            "stride_width",
        )
        if self.foot_width >= self.foot_length:
            raise ConfigError(
                f"RobotParams.foot_width = {self.foot_width} must be smaller than foot_length "
                f"= {self.foot_length} (eq. 3 needs w < l)",
                field="foot_width",
                value=self.foot_width,
            )
        if self.foot_separation is not None:
            _require_positive(self, "foot_separation")
            if self.foot_separation < self.foot_width:
                raise ConfigError(
                    f"RobotParams.foot_separation = {self.foot_separation} is below the foot "
                    f"width {self.foot_width}: the feet would overlap; use >= foot_width or None",
                    field="foot_separation",
                    value=self.foot_separation,
                )
            if self.foot_separation > self.stride_width:
                raise ConfigError(
                    f"RobotParams.foot_separation = {self.foot_separation} exceeds stride_width "
                    f"= {self.stride_width}: no CoM position could reach both feet",
                    field="foot_separation",
                    value=self.foot_separation,
                )

        if not (
            math.isfinite(self.capture_margin)
            and 0.0 <= self.capture_margin < 0.5 * self.foot_width
        ):
            raise ConfigError(
                f"RobotParams.capture_margin = {self.capture_margin!r} is out of range: it must "
                f"be in [0, foot_width / 2) = [0, {0.5 * self.foot_width:g}) m",
                field="capture_margin",
                value=self.capture_margin,
            )
        for name in ("step_forward", "step_backward", "step_width"):
            if getattr(self, name) is not None:
                _require_positive(self, name)
        if self.step_width is not None and self.step_width < self.separation:
            raise ConfigError(
                f"RobotParams.step_width = {self.step_width} is below the minimal separation "
                f"{self.separation}: no lateral distance satisfies both; raise step_width",
                field="step_width",
                value=self.step_width,
            )

    @property
    def step_limits(self) -> bool:
        """Whether the next foot is limited beyond the leg crossing (a box or a region)."""
        return self.step_box or self.step_region is not None

    @property
    def step_box(self) -> bool:
        """Whether any step-box limit is set."""
        return any(v is not None for v in (self.step_forward, self.step_backward, self.step_width))

    @property
    def separation(self) -> float:
        """Minimal lateral distance between feet centres at ``Δθ = 0`` [m]."""
        return self.foot_width if self.foot_separation is None else self.foot_separation

    @property
    def omega(self) -> float:
        """Natural frequency ``sqrt(g/h)`` of the linear inverted pendulum [1/s]."""
        return math.sqrt(self.gravity / self.com_height)


@dataclass(frozen=True)
class Weights:
    """Diagonal weights ``Q`` of the objective (17).

    Attributes:
        velocity: CoM velocity tracking ``ċ - ċ_ref`` [1/(m/s)^2].
        cop: CoP to foot centre ``p - s_j`` [1/m^2].
        jerk: CoM jerk ``c⃛`` [1/(m/s^3)^2].
        alignment: Foot yaw aligned with the planned CoM velocity,
            ``|ċ| sin(ψ - θ_j)`` linearised in ``θ_j`` [1/(m/s)^2].
        terminal: Terminal capture offset ``p_N - ξ_N`` [1/m^2].
        yaw_regularisation: ``(θ_j - θ_j*)^2`` around the previous iterate [1/rad^2];
            keeps the Hessian positive definite when the robot stands still.
        heading_reference: Share ``β`` of the reference velocity in the heading the feet
            are aligned with, the rest being the CoM's mean velocity over the last gait
            cycle (see :meth:`steprot.mpc.qp.QPBuilder.heading_velocity`), in ``[0, 1]``.
    """

    velocity: float = 1.0
    cop: float = 10.0
    jerk: float = 1e-3
    alignment: float = 10.0
    terminal: float = 1.0
    yaw_regularisation: float = 1e-3
    heading_reference: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 <= self.heading_reference <= 1.0:
            raise ConfigError(
                f"Weights.heading_reference = {self.heading_reference!r} is out of range: it "
                f"is a share in [0, 1]",
                field="heading_reference",
                value=self.heading_reference,
            )
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(
                    f"Weights.{f.name} = {value!r} is invalid: weights must be finite and >= 0",
                    field=f.name,
                    value=value,
                )
        _require_positive(self, "jerk", "yaw_regularisation")


@dataclass(frozen=True)
class MPCSettings:
    """Settings of the walking MPC (paper §IV).

    Attributes:
        robot: Reduced-model robot description.
        sampling_time: ``τ`` [s].
        horizon: Number of samples ``N``.
        samples_per_step: Samples per step (8 → 0.8 s steps, single support).
        free_steps: Number ``J`` of future footsteps that are decision variables.
        method: ``"safe"`` (safe linear constraints) or ``"sqp"`` (linearised originals, eq. 20).
        dtheta: Length of the rotation interval ``Δθ`` [rad].
        iterations: Newton iterations ``I`` per MPC step.
        solver: QP solver name (see :func:`steprot.mpc.registry.available_solvers`).
        safety_distance: Distance ``D`` kept from every pedestrian [m], eq. (13).
        fov_radius: Radius ``R`` of the field of view [m].
        weights: Objective weights.
        step_lock: Samples before a touchdown during which the first free step (position
            and yaw) keeps the value of the previous solution, so that a swing foot can
            land where it was sent; 0 (the paper) lets it move until the last sample.
        step_retarget: Largest move of each coordinate (x, y: a box) of the swinging foot's
            planned position from one MPC step to the next once its swing has started [m];
            ``None`` (the paper) lets the MPC move it anywhere at any time.
        step_retarget_yaw: Likewise for its yaw [rad] per MPC step; ``None``: free within its
            rotation interval (a heading change of the reference can then flip it from one
            end of the interval to the other in mid-swing).
        cop_tightening: How far inside its foot the CoP of a later sample of the horizon is
            planned [m] (robust MPC's constraint tightening, docs/design.md, "Constraints").
            The first sample keeps the whole foot; the bounds close in by
            ``cop_tightening / cop_tightening_samples`` a sample, then stay at
            ``cop_tightening``. A plan then leaves the next MPC step room to absorb a state
            that has moved by a few millimetres, instead of riding the CoP bound all along
            the horizon, where any such move makes the next QP infeasible. 0 (the paper):
            the whole foot at every sample.
        cop_tightening_samples: Samples over which the tightening ramps in (an integer
            ``>= 1``).
        fallback: What a step whose QPs are all infeasible gives the robot: ``"last_plan"``
            (the paper: nothing new; the robot keeps executing its last feasible plan, which
            stops it) or ``"soft_pedestrians"`` (the last QP solved again with its pedestrian
            half-planes soft and every balance constraint hard: a plan that keeps balance
            first and gets as far from the crowd as that allows; :attr:`Plan.relaxed`) or
            ``"reduced_distance"`` (the step's QPs solved again with the safety distance
            lowered to ``fallback_distance``, every other constraint unchanged: a plan from
            the current state that lets pedestrians come closer; :attr:`Plan.relaxed`).
        fallback_distance: The safety distance of the ``"reduced_distance"`` fallback [m],
            below ``safety_distance``.
        last_resort: What a step gives the robot when the fallback has no plan either:
            ``"last_plan"`` (the paper's: keep executing the last feasible plan) or
            ``"no_pedestrians"`` (the step's QPs solved again without the pedestrian
            half-planes, every balance and footstep constraint kept: a plan from the current
            state that follows the reference and lets pedestrians come as close as they
            walk, instead of an old plan executed open loop that ends standing in their path;
            :attr:`Plan.relaxed` and :attr:`Plan.without_pedestrians`). Not with
            ``"soft_pedestrians"``, whose QP is infeasible only when this one is too.
        diagnose: Diagnose every infeasible QP (:func:`steprot.mpc.diagnosis.diagnose`, the
            least relaxation only: ≈ 0.7 ms, against ≈ 0.1 ms for a solve); the families it
            relaxes are the iterate report's ``causes``.
        screening: Rows whose slack at the warm start exceeds this [m] are left out of the
            first solve and added back if the solution violates them (the result is the
            full QP's optimum, see :func:`steprot.mpc.solvers.solve`); ``None`` (the default)
            solves every row every time: qpmad gains nothing from screening, quadprog does.
    """

    robot: RobotParams = field(default_factory=RobotParams)
    sampling_time: float = 0.1
    horizon: int = 18
    samples_per_step: int = 8
    free_steps: int = 2
    method: str = "safe"
    dtheta: float = math.radians(30.0)
    iterations: int = 1
    solver: str = "qpmad"
    safety_distance: float = 1.0
    fov_radius: float = 4.0
    weights: Weights = field(default_factory=Weights)
    screening: float | None = None
    fallback: str = "last_plan"
    fallback_distance: float = 0.8
    last_resort: str = "last_plan"
    diagnose: bool = True
    step_lock: int = 0
    step_retarget: float | None = None
    step_retarget_yaw: float | None = None
    cop_tightening: float = 0.0
    cop_tightening_samples: int = 3

    def __post_init__(self) -> None:
        _require_positive(self, "sampling_time", "safety_distance", "fov_radius")
        for name in ("screening", "step_retarget", "step_retarget_yaw"):
            if getattr(self, name) is not None:
                _require_positive(self, name)
        if not (isinstance(self.step_lock, int) and 0 <= self.step_lock < self.samples_per_step):
            raise ConfigError(
                f"MPCSettings.step_lock = {self.step_lock!r} is invalid: it must be an integer "
                f"in 0..{self.samples_per_step - 1} (samples before a touchdown)",
                field="step_lock",
                value=self.step_lock,
            )
        for name in (
            "horizon",
            "samples_per_step",
            "free_steps",
            "iterations",
            "cop_tightening_samples",
        ):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ConfigError(
                    f"MPCSettings.{name} = {value!r} is invalid: it must be an integer >= 1",
                    field=name,
                    value=value,
                )
        # The horizon must reach every free step: the J-th step starts at the latest
        # (J - 1) * samples_per_step + 1 samples ahead (right after a step switch).
        needed = (self.free_steps - 1) * self.samples_per_step + 1
        if self.horizon < needed:
            raise ConfigError(
                f"MPCSettings.horizon = {self.horizon} is too short for free_steps = "
                f"{self.free_steps} with samples_per_step = {self.samples_per_step}: the last "
                f"free step would never be under a sample; use horizon >= {needed}",
                field="horizon",
                value=self.horizon,
            )
        _require_choice(self, "fallback", FALLBACKS)
        _require_positive(self, "fallback_distance")
        _require_choice(self, "last_resort", LAST_RESORTS)
        if self.last_resort == "no_pedestrians" and self.fallback == "soft_pedestrians":
            raise ConfigError(
                "MPCSettings.last_resort = 'no_pedestrians' adds nothing to fallback = "
                "'soft_pedestrians' (whose QP is infeasible only when the one without "
                "pedestrians is too): use last_resort = 'last_plan', or another fallback",
                field="last_resort",
                value=self.last_resort,
            )
        if self.fallback == "reduced_distance" and self.fallback_distance >= self.safety_distance:
            raise ConfigError(
                f"MPCSettings.fallback_distance = {self.fallback_distance!r} m must be below "
                f"safety_distance = {self.safety_distance!r} m for the reduced_distance "
                "fallback (it is the distance kept when D cannot be): lower it, or choose "
                "another fallback",
                field="fallback_distance",
                value=self.fallback_distance,
            )
        if self.method not in METHODS:
            raise ConfigError(
                f"MPCSettings.method = {self.method!r} is unknown; valid methods: "
                f"{', '.join(METHODS)}",
                field="method",
                value=self.method,
            )
        check_interval(self.dtheta, self.robot.foot_length, self.robot.foot_width)
        self._check_cop_tightening()
        region = self.robot.step_region
        if region is not None and self.dtheta > max(abs(a) for a in region.yaw_range) + 1e-9:
            raise ConfigError(
                f"MPCSettings.dtheta = {math.degrees(self.dtheta):.4g} deg exceeds the yaw range "
                f"the robot's step region was measured for (±"
                f"{math.degrees(max(abs(a) for a in region.yaw_range)):.4g} deg): consecutive "
                "feet may turn by Δθ; choose a smaller dtheta or derive the region further",
                field="dtheta",
                value=self.dtheta,
            )
        check_solver(self.solver)

    def _check_cop_tightening(self) -> None:
        r = self.robot
        require_number(type(self).__name__, "cop_tightening", self.cop_tightening, low=0.0)
        # The narrowest CoP rectangle a row bounds: a free step's, reduced by cos(Δθ/2) when
        # safe (the support keeps the full foot, never narrower).
        foot = self.reduced_foot if self.method == "safe" else (r.foot_length, r.foot_width)
        half = 0.5 * min(foot)
        if self.cop_tightening >= half:
            raise ConfigError(
                f"MPCSettings.cop_tightening = {self.cop_tightening!r} m leaves no CoP region: "
                f"it must be below half the narrowest foot the CoP is bounded in ({half:.4g} m "
                f"here); lower it",
                field="cop_tightening",
                value=self.cop_tightening,
            )

    @property
    def cop_insets(self) -> np.ndarray:
        """How far inside its foot the CoP of each sample 1..N is bounded, ``(N,)`` [m]."""
        ramp = np.arange(self.horizon) / self.cop_tightening_samples
        return self.cop_tightening * np.minimum(1.0, ramp)

    @property
    def n_variables(self) -> int:
        """Size of the decision vector: jerks x, y over N and (x, y, θ) of J steps."""
        return 2 * self.horizon + 3 * self.free_steps

    @property
    def step_duration(self) -> float:
        """Duration of one step [s]."""
        return self.samples_per_step * self.sampling_time

    @property
    def adapted_distance(self) -> float:
        """Minimal distance ``d`` between consecutive feet centres, eq. (5) [m]."""
        r = self.robot
        return adapted_distance(self.dtheta, r.foot_length, r.foot_width, separation=r.separation)

    @property
    def reduced_foot(self) -> tuple[float, float]:
        """Reduced foot ``(l̂, ŵ)`` safe for any yaw in the interval, eqs. (7), (9) [m]."""
        return reduced_sizes(self.dtheta, self.robot.foot_length, self.robot.foot_width)

    @property
    def reduced_stride_width(self) -> float:
        """Reduced CoM box width ``Ŵ``, eq. (12) [m]."""
        return reduced_sizes(self.dtheta, self.robot.stride_length, self.robot.stride_width)[1]
