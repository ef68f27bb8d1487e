"""One whole-body walk: a :class:`WalkCase` from a scenario, run by a :class:`WalkRunner`.

The runner runs the :class:`~steprot.plants.wholebody.plant.WholeBodyPlant` with the shared
loop (:func:`steprot.loop.run`); the walk's counters observe it
(:class:`~steprot.plants.wholebody.counters.WalkCounters`).
Worlds are cached per robot, pedestrian count and cylinder size (compiling Talos takes
~0.3 s), and the Placo robots are reused.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from steprot.config import load
from steprot.crowd import Pedestrians, crowd_for, crowd_model
from steprot.errors import ConfigError
from steprot.loop import (
    Case,
    Limited,
    Observer,
    Reference,
    Script,
    SpeedLimits,
    Turning,
    run,
)
from steprot.loop.disturbances import Disturbances, Push, disturbances_from_table, push_stream
from steprot.loop.segments import DEFAULT_TURN_RATE, Segment
from steprot.mpc.settings import MPCSettings
from steprot.navigation import navigator_from_table
from steprot.plants.mujoco.model_error import ModelError, check_payload, model_error_applied
from steprot.plants.mujoco.robot import (
    RobotModel,
    actuated_joint_names,
    load_robot,
)
from steprot.plants.mujoco.world import World, build_world
from steprot.plants.wholebody.counters import WalkCounters
from steprot.plants.wholebody.estimator import Sensing, noise_stream, sensing_from_table
from steprot.plants.wholebody.ik import IKSettings, WholeBodyIK, upper_body_joints
from steprot.plants.wholebody.plant import WholeBodyPlant
from steprot.plants.wholebody.profile import (
    envelope_limits,
    navigated_limits,
    reference_speed,
    script_mpc,
    tracking_settings,
    walk_mpc,
    with_walk_mpc,
)
from steprot.plants.wholebody.result import WalkResult
from steprot.plants.wholebody.settings import WalkSettings, ik_steps_per_period, walk_settings
from steprot.plants.wholebody.stepping import BasePushes, Disturbance
from steprot.resources import DEFAULT_ROBOT, robot_names
from steprot.scenario import Scenario

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class WalkCase:
    """Everything one walk depends on.

    Attributes:
        mpc: MPC settings (their robot: the walking robot's profile, unless asked otherwise,
            :func:`case_from_scenario`).
        walk: Whole-body settings.
        duration: Walking time [s].
        speed: Norm of the reference velocity [m/s].
        turn: Total heading change of the reference [rad] (0: straight).
        turn_rate: Heading rate while turning [rad/s].
        crowd: Pedestrians, or ``None``.
        pedestrian_radius: Cylinder radius [m].
        pedestrian_height: Cylinder height [m].
        navigation: The navigator, as a scenario's ``[navigation]`` table (``name`` and
            settings; :func:`steprot.navigation.navigator_from_table`); empty: none.
        script: Segments of a scripted walk (:mod:`steprot.loop.script`); when given they
            replace ``speed`` and ``turn``, and the walk ends once they have all run (or
            after ``duration``). Without a navigator the walk takes the robot's script gait
            (:attr:`scripted`).
        limited: Keep the reference within the robot's limits: a scripted walk
            (:attr:`scripted`) within the measured envelope of ``envelope.toml``
            (:func:`~steprot.plants.wholebody.profile.envelope_limits`), any other walk
            within the navigated gait's measured speeds of ``envelope_navigated.toml``
            (:func:`~steprot.plants.wholebody.profile.navigated_limits`); ``False`` hands it
            to the MPC as asked (``steprot envelope`` measuring beyond the envelope it
            writes).
        disturbances: Pushes (:mod:`steprot.loop.disturbances`), a scenario's
            ``[disturbances]`` table.
        push_stream: Entropy of the random pushes' stream
            (:func:`~steprot.loop.disturbances.push_stream` of the crowd's seed and index).
        model_error: How the simulated robot differs from the controller's (a scenario's
            ``[model_error]`` table); the MPC and the IK keep the nominal robot.
        sensing: How the controller senses the CoM (a scenario's ``[sensing]`` table,
            :mod:`~steprot.plants.wholebody.estimator`).
        noise_stream: Entropy of the sensing noise's stream
            (:func:`~steprot.plants.wholebody.estimator.noise_stream` of the crowd's seed
            and index).
        robot: The robot folder that walks (``robots/<robot>/``, ``--robot``).
    """

    mpc: MPCSettings
    walk: WalkSettings
    duration: float
    speed: float = 0.5
    turn: float = 0.0
    turn_rate: float = DEFAULT_TURN_RATE
    crowd: Pedestrians | None = None
    pedestrian_radius: float = 0.25
    pedestrian_height: float = 1.7
    navigation: Mapping[str, Any] = field(default_factory=dict)
    script: tuple[Segment, ...] = ()
    limited: bool = True
    disturbances: Disturbances = field(default_factory=Disturbances)
    push_stream: tuple[int, ...] = (0, 0)
    model_error: ModelError = field(default_factory=ModelError)
    sensing: Sensing = field(default_factory=Sensing)
    noise_stream: tuple[int, ...] = (0, 0)
    robot: str = DEFAULT_ROBOT

    @property
    def scripted(self) -> bool:
        """Whether this is a scripted walk: a script and no navigator.

        It walks with the robot's script gait, ``wholebody.toml`` ``[script]`` on top of
        :attr:`mpc` (:func:`~steprot.plants.wholebody.profile.script_mpc`).
        """
        return bool(self.script) and (self.navigation or {}).get("name", "none") == "none"

    @property
    def walking_mpc(self) -> MPCSettings:
        """The MPC settings the walk runs: the script gait's when :attr:`scripted`."""
        return script_mpc(self.mpc, robot=self.robot) if self.scripted else self.mpc

    def pushes(self) -> tuple[Push, ...]:
        """Every push of the walk, in time order (the random ones drawn for its duration)."""
        return self.disturbances.schedule(self.duration, self.push_stream)

    def __post_init__(self) -> None:
        # Whole IK steps per MPC period (a bad rate fails here, before any walk runs).
        tracking = self.walk.tracking
        ik_steps_per_period(self.mpc.sampling_time, tracking.ik_rate)
        # The swing lasts a step minus the double support, and its planar motion ends
        # ``touchdown_hold`` before touch-down: both must fit in the MPC's step.
        swing = self.mpc.step_duration - tracking.double_support
        if swing <= 0.0:
            raise ConfigError(
                f"walk.tracking.double_support = {tracking.double_support!r} s leaves no swing "
                f"in a {self.mpc.step_duration:g} s step; use less than the step",
                field="double_support",
                value=tracking.double_support,
            )
        if tracking.touchdown_hold >= swing:
            raise ConfigError(
                f"walk.tracking.touchdown_hold = {tracking.touchdown_hold!r} s is not shorter "
                f"than the {swing:g} s swing (step minus double_support); use less",
                field="touchdown_hold",
                value=tracking.touchdown_hold,
            )

    def reference(self) -> Reference:
        """A fresh reference: the script's segments, or ``speed`` turning by ``turn``.

        Without a script, the heading of ``speed`` turns by ``turn`` at ``turn_rate``.

        Raises:
            ConfigError: A negative speed or a non-positive turn rate.
        """
        if self.script:
            return Script(self.script)
        return Turning(self.speed, self.turn, self.turn_rate)


def walking_robot(scenario: Scenario, robot: str | None = None) -> str:
    """The robot folder whose whole body walks ``scenario``.

    ``robot`` (``--robot``) when given; else the scenario's ``[robot] profile`` when it names
    a robot folder; else :data:`~steprot.plants.mujoco.robot.DEFAULT_ROBOT` (a profile such
    as ``paper``, Table I, is for the reduced model only).

    Raises:
        ConfigError: ``robot`` names no robot folder (the valid ones are listed).
    """
    names = robot_names()
    if robot is not None:
        if robot not in names:
            raise ConfigError(
                f"--robot {robot!r} is unknown; valid robots: {', '.join(names)}",
                field="robot",
                value=robot,
            )
        return robot
    return scenario.robot_profile if scenario.robot_profile in names else DEFAULT_ROBOT


def case_from_scenario(
    scenario: Scenario,
    *,
    crowd_id: int | None = 0,
    robot: str | None = None,
    mpc_robot: Literal["walking", "scenario"] = "walking",
) -> WalkCase:
    """The walk of a scenario for one of its stored crowds.

    Args:
        scenario: Loaded scenario (its ``[walk]`` table gives the whole-body settings).
        crowd_id: Which stored crowd (``rng([seed, id])``), or ``None`` for no crowd.
        robot: The robot that walks (:func:`walking_robot`).
        mpc_robot: ``"walking"`` plans with the walking robot's profile and whole-body
            overrides (:func:`~steprot.plants.wholebody.profile.walk_mpc`; scenario A keeps
            Table I for the reduced experiments); ``"scenario"`` keeps the scenario's robot.

    Raises:
        ConfigError: Bad ``[walk]`` table, crowd id out of range, unknown robot.
    """
    name = walking_robot(scenario, robot)
    mpc = scenario.mpc
    if mpc_robot == "walking":
        mpc = walk_mpc(mpc, scenario.walk.get("mpc"), robot=name)
    elif mpc_robot == "scenario":
        mpc = with_walk_mpc(mpc, scenario.walk.get("mpc"))
    else:
        raise ConfigError(
            f"mpc_robot {mpc_robot!r} is invalid; valid: walking, scenario",
            field="mpc_robot",
            value=mpc_robot,
        )
    crowd = None
    if crowd_id is not None:
        if not 0 <= crowd_id < scenario.crowd_count:
            raise ConfigError(
                f"crowd {crowd_id} is out of range 0..{scenario.crowd_count - 1}",
                field="crowd",
                value=crowd_id,
            )
        crowd = crowd_model(
            crowd_for(scenario.crowd, scenario.seed, crowd_id),
            scenario.crowd,
            period=mpc.sampling_time,
            robot_radius=mpc.robot.body_radius,
        )
    speed = reference_speed(name)
    speed = float(np.linalg.norm(scenario.reference_velocity)) if speed is None else speed
    script = scenario.script
    disturbances = disturbances_from_table(scenario.extras.get("disturbances"))
    model_error = model_error_from_table(scenario.extras.get("model_error"), robot=name)
    return WalkCase(
        mpc=mpc,
        walk=walk_settings(scenario.walk, tracking=tracking_settings(name)),
        duration=scenario.duration,
        speed=speed,
        crowd=crowd,
        pedestrian_radius=scenario.crowd.radius,
        pedestrian_height=scenario.crowd.height,
        navigation=dict(scenario.navigation),
        script=() if script is None else script.segments,
        disturbances=disturbances,
        push_stream=push_stream(scenario.seed, crowd_id),
        model_error=model_error,
        sensing=sensing_from_table(scenario.extras.get("sensing")),
        noise_stream=noise_stream(scenario.seed, crowd_id),
        robot=name,
    )


def model_error_from_table(
    table: Any, *, key: str = "model_error", robot: str = DEFAULT_ROBOT
) -> ModelError:
    """A scenario's ``[model_error]`` table (``None``: the nominal robot), checked.

    Raises:
        ConfigError: An unknown key or a bad value, naming ``model_error.<key>``; a negative
            payload heavier than the payload body.
    """
    error = ModelError() if table is None else load(ModelError, table, key=key)
    if error.payload_kg < 0.0:
        model = load_robot(robot)
        check_payload(model.load_model(), error, model.names.payload_body)
    return error


class WalkRunner:
    """Runs :class:`WalkCase` s, reusing compiled worlds and the Placo robot."""

    def __init__(self) -> None:
        self._worlds: dict[tuple[str, int, float, float], World] = {}
        self._iks: dict[tuple[str, str], WholeBodyIK] = {}
        # envelope.toml and envelope_navigated.toml, read once per robot, settings and gait
        self._limits: dict[tuple[str, MPCSettings, bool], SpeedLimits] = {}

    def _speed_limits(self, case: WalkCase, scripted: bool) -> SpeedLimits:
        """The limits of the case's robot, settings and gait, cached.

        A scripted walk is cut to the script gait's envelope, the others to the speed the
        navigated gait tracks. Each turn rate depends on Δθ.

        Raises:
            ConfigError: The robot's file of that gait is missing or malformed.
        """
        key = (case.robot, case.mpc, scripted)
        if key not in self._limits:
            if scripted:
                self._limits[key] = envelope_limits(case.mpc, robot=case.robot)
            else:
                self._limits[key] = navigated_limits(case.mpc, robot=case.robot)
        return self._limits[key]

    def world(self, case: WalkCase) -> World:
        """The (cached) world of the case's robot with as many cylinders as its crowd."""
        k = 0 if case.crowd is None else case.crowd.size
        key = (case.robot, k, case.pedestrian_radius, case.pedestrian_height)
        if key not in self._worlds:
            self._worlds[key] = build_world(
                k,
                pedestrian_radius=case.pedestrian_radius,
                pedestrian_height=case.pedestrian_height,
                robot=load_robot(case.robot),
            )
        return self._worlds[key]

    def ik(self, case: WalkCase, world: World) -> WholeBodyIK:
        """The (cached) whole-body IK of the case's robot for its ``upper_body`` setting."""
        mode = case.walk.tracking.upper_body
        robot: RobotModel = world.robot
        if (robot.name, mode) not in self._iks:
            actuated = actuated_joint_names(world.model)
            fixed = upper_body_joints(robot, actuated) if mode == "locked" else ()
            self._iks[robot.name, mode] = WholeBodyIK(
                robot, IKSettings(fixed_joints=fixed), actuated_joint_names=actuated
            )
        return self._iks[robot.name, mode]

    def run(
        self,
        case: WalkCase,
        *,
        reference: Reference | None = None,
        observers: Sequence[Observer] = (),
        disturbance: Disturbance | None = None,
        settle: float = 2.0,
    ) -> WalkResult:
        """Walk one case.

        Args:
            case: The walk.
            reference: Replaces the case's reference velocity (e.g. a viewer's sliders).
            observers: Told of every MPC step and of every IK step, settling included
                (e.g. a walk log, :class:`~steprot.plants.wholebody.log.WalkLog`, a video,
                the live viewer).
            disturbance: Called before every physics step with ``(data, t)``, e.g. to push.
            settle: Time to lower the CoM to h over the right foot before walking [s].

        Returns:
            The :data:`~steprot.plants.wholebody.result.WalkResult`; a fall or an IK failure
            ends the walk early.

        A scripted walk (:attr:`WalkCase.scripted`, its reference not replaced) walks the
        robot's script gait (:func:`~steprot.plants.wholebody.profile.script_mpc`).
        """
        scripted = reference is None and case.scripted
        if scripted:
            case = dataclasses.replace(case, mpc=case.walking_mpc)
        world = self.world(case)
        with self._disturbed(case, world, disturbance) as (pushes, mass):
            result = self._run(case, world, reference, observers, pushes, settle, scripted)
        echo = {
            "pushes": [p.to_json(mass) for p in pushes.applied],
            "random_pushes": case.disturbances.to_json()["random_pushes"],
            "mass_kg": round(mass, 4),
            "model_error": case.model_error.to_json(world.robot.names.payload_body),
            "sensing": case.sensing.to_json(),
        }
        extras = dataclasses.replace(result.extras, disturbances=echo, robot=case.robot)
        return dataclasses.replace(result, extras=extras)

    @contextmanager
    def _disturbed(
        self, case: WalkCase, world: World, disturbance: Disturbance | None
    ) -> Iterator[tuple[BasePushes, float]]:
        """The case's model error applied to the world while the walk lasts, its pushes."""
        with model_error_applied(world.model, case.model_error, world.robot) as mass:
            yield BasePushes(case.pushes(), mass, then=disturbance), mass

    def _run(
        self,
        case: WalkCase,
        world: World,
        reference: Reference | None,
        observers: Sequence[Observer],
        pushes: BasePushes,
        settle: float,
        scripted: bool,
    ) -> WalkResult:
        plant = WholeBodyPlant(
            world,
            case.mpc,
            case.walk,
            self.ik(case, world),
            crowd=case.crowd,
            settle=settle,
            disturbance=pushes if pushes.pushes or pushes.then is not None else None,
            observers=observers,
            sensing=case.sensing,
            noise_stream=case.noise_stream,
        )
        asked = case.reference() if reference is None else reference
        # Each gait is kept within what it was measured to walk (docs/envelope.md).
        limits = self._speed_limits(case, scripted) if case.limited else None
        loop_case = Case(
            case.mpc,
            case.duration,
            asked
            if limits is None
            else Limited(
                asked,
                limits,
                sampling_time=case.mpc.sampling_time,
                robot=world.robot.label,
            ),
            crowd=case.crowd,
            navigator=navigator_from_table(case.navigation, mpc=case.mpc),
            speed_limits=limits,
            events_are_outcomes=False,
        )
        counters = WalkCounters()
        result = run(loop_case, plant, observers=[*observers, counters])
        extras = dataclasses.replace(result.extras, counts=counters.counts(), settle_s=settle)
        result = dataclasses.replace(result, extras=extras)
        logger.info(
            "walk %s after %.1f s: %d steps, %.2f m",
            result.outcome.value,
            result.duration,
            len(result.landings),
            result.distance_m,
        )
        return result
