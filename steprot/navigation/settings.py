"""Settings of the sampling navigator, validated, with defaults measured on the reduced loop.

Every default is explained in :mod:`steprot.navigation` (the module docstring); the motion
model's numbers were fitted to the MPC's own closed loop without a crowd (Table I and the
Talos profiles alike, 5 s predictions, mean error 7–10 cm).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from steprot.config import check, setting
from steprot.errors import ConfigError
from steprot.geometry.constraints import Side
from steprot.mpc.settings import MPCSettings
from steprot.navigation.motion import MotionModel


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

    sensing_radius: float = setting(6.0, unit="m", low=0.0, strict=True)
    horizon: float = setting(5.0, unit="s", low=0.0, strict=True)
    time_step: float = setting(0.2, unit="s", low=0.0, strict=True)
    safety_distance: float = setting(1.0, unit="m", low=0.0, strict=True)
    clearance_margin: float = setting(0.15, unit="m", low=0.0, strict=True)
    release_margin: float = setting(0.2, unit="m", low=0.0)
    headings: int = setting(24, low=4, high=360)
    speed_shares: tuple[float, ...] = setting(
        (0.0, 0.5, 1.0, 1.5), low=0.0, high=2.0, non_empty=True
    )
    # 0: a robot whose feet cannot turn (Δθ = 0)
    turn_rate: float = setting(0.25, unit="rad/s", low=0.0)
    forward_speed: float = setting(0.40, unit="m/s", low=0.0, strict=True)
    backward_speed: float = setting(0.38, unit="m/s", low=0.0)
    lateral_speed: float = setting(0.1, unit="m/s", low=0.0, strict=True)
    longitudinal_gain: float = setting(0.77, low=0.0, strict=True)
    lateral_gain: float = setting(0.1, low=0.0)
    heading_reference: float = setting(0.5, low=0.0, high=1.0)
    velocity_lag: float = setting(0.45, unit="s", low=0.0, strict=True)
    cycle_lag: float = setting(1.2, unit="s", low=0.0, strict=True)
    cycle: float = setting(1.6, unit="s", low=0.0, strict=True)
    collision_weight: float = setting(4.0, low=0.0)
    intrusion_weight: float = setting(2.0, low=0.0)
    progress_weight: float = setting(1.0, low=0.0)
    switch_weight: float = setting(0.1, unit="1/rad", low=0.0)
    switch_threshold: float = setting(0.05, low=0.0)

    def __post_init__(self) -> None:
        check(self)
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
        rate is the measured default unless ``Δθ/2`` per step is less. The robot's own
        settings (:attr:`~steprot.mpc.settings.RobotParams.navigation`) replace these.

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
        values.update(r.navigation)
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
