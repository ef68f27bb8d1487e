"""The settings of the crowd models (``[crowd] model`` and its tables), apart from the models.

Kept free of the model libraries so that reading a scenario imports none of them.
"""

from __future__ import annotations

from dataclasses import dataclass

from steprot.config import check, setting

MODELS = ("constant_velocity", "orca", "social_force")
"""The crowd models a ``[crowd] model`` can name: the paper's pedestrians, who ignore the
robot and each other, ORCA (:mod:`steprot.crowd.orca`) and the social force model
(:mod:`steprot.crowd.social_force`)."""


@dataclass(frozen=True)
class OrcaParams:
    """The ``[crowd.orca]`` table.

    Attributes:
        neighbor_dist: Agents within this are taken into account [m].
        max_neighbors: At most this many of them.
        time_horizon: Velocities are collision-free for this long against other agents [s].
        radius: A pedestrian's radius as ORCA sees it [m] (its body, ``[crowd] radius``,
            when 0).
        safety_space: Added to every radius ORCA is given, the robot's too [m]: CrowdNav's
            ORCA policy adds 0.01 m to each (its own ``safety_space`` 0 on top), so that
            agents avoiding each other stop 2 cm apart instead of exactly touching.
        max_speed_ratio: A pedestrian's top speed over its preferred speed.
    """

    neighbor_dist: float = setting(10.0, unit="m", low=0.0, strict=True)
    max_neighbors: int = setting(10, low=1)
    time_horizon: float = setting(5.0, unit="s", low=0.0, strict=True)
    radius: float = setting(0.0, unit="m", low=0.0)
    safety_space: float = setting(0.01, unit="m", low=0.0)
    max_speed_ratio: float = setting(1.0, low=1.0)

    def __post_init__(self) -> None:
        check(self)

    def pedestrian_radius(self, body_radius: float) -> float:
        """The radius ORCA gives a pedestrian of ``body_radius`` [m].

        ``radius`` (the body's when 0) plus ``safety_space``.
        """
        return (self.radius or body_radius) + self.safety_space

    def robot_radius(self, body_radius: float) -> float:
        """The radius ORCA gives the robot's disc of ``body_radius`` [m]."""
        return body_radius + self.safety_space


LAYOUTS = ("ahead", "circle_crossing", "crossing_flows", "head_on_flow")
"""Where the pedestrians start and where they go (:mod:`steprot.crowd.layouts`)."""


@dataclass(frozen=True)
class Layout:
    """The ``[crowd.layout]`` table of the goal-directed layouts (``[crowd] layout``).

    The robot starts at the origin facing +x and its goal is ``goal_distance`` ahead.

    Attributes:
        speed: Every pedestrian's preferred speed [m/s].
        circle_radius: ``circle_crossing``: the circle about the midpoint of the robot's
            start and goal the pedestrians start on [m] (CrowdNav: 4 m).
        noise: ``circle_crossing``: each start coordinate is off the circle by up to this
            [m] (CrowdNav: 0.5 m).
        clearance: Nobody starts or ends within this of the robot's start or goal, and no
            two pedestrians within their two radii plus this of each other [m].
        goal_distance: The robot's start-to-goal distance [m] (CrowdNav: 8 m).
        stream_length: ``crossing_flows`` / ``head_on_flow``: how far back each stream
            reaches [m]; its pedestrians start spread uniformly over it.
        stream_width: Their spread across their walking direction [m].
    """

    speed: float = setting(1.0, unit="m/s", low=0.0, strict=True)
    circle_radius: float = setting(4.0, unit="m", low=0.0, strict=True)
    noise: float = setting(0.5, unit="m", low=0.0)
    clearance: float = setting(1.0, unit="m", low=0.0)
    goal_distance: float = setting(8.0, unit="m", low=0.0, strict=True)
    stream_length: float = setting(12.0, unit="m", low=0.0, strict=True)
    stream_width: float = setting(3.0, unit="m", low=0.0, strict=True)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class SocialForceParams:
    """The ``[crowd.social_force]`` table: JuPedSim's social force model.

    Helbing, Farkas & Vicsek (2000); the parameters and their defaults are JuPedSim's.

    Attributes:
        mass: A pedestrian's mass [kg].
        reaction_time: How fast it relaxes to its desired velocity [s].
        agent_scale: Strength of the repulsion between pedestrians [N].
        obstacle_scale: Strength of the repulsion of walls [N] (there are none here).
        force_distance: Range of the repulsion [m].
        time_step: The model's integration step [s] (a period is integrated in steps).
    """

    mass: float = setting(80.0, unit="kg", low=0.0, strict=True)
    reaction_time: float = setting(0.5, unit="s", low=0.0, strict=True)
    agent_scale: float = setting(2000.0, unit="N", low=0.0)
    obstacle_scale: float = setting(2000.0, unit="N", low=0.0)
    force_distance: float = setting(0.08, unit="m", low=0.0, strict=True)
    time_step: float = setting(0.01, unit="s", low=0.0, strict=True)

    def __post_init__(self) -> None:
        check(self)
