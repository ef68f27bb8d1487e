"""Typed settings of the walking MPC: robot geometry, horizon, method and weights.

Defaults are the paper's Table I (robot) and Table II (Δθ = 30°, I = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from steprot.config import check, setting
from steprot.errors import ConfigError
from steprot.geometry.constraints import adapted_distance, check_interval, reduced_sizes
from steprot.geometry.region import StepRegion, step_region_from_table
from steprot.mpc.registry import check_solver

Method = Literal["safe", "sqp"]
"""Values of :attr:`MPCSettings.method`."""
Fallback = Literal["last_plan", "soft_pedestrians", "reduced_distance"]
"""Values of :attr:`MPCSettings.fallback`."""
LastResort = Literal["last_plan", "no_pedestrians"]
"""Values of :attr:`MPCSettings.last_resort`."""
METHODS: tuple[Method, ...] = get_args(Method)
FALLBACKS: tuple[Fallback, ...] = get_args(Fallback)
LAST_RESORTS: tuple[LastResort, ...] = get_args(LastResort)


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
        body_radius: Radius of the disc about the CoM that holds the robot's body seen from
            above [m]: what pedestrians see of it and what a body contact is measured
            against (not used by the MPC, which keeps ``D`` from the CoM). 0.3 m for the
            paper's robot (CrowdNav's robot radius).
        navigation: The robot's own settings of the sampling navigator, ``(name, value)``
            pairs sorted by name, on top of those matched to its MPC
            (:meth:`steprot.navigation.SamplingSettings.for_mpc`); a scenario's
            ``[navigation]`` keys replace them. Not used by the MPC. A profile's
            ``[robot.navigation]`` table (docs/robots.md).
    """

    name: str = "paper"
    com_height: float = setting(0.80, unit="m", low=0.0, strict=True)
    gravity: float = setting(9.81, unit="m/s^2", low=0.0, strict=True)
    foot_length: float = setting(0.25, unit="m", low=0.0, strict=True)
    foot_width: float = setting(0.125, unit="m", low=0.0, strict=True)
    stride_length: float = setting(0.30, unit="m", low=0.0, strict=True)
    stride_width: float = setting(0.30, unit="m", low=0.0, strict=True)
    foot_separation: float | None = setting(None, unit="m", low=0.0, strict=True)
    step_forward: float | None = setting(None, unit="m", low=0.0, strict=True)
    step_backward: float | None = setting(None, unit="m", low=0.0, strict=True)
    step_width: float | None = setting(None, unit="m", low=0.0, strict=True)
    capture_margin: float = setting(0.0, unit="m", low=0.0)
    step_region: StepRegion | None = setting(None, parse=step_region_from_table)
    body_radius: float = setting(0.3, unit="m", low=0.0, strict=True)
    navigation: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        check(self)
        if self.foot_width >= self.foot_length:
            raise ConfigError(
                f"RobotParams.foot_width = {self.foot_width} must be smaller than foot_length "
                f"= {self.foot_length} (eq. 3 needs w < l)",
                field="foot_width",
                value=self.foot_width,
            )
        if self.foot_separation is not None:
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

        if not self.capture_margin < 0.5 * self.foot_width:
            raise ConfigError(
                f"RobotParams.capture_margin = {self.capture_margin!r} is out of range: it must "
                f"be in [0, foot_width / 2) = [0, {0.5 * self.foot_width:g}) m",
                field="capture_margin",
                value=self.capture_margin,
            )
        if self.step_width is not None and self.step_width < self.separation:
            raise ConfigError(
                f"RobotParams.step_width = {self.step_width} is below the minimal separation "
                f"{self.separation}: no lateral distance satisfies both; raise step_width",
                field="step_width",
                value=self.step_width,
            )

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

    velocity: float = setting(1.0, unit="1/(m/s)^2", low=0.0)
    cop: float = setting(10.0, unit="1/m^2", low=0.0)
    jerk: float = setting(1e-3, unit="1/(m/s^3)^2", low=0.0, strict=True)
    alignment: float = setting(10.0, unit="1/(m/s)^2", low=0.0)
    terminal: float = setting(1.0, unit="1/m^2", low=0.0)
    yaw_regularisation: float = setting(1e-3, unit="1/rad^2", low=0.0, strict=True)
    heading_reference: float = setting(0.5, low=0.0, high=1.0)

    def __post_init__(self) -> None:
        check(self)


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
        reference_gain: The velocity term of (17) tracks the reference times this
            (dimensionless); 1 (the paper) tracks the reference itself. The objective's
            other terms pull the walk below its reference by a nearly constant share (the
            Talos walk: 75 % of 0.3-0.4 m/s), which a gain above 1 compensates without the
            more aggressive plans a larger velocity weight makes.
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
        footstep_weight: Weight ``w_s`` of a footstep reference, used only when the step is
            given a heading (a script's walk, the feet held facing it) [1/m^2]: each free
            step ``j`` is drawn to ``s_0 + j T ċ_ref + (σ_j - σ_0) a n_j`` (``s_0`` the
            support foot, ``T`` the step duration, ``σ`` the feet's sides, ``n_j`` the
            normal of step ``j``'s yaw, ``a`` = ``footstep_offset``): strides of the
            reference, the leading foot wide and the trailing one narrow when walking
            sideways, the gait the CoP term alone, which draws the feet under the CoM,
            avoids. 0 (the paper): none.
        footstep_offset: Half the nominal distance ``a`` between the feet of the footstep
            reference [m].
        footstep_forward: Largest forward speed the footstep reference's strides are made
            of [m/s]: a faster reference (in the heading's frame) is scaled along its
            direction to the box of ``footstep_forward``, ``footstep_backward`` and
            ``footstep_lateral``, so that the term never asks for strides the CoM box (10)
            and the step region cannot follow; the velocity term still tracks the whole
            reference. ``None``: no limit.
        footstep_backward: Likewise backward [m/s].
        footstep_lateral: Likewise to either side [m/s].
        pedestrian_margin: Added to the distance the pedestrian half-planes keep (``D``,
            and each distance of the fallback) [m]: room for the error between the planned
            CoM and a real robot's, whose CoM is still counted against ``D`` itself. 0 (the
            paper): the plans keep ``D`` exactly, and a whole body that tracks them within a
            few millimetres crosses it whenever the half-planes bind.
        pedestrian_buffer: Room beyond ``D`` the plans keep when the state allows it [m]:
            the step's QPs are first solved with the pedestrian half-planes at
            ``D + pedestrian_buffer``; when those have no plan, at ``D`` as without it, and
            those QPs are the step's (the infeasibility count and the diagnosis stay those
            of ``D``). Unlike ``pedestrian_margin`` it never makes a step infeasible that
            ``D`` leaves feasible: the room is given up before ``D`` is. 0: none.
        pedestrian_buffer_weight: ``None``: the buffer is all or nothing, as above. A weight
            [1/m]: one QP, its half-planes at ``D`` hard and a copy of them at
            ``D + pedestrian_buffer`` soft, each metre of the buffer given up costing this
            (and its square as much): the plan keeps what room its other costs let it keep,
            rather than an optimum pressed against its other constraints to keep all of it.
        fallback: What a step whose QPs are all infeasible gives the robot: ``"last_plan"``
            (the paper: nothing new; the robot keeps executing its last feasible plan, which
            stops it) or ``"soft_pedestrians"`` (the last QP solved again with its pedestrian
            half-planes soft and every balance constraint hard: a plan that keeps balance
            first and gets as far from the crowd as that allows; :attr:`Plan.relaxed`) or
            ``"reduced_distance"`` (the step's QPs solved again with the safety distance
            lowered to ``fallback_distance``, every other constraint unchanged: a plan from
            the current state that lets pedestrians come closer; :attr:`Plan.relaxed`).
        fallback_distance: The safety distance of the ``"reduced_distance"`` fallback [m],
            below ``safety_distance``: the lowest it tries (:meth:`fallback_distances`).
        fallback_step: The ``"reduced_distance"`` fallback plans at the largest of the
            distances ``safety_distance − k · fallback_step`` (k = 1, 2, …) down to
            ``fallback_distance`` that has a plan (found by bisection): the most
            room from the pedestrians the state allows, rather than ``fallback_distance``
            whenever ``D`` cannot be kept [m]. ``None``: ``fallback_distance`` alone.
        last_resort: What a step gives the robot when the fallback has no plan either:
            ``"last_plan"`` (the paper's: keep executing the last feasible plan) or
            ``"no_pedestrians"`` (the step's QPs solved again without the pedestrian
            half-planes, every balance and footstep constraint kept: a plan from the current
            state that follows the reference and lets pedestrians come as close as they
            walk, instead of an old plan executed open loop that ends standing in their path;
            :attr:`Plan.relaxed` and :attr:`Plan.without_pedestrians`). Not with
            ``"soft_pedestrians"``, whose QP is infeasible only when this one is too.
        soft_balance: When not even the last resort has a plan and the state's capture
            point is more than this [m] from the one the last plan predicted for now (the
            robot was pushed off its plan), solve the step's last QP again with its balance
            rows soft (the CoP (3), the CoM box (10) and the terminal capture point
            (15)/(16); one slack per row, costing ``1e3 s + 1e3 s²/2``; without the
            pedestrian rows when ``last_resort`` gives them up), every other constraint
            kept: the plan closest to balance from the current state, its footsteps placed
            to catch the CoM, instead of the last plan executed open loop
            (:attr:`Plan.relaxed`). ``0``: whenever no plan is found. ``None`` (the
            paper's): always the last plan.
        early_touchdown: When no QP of a step has a solution (the fallback and the last
            resort included), the current step is cut: its QPs are solved again as if its
            touchdown came 1, 2, … samples sooner, while at least this many samples are
            left, every balance and footstep constraint kept (the first free step then free
            of ``step_lock`` and ``step_retarget``; without the pedestrian rows when
            ``last_resort`` gives them up), and the first with a solution is the plan
            (:attr:`Plan.cut`; the robot then lands the swing foot sooner: the loop takes
            the plan's phase). Only for a robot pushed off its last plan (the capture point
            more than ``soft_balance`` from the plan's, when that is set); tried before
            ``soft_balance``. A CoM pushed off its plan is caught by a quicker step where
            no footstep within reach catches it at the step's own time (step-timing
            adaptation). ``None`` (the paper's): fixed step timing.
        diagnose: Diagnose every infeasible QP (:func:`steprot.mpc.diagnosis.diagnose`, the
            least relaxation only: ≈ 0.7 ms, against ≈ 0.1 ms for a solve); the families it
            relaxes are the iterate report's ``causes``.
        screening: Rows whose slack at the warm start exceeds this [m] are left out of the
            first solve and added back if the solution violates them (the result is the
            full QP's optimum, see :func:`steprot.mpc.solvers.solve`); ``None`` (the default)
            solves every row every time: qpmad gains nothing from screening, quadprog does.
    """

    robot: RobotParams = setting(default_factory=RobotParams)
    sampling_time: float = setting(0.1, unit="s", low=0.0, strict=True)
    horizon: int = setting(18, low=1)
    samples_per_step: int = setting(8, low=1)
    free_steps: int = setting(2, low=1)
    method: Method = "safe"
    # The interval's range depends on the foot (eq. 3): checked by check_interval.
    dtheta: float = setting(math.radians(30.0), unit="rad", degrees=True)
    iterations: int = setting(1, low=1)
    solver: str = "qpmad"  # an open set, the solvers installed: checked by check_solver
    safety_distance: float = setting(1.0, unit="m", low=0.0, strict=True)
    fov_radius: float = setting(4.0, unit="m", low=0.0, strict=True)
    weights: Weights = setting(default_factory=Weights)
    reference_gain: float = setting(1.0, low=0.0, strict=True)
    screening: float | None = setting(None, unit="m", low=0.0, strict=True)
    fallback: Fallback = "last_plan"
    fallback_distance: float = setting(0.8, unit="m", low=0.0, strict=True)
    fallback_step: float | None = setting(None, unit="m", low=0.0, strict=True)
    last_resort: LastResort = "last_plan"
    soft_balance: float | None = setting(None, unit="m", low=0.0)
    early_touchdown: int | None = setting(None, low=1)
    diagnose: bool = True
    step_lock: int = setting(0, low=0)
    step_retarget: float | None = setting(None, unit="m", low=0.0, strict=True)
    step_retarget_yaw: float | None = setting(None, unit="rad", low=0.0, strict=True)
    cop_tightening: float = setting(0.0, unit="m", low=0.0)
    cop_tightening_samples: int = setting(3, low=1)
    footstep_weight: float = setting(0.0, unit="1/m^2", low=0.0)
    footstep_offset: float = setting(0.17, unit="m", low=0.0)
    footstep_forward: float | None = setting(None, unit="m/s", low=0.0)
    footstep_backward: float | None = setting(None, unit="m/s", low=0.0)
    footstep_lateral: float | None = setting(None, unit="m/s", low=0.0)
    pedestrian_margin: float = setting(0.0, unit="m", low=0.0)
    pedestrian_buffer: float = setting(0.0, unit="m", low=0.0)
    pedestrian_buffer_weight: float | None = setting(None, unit="1/m", low=0.0, strict=True)

    def __post_init__(self) -> None:
        check(self)
        if not self.step_lock < self.samples_per_step:
            raise ConfigError(
                f"MPCSettings.step_lock = {self.step_lock!r} is invalid: it must be an integer "
                f"in 0..{self.samples_per_step - 1} (samples before a touchdown)",
                field="step_lock",
                value=self.step_lock,
            )
        if self.early_touchdown is not None and not self.early_touchdown < self.samples_per_step:
            raise ConfigError(
                f"MPCSettings.early_touchdown = {self.early_touchdown!r} is invalid: it must be "
                f"an integer in 1..{self.samples_per_step - 1} (samples left in a cut step)",
                field="early_touchdown",
                value=self.early_touchdown,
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
        try:
            check_interval(self.dtheta, self.robot.foot_length, self.robot.foot_width)
        except ConfigError as e:
            raise ConfigError(f"MPCSettings.{e}", field=e.field, value=e.value) from e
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

    def fallback_distances(self) -> tuple[float, ...]:
        """The distances the ``"reduced_distance"`` fallback tries, largest first [m].

        ``safety_distance − k · fallback_step`` for k = 1, 2, … while above
        ``fallback_distance``, then ``fallback_distance`` itself; ``fallback_distance``
        alone without a ``fallback_step``.
        """
        low, step = self.fallback_distance, self.fallback_step
        if step is None:
            return (low,)
        n = int(math.floor((self.safety_distance - low) / step + 1e-9))
        rungs = [round(self.safety_distance - k * step, 9) for k in range(1, n + 1)]
        return (*(d for d in rungs if d > low + 1e-9), low)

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
