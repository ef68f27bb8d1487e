"""ORCA pedestrians (optimal reciprocal collision avoidance, RVO2) through ``pyrvo``.

Each pedestrian is an RVO2 agent; each period its position, last velocity and preferred
velocity are set, one ``do_step`` of the period's length is taken and its new velocity is
the one it walks. A visible robot is one more agent whose position and velocity are set to
the robot's (its preferred velocity its velocity, as CrowdNav does): the pedestrians take
their half of avoiding it, as reciprocity assumes, whatever the robot does. An invisible
robot is not in the simulation.

The defaults are CrowdNav's ORCA pedestrians (neighbour distance 10 m, 10 neighbours, time
horizon 5 s, radius 0.3 m, 0.01 m added to every radius); the maximum speed is each pedestrian's
preferred speed times ``max_speed_ratio``.
"""

from __future__ import annotations

import numpy as np
import pyrvo

from steprot.crowd.params import OrcaParams
from steprot.crowd.stepped import RobotSeen


class OrcaMotion:
    """ORCA as a :class:`~steprot.crowd.stepped.Motion` (module docstring).

    Args:
        params: The ORCA settings.
        body_radius: The pedestrians' body radius (``[crowd] radius``) [m].
        speeds: (K,) preferred speeds [m/s].
    """

    def __init__(self, params: OrcaParams, body_radius: float, speeds: np.ndarray):
        self.params = params
        self.radius = params.pedestrian_radius(body_radius)
        self.max_speeds = np.maximum(np.asarray(speeds, dtype=float), 1e-3) * (
            params.max_speed_ratio
        )
        self._sim: pyrvo.RVOSimulator | None = None
        self._robot: int | None = None

    def __getstate__(self) -> dict[str, object]:
        """Pickled without its RVO2 simulation (a run starts with :meth:`reset`)."""
        return {**self.__dict__, "_sim": None, "_robot": None}

    def reset(self, positions: np.ndarray, velocities: np.ndarray) -> None:
        """A new simulation, one agent per pedestrian (the robot added at its first step)."""
        p = self.params
        sim = pyrvo.RVOSimulator()
        sim.set_agent_defaults(
            p.neighbor_dist, p.max_neighbors, p.time_horizon, p.time_horizon, self.radius, 1.0
        )
        for i, (pos, vel) in enumerate(zip(positions, velocities, strict=True)):
            agent = sim.add_agent((float(pos[0]), float(pos[1])))
            sim.set_agent_velocity(agent, (float(vel[0]), float(vel[1])))
            sim.set_agent_max_speed(agent, float(self.max_speeds[i]))
        self._sim, self._robot = sim, None

    def step(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        preferred: np.ndarray,
        robot: RobotSeen | None,
        dt: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The velocities ORCA chooses for the next ``dt`` [m/s] (seen and walked alike)."""
        sim = self._sim
        if sim is None:
            raise RuntimeError("OrcaMotion.step before reset")
        sim.set_time_step(float(dt))
        k = positions.shape[0]
        for i in range(k):
            sim.set_agent_position(i, (float(positions[i, 0]), float(positions[i, 1])))
            sim.set_agent_velocity(i, (float(velocities[i, 0]), float(velocities[i, 1])))
            sim.set_agent_pref_velocity(i, (float(preferred[i, 0]), float(preferred[i, 1])))
        if robot is not None:
            if self._robot is None:
                self._robot = sim.add_agent((float(robot.position[0]), float(robot.position[1])))
            r = self._robot
            v = (float(robot.velocity[0]), float(robot.velocity[1]))
            sim.set_agent_position(r, (float(robot.position[0]), float(robot.position[1])))
            sim.set_agent_velocity(r, v)
            sim.set_agent_pref_velocity(r, v)
            sim.set_agent_radius(r, self.params.robot_radius(float(robot.radius)))
            sim.set_agent_max_speed(r, max(float(np.hypot(*v)), 1e-3))
        elif self._robot is not None:  # out of the way: never met
            sim.set_agent_position(self._robot, (1e6, 1e6))
            sim.set_agent_velocity(self._robot, (0.0, 0.0))
            sim.set_agent_pref_velocity(self._robot, (0.0, 0.0))
        sim.do_step()
        out = np.empty((k, 2))
        for i in range(k):
            v = sim.get_agent_velocity(i)
            out[i] = (v.x, v.y)
        return out, out.copy()
