"""Settings of the whole-body walk: rates, swing, feedback gains and check tolerances.

Defaults are what walks Talos on this machine (see ``docs/wholebody.md``); a
scenario's ``[walk]`` table overrides them (:func:`steprot.wholebody.profile.walk_settings`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from steprot.errors import ConfigError

PHYSICS_RATE = 500.0
"""MuJoCo rate [Hz] (timestep 0.002 s of the Talos MJCF)."""
ACCELERATION_ESTIMATES = ("lipm", "plan")


def _check(
    name: str, value: float, *, low: float, high: float = math.inf, strict: bool = False
) -> None:
    ok = math.isfinite(value) and (value > low if strict else value >= low) and value <= high
    if not ok:
        bound = ">" if strict else ">="
        raise ConfigError(
            f"WalkSettings.{name} = {value!r} is invalid: it must be {bound} {low}"
            + (f" and <= {high}" if math.isfinite(high) else ""),
            field=name,
            value=value,
        )


@dataclass(frozen=True)
class WalkSettings:
    """How the whole-body layer tracks the MPC.

    Attributes:
        ik_rate: IK (and servo target) rate [Hz]; must divide the 500 Hz physics rate.
        lift_height: Swing sole height at mid-swing [m].
        double_support: Time both feet stay down around each step boundary [s], split
            evenly before and after it; the swing lasts the step duration minus this.
        swing_clearance: Planar gap the swing sole keeps from the stance sole [m]
            (:func:`steprot.wholebody.swing.outward_bow`).
        dcm_gain: DCM feedback gain ``k`` while walking (dimensionless): at every IK step the
            IK's CoM target is moved by ``−k (ξ_meas − ξ_ref)``, ξ the capture point
            ``c + ċ/ω`` (measured, and of the executed plan), proportionally (the last
            correction is taken out of the target at every MPC step, not integrated). 0
            disables it.
        dcm_filter: Time constant of the low-pass on that DCM error, walking and stopping
            [s]; 0 disables it.
        compliance_feedforward: Share ``α`` of the (low-passed) actuator torque added to the
            servo targets as ``α τ / kp``: the position servos sag by ``τ / kp`` under
            load, and this raises their low-frequency stiffness to ``kp / (1 − α)``. 0
            disables it.
        compliance_filter: Time constant of the torque low-pass for it [s].
        velocity_filter: Time constant of the low-pass filter on the measured CoM velocity
            fed to the MPC [s]; 0 disables it.
        start_offset: Before walking, the CoM is settled this far from the right sole
            centre towards the left foot [m] (inside the CoM box of eq. 10).
        state_feedback: Share ``K`` of the measured CoM state error fed to the MPC: its
            initial state is ``x_nominal + K (x_measured − x_nominal)``, ``x_nominal`` the
            executed plan's state for now (1: re-initialised from the measurement).
        acceleration: CoM acceleration given to the MPC: ``"lipm"``, ``(g/h)(c − p)`` with
            the measured CoM and the executed plan's CoP, or ``"plan"``, the plan's own.
        capture_time: When a fallback plan runs out of steps, the CoM first converges on
            both feet with the CoP at the (clipped) capture point for this long [s]
            (:mod:`steprot.wholebody.stand`)...
        stop_convergence: Rate ``k`` [1/s] at which the capture stage brings the capture
            point back to the held CoP when it starts outside the polygon (the reference's
            CoP ``ξ + (k/ω)(ξ − p)``, :class:`steprot.wholebody.stand.StopTrajectory`); 0
            holds the CoP at the clipped point, and the reference then diverges from it.
        stop_from_measured: Start a stop from the measured CoM state (position, velocity),
            so that the CoP is held at the robot's real capture point, instead of the
            executed plan's state.
        stand_time: ... then glides to rest over the last landed foot in this time [s].
        stop_margin: Inset of the soles in the support polygon of a stop [m].
        stop_dcm_gain: The same gain while stopping on both feet, with ``ξ_ref`` the stop
            trajectory's (dimensionless); 0 disables it. Gain changes (walk to stop, the
            fade below) are slewed with ``dcm_filter``, so the CoM target never jumps
            (:class:`steprot.wholebody.feedback.DcmFeedback`).
        stop_dcm_hold: The stop's DCM gain is held for ``capture_time`` plus this share of
            ``stand_time`` (dimensionless, 0 to 1)...
        stop_dcm_fade: ... then decreases linearly to 0 in this time [s].
        fall_height: The robot has fallen when the CoM is lower than this [m].
        step_position_tolerance: Largest landed-step position error that passes [m].
        step_yaw_tolerance: Largest landed-step yaw error that passes [rad].
        crossing_gap: Sole footprints closer than this in the plane count as crossing [m]
            (0: overlapping footprints only).
        saturation_margin: An actuator force within this share of its force range counts as
            saturated (dimensionless).
    """

    ik_rate: float = 250.0
    lift_height: float = 0.05
    double_support: float = 0.1
    swing_clearance: float = 0.02
    dcm_gain: float = 0.2
    dcm_filter: float = 0.03
    compliance_feedforward: float = 0.0
    compliance_filter: float = 0.05
    velocity_filter: float = 0.0
    state_feedback: float = 0.1
    acceleration: str = "lipm"
    start_offset: float = 0.02
    capture_time: float = 1.0
    stand_time: float = 1.5
    stop_convergence: float = 2.0
    stop_from_measured: bool = False
    stop_margin: float = 0.02
    stop_dcm_gain: float = 0.5
    stop_dcm_hold: float = 1.0
    stop_dcm_fade: float = 1.0
    fall_height: float = 0.5
    step_position_tolerance: float = 0.02
    step_yaw_tolerance: float = math.radians(2.0)
    crossing_gap: float = 0.0
    saturation_margin: float = 0.01

    def __post_init__(self) -> None:
        _check("ik_rate", self.ik_rate, low=0.0, high=PHYSICS_RATE, strict=True)
        ratio = PHYSICS_RATE / self.ik_rate
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(
                f"WalkSettings.ik_rate = {self.ik_rate!r} Hz does not divide the physics rate "
                f"{PHYSICS_RATE:g} Hz; use e.g. 100, 125, 250 or 500",
                field="ik_rate",
                value=self.ik_rate,
            )
        if self.acceleration not in ACCELERATION_ESTIMATES:
            raise ConfigError(
                f"WalkSettings.acceleration = {self.acceleration!r} is unknown; valid: "
                f"{', '.join(ACCELERATION_ESTIMATES)}",
                field="acceleration",
                value=self.acceleration,
            )
        _check("lift_height", self.lift_height, low=0.0, high=0.3)
        _check("double_support", self.double_support, low=0.0, high=0.6)
        for name in (
            "swing_clearance",
            "velocity_filter",
            "crossing_gap",
            "start_offset",
        ):
            _check(name, getattr(self, name), low=0.0)
        _check("state_feedback", self.state_feedback, low=0.0, high=1.0)
        _check("compliance_feedforward", self.compliance_feedforward, low=0.0, high=0.9)
        _check("compliance_filter", self.compliance_filter, low=0.0)
        _check("stand_time", self.stand_time, low=0.0, strict=True)
        _check("capture_time", self.capture_time, low=0.0)
        _check("stop_convergence", self.stop_convergence, low=0.0, high=20.0)
        _check("stop_margin", self.stop_margin, low=0.0, high=0.06)
        # Gains above ≈ 0.7 were unstable (docs/wholebody.md); 5 rejects typos, not tuning.
        _check("dcm_gain", self.dcm_gain, low=0.0, high=5.0)
        _check("stop_dcm_gain", self.stop_dcm_gain, low=0.0, high=5.0)
        _check("dcm_filter", self.dcm_filter, low=0.0)
        _check("stop_dcm_hold", self.stop_dcm_hold, low=0.0, high=1.0)
        _check("stop_dcm_fade", self.stop_dcm_fade, low=0.0, strict=True)
        _check("fall_height", self.fall_height, low=0.0, strict=True)
        _check("step_position_tolerance", self.step_position_tolerance, low=0.0, strict=True)
        _check("step_yaw_tolerance", self.step_yaw_tolerance, low=0.0, strict=True)
        _check("saturation_margin", self.saturation_margin, low=0.0, high=1.0)

    @property
    def physics_per_ik(self) -> int:
        """MuJoCo steps per IK step."""
        return int(round(PHYSICS_RATE / self.ik_rate))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the settings, for loaders that reject unknown keys."""
        return tuple(f.name for f in fields(cls))
