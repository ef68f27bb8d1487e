"""Social-force pedestrians (Helbing et al. 2000) through JuPedSim.

JuPedSim integrates its pedestrians itself, in ``time_step`` steps, on a walkable square
far larger than any scene; each pedestrian follows a direct-steering stage whose target is
set every period a metre along its preferred velocity, its desired speed that velocity's
norm (so that it slows into its goal). Positions cannot be set in JuPedSim: the crowd's are
JuPedSim's (the velocity walked over a period is its displacement over the period), and a
visible robot is an agent removed and added again every period where the robot is, at its
velocity, with a desired speed of 0 (the pedestrians feel it; it does not move by itself
before it is placed again). The first of the period's steps runs without it (JuPedSim
removes an agent at its next step). Were the robot's disc to overlap a pedestrian, JuPedSim
refuses the agent: the robot is then left out for that period (a body contact, counted as
such).
"""

from __future__ import annotations

import jupedsim as jps
import numpy as np

from steprot.crowd.params import SocialForceParams
from steprot.crowd.stepped import RobotSeen

_AREA = 1_000.0
"""[m] Half side of the walkable square."""
_AHEAD = 1.0
"""[m] How far along its preferred velocity a pedestrian's target is set."""


class SocialForceMotion:
    """The social force model as a :class:`~steprot.crowd.stepped.Motion`.

    Args:
        params: The model's settings.
        radius: The pedestrians' body radius [m].
    """

    def __init__(self, params: SocialForceParams, radius: float):
        self.params, self.radius = params, float(radius)
        self._sim: jps.Simulation | None = None
        self._ids: list[int] = []
        self._robot: int | None = None

    def __getstate__(self) -> dict[str, object]:
        """Pickled without its JuPedSim simulation (a run starts with :meth:`reset`)."""
        return {**self.__dict__, "_sim": None, "_ids": [], "_robot": None}

    def _agent(
        self, position: np.ndarray, velocity: np.ndarray, speed: float, radius: float = 0.0
    ) -> jps.SocialForceModelAgentParameters:
        p = self.params
        heading = velocity if np.hypot(*velocity) > 1e-9 else np.array([1.0, 0.0])
        return jps.SocialForceModelAgentParameters(
            position=(float(position[0]), float(position[1])),
            orientation=(float(heading[0]), float(heading[1])),
            journey_id=self._journey,
            stage_id=self._stage,
            velocity=(float(velocity[0]), float(velocity[1])),
            mass=p.mass,
            desired_speed=float(speed),
            reaction_time=p.reaction_time,
            agent_scale=p.agent_scale,
            obstacle_scale=p.obstacle_scale,
            force_distance=p.force_distance,
            radius=radius or self.radius,
        )

    def reset(self, positions: np.ndarray, velocities: np.ndarray) -> None:
        """A new simulation, one agent per pedestrian."""
        a = _AREA
        sim = jps.Simulation(
            model=jps.SocialForceModel(),
            geometry=[(-a, -a), (a, -a), (a, a), (-a, a)],
            dt=self.params.time_step,
        )
        self._stage = sim.add_direct_steering_stage()
        self._journey = sim.add_journey(jps.JourneyDescription([self._stage]))
        self._sim, self._robot = sim, None
        self._ids = [
            sim.add_agent(self._agent(p, v, float(np.hypot(*v))))
            for p, v in zip(positions, velocities, strict=True)
        ]

    def step(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        preferred: np.ndarray,
        robot: RobotSeen | None,
        dt: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """JuPedSim's velocities now and its mean velocities over the next ``dt`` [m/s]."""
        sim = self._sim
        if sim is None:
            raise RuntimeError("SocialForceMotion.step before reset")
        k = len(self._ids)
        start = np.empty((k, 2))
        seen = np.empty((k, 2))
        for i, ident in enumerate(self._ids):
            agent = sim.agent(ident)
            start[i] = agent.position
            seen[i] = agent.model.velocity
            speed = float(np.hypot(*preferred[i]))
            unit = preferred[i] / speed if speed > 1e-9 else np.zeros(2)
            agent.target = tuple(start[i] + _AHEAD * unit) if speed > 1e-9 else tuple(start[i])
            agent.model.desired_speed = speed
        steps = max(1, int(round(dt / self.params.time_step)))
        if self._robot is not None:  # removed at the next step
            sim.mark_agent_for_removal(self._robot)
            self._robot = None
            sim.iterate()
            steps -= 1
        if robot is not None and steps > 0:
            self._place_robot(robot)
        for _ in range(steps):
            sim.iterate()
        end = np.array([sim.agent(i).position for i in self._ids], dtype=float).reshape(k, 2)
        return seen, (end - start) / dt

    def _place_robot(self, robot: RobotSeen) -> None:
        sim = self._sim
        assert sim is not None
        params = self._agent(robot.position, robot.velocity, 0.0, float(robot.radius))
        try:
            self._robot = sim.add_agent(params)
        except RuntimeError:  # overlapping a pedestrian: JuPedSim refuses it
            self._robot = None
            return
        agent = sim.agent(self._robot)
        agent.target = (float(robot.position[0]), float(robot.position[1]))
