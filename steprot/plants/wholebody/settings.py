"""Settings of the whole-body walk, by concern: tracking, stopping, and the pass/fail checks.

Defaults are what walks Talos on this machine (``docs/wholebody.md`` gives each one's
measurement). A scenario's ``[walk]`` table overrides them through its sub-tables
``[walk.tracking]``, ``[walk.stop]`` and ``[walk.checks]`` (:func:`walk_settings`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

from steprot.config import check, load, setting
from steprot.errors import ConfigError

PHYSICS_RATE = 500.0
"""MuJoCo rate [Hz] (timestep 0.002 s of the Talos MJCF)."""
UpperBody = Literal["locked", "free"]
"""Values of :attr:`TrackingSettings.upper_body`."""
UPPER_BODY_MODES: tuple[UpperBody, ...] = get_args(UpperBody)
StandRest = Literal["centre", "support"]
"""Values of :attr:`StopSettings.stand_rest`."""


def ik_steps_per_period(sampling_time: float, ik_rate: float) -> int:
    """IK steps in one MPC period of ``sampling_time`` [s] at ``ik_rate`` [Hz].

    Raises:
        ConfigError: Not a whole number. A rounded count would make every period shorter or
            longer than the MPC's sampling time (12 steps of 8 ms at 125 Hz: 0.096 s), and
            the plant drift behind the plan it tracks.
    """
    steps = sampling_time * ik_rate
    if abs(steps - round(steps)) > 1e-6:
        raise ConfigError(
            f"[walk.tracking] ik_rate = {ik_rate:g} Hz does not give a whole number of IK "
            f"steps in the MPC's sampling time {sampling_time:g} s; with 0.1 s use e.g. 100 "
            "or 250 Hz",
            field="ik_rate",
            value=ik_rate,
        )
    return int(round(steps))


@dataclass(frozen=True)
class TrackingSettings:
    """How the whole body tracks the MPC while it walks.

    Attributes:
        ik_rate: IK (and servo target) rate [Hz]; must divide the 500 Hz physics rate and
            give a whole number of IK steps per MPC period (0.1 s: 100, 250 or 500 Hz).
        lift_height: Swing sole height at mid-swing [m].
        double_support: Time both feet stay down around each step boundary [s], split
            evenly before and after it; the swing lasts the step duration minus this.
        swing_clearance: Planar gap the swing sole keeps from the stance sole [m]
            (:func:`steprot.plants.wholebody.swing.outward_bow`).
        state_feedback: Share ``K`` of the measured CoM state error fed to the MPC: its
            initial state is ``x_nominal + K (x_measured − x_nominal)``, ``x_nominal`` the
            executed plan's state for now (1: re-initialised from the measurement).
        state_feedback_limit: Largest capture-point error ``‖Δξ‖`` [m] (``ξ = c + ċ/ω``,
            measured against the executed plan) of which ``1 − K`` is withheld from the
            MPC: beyond it the excess reaches the MPC in full, so that a stumble is stepped
            out of (:func:`steprot.plants.wholebody.feedback.partial_state`). ``inf``: ``K`` alone.
        dcm_gain: DCM feedback gain ``k`` (dimensionless): at every IK step the IK's CoM
            target is moved by ``−k (ξ_meas − ξ_ref)``, ξ the capture point ``c + ċ/ω``
            (measured, and of the executed plan), proportionally (the last correction is
            taken out of the target at every MPC step, not integrated). 0 disables it.
        dcm_filter: Time constant of the low-pass on that DCM error and on the gain, walking
            and stopping [s]; 0 disables it.
        start_offset: The CoM rests this far from the support sole centre towards the other
            foot [m], before walking and at the end of a stop (inside the CoM box of (10)).
        touchdown_hold: The swing's planar motion and yaw end this long before touch-down
            [s]; the sole then only descends
            (:class:`steprot.plants.wholebody.swing.SwingTrajectory`).
        swing_compensation: ``κ`` [s²]: the contact CoP shift per swing-foot acceleration
            that a CoM offset cancels (:mod:`steprot.plants.wholebody.compensation`); 0 disables it.
        upper_body: ``"locked"``: the IK moves only the legs, the torso, head and arms hold
            the stand pose (:func:`steprot.plants.wholebody.ik.upper_body_joints`), the waist
            turned only by the robot's counter-rotation
            (:mod:`steprot.plants.wholebody.counter_yaw`); ``"free"``: the IK may move them
            too, held only by its posture regularisation.
    """

    ik_rate: float = setting(100.0, unit="Hz", low=0.0, high=PHYSICS_RATE, strict=True)
    lift_height: float = setting(0.05, unit="m", low=0.0, high=0.3)
    double_support: float = setting(0.1, unit="s", low=0.0, high=0.6)
    swing_clearance: float = setting(0.02, unit="m", low=0.0)
    state_feedback: float = setting(0.1, low=0.0, high=1.0)
    state_feedback_limit: float = setting(0.02, unit="m", low=0.0, strict=True, infinite=True)
    # Gains above ≈ 0.7 were unstable (docs/wholebody.md); 5 rejects typos, not tuning.
    dcm_gain: float = setting(0.4, low=0.0, high=5.0)
    dcm_filter: float = setting(0.03, unit="s", low=0.0)
    start_offset: float = setting(0.02, unit="m", low=0.0)
    touchdown_hold: float = setting(0.1, unit="s", low=0.0, high=0.3)
    # 0.0076 s² measured (7.6 mm of CoP per m/s² of swing-foot acceleration).
    swing_compensation: float = setting(0.006, unit="s^2", low=0.0, high=0.05)
    upper_body: UpperBody = "locked"

    def __post_init__(self) -> None:
        check(self)
        ratio = PHYSICS_RATE / self.ik_rate
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(
                f"TrackingSettings.ik_rate = {self.ik_rate!r} Hz does not divide the physics "
                f"rate {PHYSICS_RATE:g} Hz; use e.g. 100, 250 or 500",
                field="ik_rate",
                value=self.ik_rate,
            )

    @property
    def physics_per_ik(self) -> int:
        """MuJoCo steps per IK step."""
        return int(round(PHYSICS_RATE / self.ik_rate))


@dataclass(frozen=True)
class StopSettings:
    """How Talos stops on both feet when the executed plan has no step left.

    Attributes:
        capture_time: The CoM first converges on both feet with the CoP at the (clipped)
            capture point for this long [s] (:mod:`steprot.plants.wholebody.stand`) ...
        stand_time: ... then glides to rest over the last landed foot in this time [s].
        convergence: Rate ``k`` [1/s] at which the capture stage brings the capture point
            back to the held CoP when it starts outside the polygon (the reference's CoP
            ``ξ + (k/ω)(ξ − p)``, :class:`steprot.plants.wholebody.stand.StopTrajectory`); 0 holds
            the CoP at the clipped point, and the reference then diverges from it.
        margin: Inset of the soles in the support polygon of a stop [m].
        dcm_gain: The walking DCM gain's counterpart while stopping, with ``ξ_ref`` the stop
            trajectory's (dimensionless); 0 disables it. Gain changes are slewed with
            :attr:`TrackingSettings.dcm_filter`, so the CoM target never jumps.
        dcm_hold: The stop's DCM gain is held for ``capture_time`` plus this share of
            ``stand_time`` (dimensionless, 0 to 1) ...
        dcm_fade: ... then decreases linearly to 0 in this time [s].
        step_out: A robot asked to stand (a ``stand`` segment, or stopped) whose capture
            point (the state the MPC starts from) is more than this outside the polygon of
            both soles (shrunk by ``margin``) [m] takes the step of the MPC's fresh plan,
            then stands again: pushed off its feet, it steps instead of holding both feet
            down. ``None``: a stand never steps.
        stand_rest: Where a robot asked to stand (a ``stand`` segment) comes to rest:
            ``"centre"``, midway between its soles, as far from either sole's outer edge
            (a push to either side meets the same margin), and when the walk goes on it
            first glides in ``stand_time`` to ``start_offset`` inside its last support sole,
            holding the gait clock; ``"support"``, there at once, as a stop of an empty
            plan does (it resumes at once, but a push towards that sole's outer side meets
            a margin of ``start_offset`` plus half the sole).
    """

    capture_time: float = setting(1.0, unit="s", low=0.0)
    stand_time: float = setting(1.5, unit="s", low=0.0, strict=True)
    convergence: float = setting(2.0, unit="1/s", low=0.0, high=20.0)
    margin: float = setting(0.02, unit="m", low=0.0, high=0.06)
    dcm_gain: float = setting(0.5, low=0.0, high=5.0)
    dcm_hold: float = setting(1.0, low=0.0, high=1.0)
    dcm_fade: float = setting(1.0, unit="s", low=0.0, strict=True)
    step_out: float | None = setting(0.03, unit="m", low=0.0)
    stand_rest: StandRest = "centre"

    def __post_init__(self) -> None:
        check(self)

    @property
    def full_gain_time(self) -> float:
        """Time into a stop until which its DCM gain is held [s]."""
        return self.capture_time + self.dcm_hold * self.stand_time


@dataclass(frozen=True)
class CheckThresholds:
    """What a walk's checks count as a failure.

    Attributes:
        fall_height: The robot has fallen when the CoM is lower than this [m].
        step_position_tolerance: Largest landed-step position error that passes [m].
        step_yaw_tolerance: Largest landed-step yaw error that passes [rad].
        crossing_gap: Sole footprints closer than this in the plane count as crossing [m]
            (0: overlapping footprints only).
        saturation_margin: An actuator force within this share of its force range counts as
            saturated (dimensionless).
    """

    fall_height: float = setting(0.5, unit="m", low=0.0, strict=True)
    step_position_tolerance: float = setting(0.02, unit="m", low=0.0, strict=True)
    step_yaw_tolerance: float = setting(
        math.radians(2.0), unit="rad", low=0.0, strict=True, degrees=True
    )
    crossing_gap: float = setting(0.0, unit="m", low=0.0)
    saturation_margin: float = setting(0.01, low=0.0, high=1.0)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class WalkSettings:
    """Everything the whole-body walk adds to the MPC.

    Attributes:
        tracking: Rates, swing, state and DCM feedback.
        stop: Stopping on both feet.
        checks: Pass/fail thresholds.
    """

    tracking: TrackingSettings = field(default_factory=TrackingSettings)
    stop: StopSettings = field(default_factory=StopSettings)
    checks: CheckThresholds = field(default_factory=CheckThresholds)


def walk_settings(
    table: Mapping[str, Any] | None = None, *, tracking: TrackingSettings | None = None
) -> WalkSettings:
    """Whole-body settings from a scenario's ``[walk]`` table.

    The table holds the sub-tables ``tracking``, ``stop`` and ``checks``, each with the
    fields of :class:`TrackingSettings`, :class:`StopSettings` and :class:`CheckThresholds`
    (``step_yaw_tolerance_deg`` in degrees). A ``mpc`` sub-table (MPC settings of the walk
    only) is allowed and left to :func:`steprot.plants.wholebody.profile.walk_mpc`.

    Args:
        table: Raw ``[walk]`` table (``Scenario.walk``); ``None`` or empty for defaults.
        tracking: The robot's tracking settings (its ``wholebody.toml`` ``[tracking]``,
            :func:`steprot.plants.wholebody.profile.tracking_settings`), which the table's
            ``[walk.tracking]`` keys replace; ``None``: the class's defaults.

    Returns:
        The validated settings.

    Raises:
        ConfigError: Unknown sub-table or key (the valid ones are listed) or a bad value,
            naming ``walk.<table>.<key>``.
    """
    data = dict(table or {})
    tables = [f.name for f in dataclasses.fields(WalkSettings)]
    unknown = sorted(set(data) - set(tables) - {"mpc"})
    if unknown:
        raise ConfigError(
            f"unknown table walk.{unknown[0]} in [walk]; valid: "
            + ", ".join(f"[walk.{name}]" for name in (*tables, "mpc")),
            field=f"walk.{unknown[0]}",
        )
    data.pop("mpc", None)
    base = None if tracking is None else WalkSettings(tracking=tracking)
    return load(WalkSettings, data, key="walk", base=base)
