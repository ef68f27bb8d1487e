"""One whole-body walk from a scenario: robot profile, crowd, reference, world.

Shared by ``steprot walk`` and ``steprot executability``; worlds are cached per pedestrian
count and cylinder size (compiling Talos takes ~0.3 s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from steprot.crowd import Crowd, crowd_for
from steprot.errors import ConfigError
from steprot.mpc.settings import MPCSettings
from steprot.scenario import Scenario
from steprot.sim.world import World, build_world
from steprot.wholebody.ik import WholeBodyIK
from steprot.wholebody.log import WalkLog
from steprot.wholebody.profile import talos_mpc, walk_settings
from steprot.wholebody.references import Reference, turning_reference
from steprot.wholebody.result import WalkResult
from steprot.wholebody.settings import WalkSettings
from steprot.wholebody.walker import Disturbance, FrameCallback, Walker


@dataclass(frozen=True)
class WalkCase:
    """Everything one walk depends on.

    Attributes:
        mpc: MPC settings (robot = the Talos profile unless the scenario says otherwise).
        walk: Whole-body settings.
        duration: Walking time [s].
        speed: Norm of the reference velocity [m/s].
        turn: Total heading change of the reference [rad] (0: straight).
        turn_rate: Heading rate while turning [rad/s].
        crowd: Pedestrians, or ``None``.
        pedestrian_radius: Cylinder radius [m].
        pedestrian_height: Cylinder height [m].
    """

    mpc: MPCSettings
    walk: WalkSettings
    duration: float
    speed: float = 0.5
    turn: float = 0.0
    turn_rate: float = math.radians(15.0) / 0.8
    crowd: Crowd | None = None
    pedestrian_radius: float = 0.25
    pedestrian_height: float = 1.7

    def reference(self) -> Reference:
        """The reference velocity as a function of time."""
        return turning_reference(self.speed, self.turn, self.turn_rate)


def case_from_scenario(
    scenario: Scenario, *, crowd_id: int | None = 0, robot_profile: str | None = "talos"
) -> WalkCase:
    """The walk of a scenario for one of its stored crowds.

    Args:
        scenario: Loaded scenario (its ``[walk]`` table gives the whole-body settings).
        crowd_id: Which stored crowd (``rng([seed, id])``), or ``None`` for no crowd.
        robot_profile: ``"talos"`` replaces the scenario's robot by the Talos profile
            (scenario A keeps Table I for the reduced experiments); ``None`` keeps it.

    Raises:
        ConfigError: Bad ``[walk]`` table, crowd id out of range, unknown profile.
    """
    mpc = scenario.mpc
    if robot_profile == "talos":
        mpc = talos_mpc(mpc)
    elif robot_profile is not None:
        raise ConfigError(
            f"robot profile {robot_profile!r} is not walkable; valid: talos",
            field="robot_profile",
            value=robot_profile,
        )
    crowd = None
    if crowd_id is not None:
        if not 0 <= crowd_id < scenario.crowd_count:
            raise ConfigError(
                f"crowd {crowd_id} is out of range 0..{scenario.crowd_count - 1}",
                field="crowd",
                value=crowd_id,
            )
        crowd = crowd_for(scenario.crowd, scenario.seed, crowd_id)
    speed = float(np.linalg.norm(scenario.reference_velocity))
    return WalkCase(
        mpc=mpc,
        walk=walk_settings(scenario.walk),
        duration=scenario.duration,
        speed=speed,
        crowd=crowd,
        pedestrian_radius=scenario.crowd.radius,
        pedestrian_height=scenario.crowd.height,
    )


class WalkRunner:
    """Runs :class:`WalkCase` s, reusing compiled worlds and the Placo robot."""

    def __init__(self) -> None:
        self._worlds: dict[tuple[int, float, float], World] = {}
        self._ik: WholeBodyIK | None = None

    def world(self, case: WalkCase) -> World:
        """The (cached) world with as many cylinders as the case's crowd."""
        k = 0 if case.crowd is None else case.crowd.size
        key = (k, case.pedestrian_radius, case.pedestrian_height)
        if key not in self._worlds:
            self._worlds[key] = build_world(
                k,
                pedestrian_radius=case.pedestrian_radius,
                pedestrian_height=case.pedestrian_height,
            )
        return self._worlds[key]

    def run(
        self,
        case: WalkCase,
        *,
        log: WalkLog | None = None,
        on_frame: FrameCallback | None = None,
        disturbance: Disturbance | None = None,
    ) -> WalkResult:
        """Walk one case; see :meth:`steprot.wholebody.walker.Walker.run`."""
        world = self.world(case)
        walker = Walker(world, case.mpc, case.walk, ik=self._ik)
        self._ik = walker.ik
        return walker.run(
            case.duration,
            case.reference(),
            case.crowd,
            log=log,
            on_frame=on_frame,
            disturbance=disturbance,
        )
