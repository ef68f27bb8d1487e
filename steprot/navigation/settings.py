"""Settings of the sampling navigator, validated, with defaults measured on the reduced loop.

Every default is explained in :mod:`steprot.navigation` (the module docstring); the motion
model's numbers were fitted to the MPC's own closed loop without a crowd (Table I and the
Talos profiles alike, 5 s predictions, mean error 7–10 cm).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from steprot.errors import ConfigError, is_finite_number, require_number
from steprot.geometry.constraints import Side
from steprot.mpc.settings import MPCSettings
from steprot.navigation.motion import MotionModel

_POSITIVE = (
    "sensing_radius",
    "horizon",
    "time_step",
    "safety_distance",
    "clearance_margin",
    "forward_speed",
    "lateral_speed",
    "longitudinal_gain",
    "velocity_lag",
    "cycle_lag",
    "cycle",
)
_NON_NEGATIVE = (
    "turn_rate",  # 0: a robot whose feet cannot turn (Δθ = 0)
    "release_margin",
    "backward_speed",
    "lateral_gain",
    "collision_weight",
    "intrusion_weight",
    "progress_weight",
    "switch_weight",
    "switch_threshold",
)


@dataclass(frozen=True)
class SamplingSettings:
    """Settings of :class:`~steprot.navigation.sampling.SamplingNavigator`.

    Attributes:
        sensing_radius: Pedestrians within this distance of the CoM are seen [m]; the MPC's
            field of view ``R`` is 4 m.
        horizon: Prediction horizon [s] (the MPC's is 1.8 s).
        time_step: Time step of the prediction [s].
        safety_distance: Distance ``D`` the MPC keeps from pedestrians [m].
        clearance_margin: Clearance beyond ``D`` the navigator seeks [m]: a predicted
            distance below ``D + clearance_margin`` costs (intrusion) and makes the desired
            velocity not clear.
        release_margin: Extra clearance [m] the desired velocity must keep, once the navigator
            has deviated from it, before it is given back (hysteresis of engagement).
        headings: Number of candidate directions, evenly spaced around the desired one.
        speed_shares: Candidate speeds as shares of the desired speed (0 stands still).
        turn_rate: Largest yaw rate of the feet in the model [rad/s]; 0 for feet that
            cannot turn (an MPC with Δθ = 0).
        forward_speed: Largest speed along the feet [m/s].
        backward_speed: Largest speed against the feet [m/s].
        lateral_speed: Largest speed across the feet [m/s].
        longitudinal_gain: Share of the reference along the feet the MPC reaches.
        lateral_gain: Share of the reference across the feet the MPC reaches.
        heading_reference: Share ``β`` of the reference in the MPC's heading velocity.
        velocity_lag: Time constant of the CoM velocity in the model [s].
        cycle_lag: Time constant of the gait cycle's mean velocity in the model [s].
        cycle: Window of the measured mean CoM velocity, one gait cycle [s].
        collision_weight: Cost of a predicted intrusion within ``D``, times the share of the
            horizon left when it happens.
        intrusion_weight: Cost of the squared intrusion into ``D + clearance_margin``
            (relative to the margin), averaged over the horizon.
        progress_weight: Cost of falling short of the desired displacement, per unit of
            the shortfall relative to the desired displacement over the horizon.
        switch_weight: Cost of a candidate per radian between its direction and the
            previous reference's (hysteresis).
        switch_threshold: A new best candidate replaces the previous choice only if it
            costs this much less (commitment).
    """

    sensing_radius: float = 6.0
    horizon: float = 5.0
    time_step: float = 0.2
    safety_distance: float = 1.0
    clearance_margin: float = 0.15
    release_margin: float = 0.2
    headings: int = 24
    speed_shares: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5)
    turn_rate: float = 0.25
    forward_speed: float = 0.40
    backward_speed: float = 0.38
    lateral_speed: float = 0.1
    longitudinal_gain: float = 0.77
    lateral_gain: float = 0.1
    heading_reference: float = 0.5
    velocity_lag: float = 0.45
    cycle_lag: float = 1.2
    cycle: float = 1.6
    collision_weight: float = 4.0
    intrusion_weight: float = 2.0
    progress_weight: float = 1.0
    switch_weight: float = 0.1
    switch_threshold: float = 0.05

    def __post_init__(self) -> None:
        for name in _POSITIVE + _NON_NEGATIVE:
            strict = name in _POSITIVE
            require_number("SamplingSettings", name, getattr(self, name), low=0.0, strict=strict)
        if not (isinstance(self.headings, int) and not isinstance(self.headings, bool)) or not (
            4 <= self.headings <= 360
        ):
            raise ConfigError(
                f"SamplingSettings.headings = {self.headings!r} is invalid: it must be an "
                f"integer in 4..360",
                field="headings",
                value=self.headings,
            )
        shares = self.speed_shares
        if not shares or any(not is_finite_number(s) or not (0.0 <= s <= 2.0) for s in shares):
            raise ConfigError(
                f"SamplingSettings.speed_shares = {shares!r} is invalid: it must be a "
                f"non-empty tuple of shares in [0, 2]",
                field="speed_shares",
                value=shares,
            )
        if not (is_finite_number(self.heading_reference) and 0.0 <= self.heading_reference <= 1.0):
            raise ConfigError(
                f"SamplingSettings.heading_reference = {self.heading_reference!r} is out of "
                f"range: it is a share in [0, 1]",
                field="heading_reference",
                value=self.heading_reference,
            )
        if self.time_step > self.horizon:
            raise ConfigError(
                f"SamplingSettings.time_step = {self.time_step} exceeds horizon = "
                f"{self.horizon}: the prediction would have no sample; use time_step <= horizon",
                field="time_step",
                value=self.time_step,
            )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the settings, e.g. to check a scenario table's keys."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def for_mpc(cls, mpc: MPCSettings, **overrides: Any) -> SamplingSettings:
        """Settings matched to an MPC: its ``D``, its ``β`` and its step box.

        The speeds are capped by the step box or the step region: a foot lands at most that
        far behind or ahead of the previous one per step, and a sideways walk gains at most
        the lateral reach minus the feet separation every other step. The turn
        rate is the measured default unless ``Δθ/2`` per step is less.

        Args:
            mpc: The MPC the navigator feeds.
            **overrides: Fields to set on top.

        Returns:
            The settings.
        """
        r = mpc.robot
        step = mpc.step_duration
        values: dict[str, Any] = {
            "safety_distance": mpc.safety_distance,
            "heading_reference": mpc.weights.heading_reference,
            "turn_rate": min(cls.turn_rate, 0.5 * mpc.dtheta / step),
            "cycle": 2.0 * step,  # the gait cycle the MPC's alignment term averages over
        }
        values["backward_speed"] = cls.backward_speed
        values["forward_speed"] = cls.forward_speed
        if r.step_backward is not None:
            values["backward_speed"] = min(cls.backward_speed, r.step_backward / step)
        if r.step_forward is not None:
            values["forward_speed"] = min(cls.forward_speed, r.step_forward / step)
        width = r.step_width
        if r.step_region is not None:  # its reach, as far as the box's would be
            reach = r.step_region.for_stance(Side.RIGHT).vertices
            back, fwd, side = -reach[:, 0].min(), reach[:, 0].max(), reach[:, 1].max()
            values["backward_speed"] = min(values["backward_speed"], back / step)
            values["forward_speed"] = min(values["forward_speed"], fwd / step)
            width = side if width is None else min(width, side)
        if width is not None:  # sideways, every other step widens the stance
            lateral = (width - r.separation) / (2.0 * step)
            values["lateral_speed"] = max(1e-3, min(cls.lateral_speed, lateral))
        values.update(overrides)
        return cls(**values)

    @property
    def motion(self) -> MotionModel:
        """The robot model these settings describe."""
        return MotionModel(
            turn_rate=self.turn_rate,
            forward_speed=self.forward_speed,
            backward_speed=self.backward_speed,
            lateral_speed=self.lateral_speed,
            longitudinal_gain=self.longitudinal_gain,
            lateral_gain=self.lateral_gain,
            heading_reference=self.heading_reference,
            velocity_lag=self.velocity_lag,
            cycle_lag=self.cycle_lag,
        )
