"""Stepping the simulation: the IK's servo targets, the physics steps, the disturbances.

One IK step (:meth:`Stepping.solve`) gives the servo targets for the feet and the CoM; the
physics steps between two of them (:meth:`Stepping.step_physics`) ramp the servo targets
linearly from the last ones (a first-order hold), call the disturbance before each (e.g. a
schedule of pushes, :class:`BasePushes`, or one force, :func:`base_push`) and tell the
walk's checks.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from steprot.errors import SolverError
from steprot.geometry.constraints import Side
from steprot.loop.disturbances import Push
from steprot.plants.mujoco.robot import floating_base
from steprot.plants.mujoco.world import World
from steprot.plants.wholebody.checks import Monitor
from steprot.plants.wholebody.counter_yaw import CounterYaw
from steprot.plants.wholebody.ik import WholeBodyIK
from steprot.plants.wholebody.swing import mean_yaw

Disturbance = Callable[[mujoco.MjData, float], None]
"""Called before every physics step with ``(data, t)``, e.g. to push the robot."""


def base_push(force: tuple[float, float], start: float, length: float) -> Disturbance:
    """A :data:`Disturbance` that pushes the robot's base horizontally, once.

    ``force`` [N] along world x and y, from ``start`` for ``length`` seconds of walking time.
    """
    push = np.array([force[0], force[1], 0.0])
    model: mujoco.MjModel | None = None  # the last world's, and its base body
    base = -1

    def disturb(data: mujoco.MjData, t: float) -> None:
        nonlocal model, base
        if data.model is not model:  # looked up once per world, not every physics step
            model, base = data.model, floating_base(data.model)
        data.xfrc_applied[base, :3] = push if start <= t < start + length else 0.0

    return disturb


class BasePushes:
    """A :data:`Disturbance`: pushes on the base, each a velocity change of the whole robot.

    A push of ``Δv`` over ``duration_s`` is the horizontal force ``m Δv / T`` on the base
    for the ``T = n dt`` of the ``n = round(duration_s / dt)`` physics steps that start in
    ``[at_s, at_s + duration_s)``, ``m`` the robot's simulated mass: its impulse is exactly
    ``m Δv``.

    Args:
        pushes: The pushes (world frame).
        mass_kg: The robot's simulated mass [kg], payload included.
        then: Another disturbance called after the pushes (one that sets the base's force
            replaces theirs), or ``None``.

    Attributes:
        applied: The pushes that have started, in order.
    """

    def __init__(
        self, pushes: tuple[Push, ...], mass_kg: float, *, then: Disturbance | None = None
    ):
        self.pushes, self.mass_kg = tuple(sorted(pushes, key=lambda p: p.at_s)), mass_kg
        self.then = then
        self.applied: list[Push] = []
        self._started: set[int] = set()
        self._model: mujoco.MjModel | None = None
        self._base = -1

    def __call__(self, data: mujoco.MjData, t: float) -> None:
        """Set the base's applied force for the physics step ending at ``t`` [s]."""
        if data.model is not self._model:  # looked up once per world
            self._model, self._base = data.model, floating_base(data.model)
        dt = float(data.model.opt.timestep)
        start = t - dt  # the step's start
        force = np.zeros(3)
        for k, push in enumerate(self.pushes):
            n = max(1, round(push.duration_s / dt))
            first = push.at_s - 0.5 * dt
            if first <= start < first + n * dt:
                force[:2] += (self.mass_kg / (n * dt)) * np.asarray(push.dv)
                if k not in self._started:
                    self._started.add(k)
                    self.applied.append(push)
            elif start < first:
                break
        data.xfrc_applied[self._base, :3] = force
        if self.then is not None:
            self.then(data, t)


class Stepping:
    """The IK and physics steps of the whole-body plant (module docstring).

    Args:
        world: The MuJoCo world.
        ik: The whole-body IK.
        dt: The IK period [s].
        physics_per_ik: Physics steps per IK step.
        disturbance: Called before every physics step, or ``None``.
        counter_yaw: The walk's waist counter-rotation, or ``None``
            (:mod:`~steprot.plants.wholebody.counter_yaw`).
    """

    def __init__(
        self,
        world: World,
        ik: WholeBodyIK,
        *,
        dt: float,
        physics_per_ik: int,
        disturbance: Disturbance | None = None,
        counter_yaw: CounterYaw | None = None,
    ):
        self.world, self.ik, self.dt = world, ik, dt
        self.physics_per_ik, self.disturbance = physics_per_ik, disturbance
        self.counter_yaw = counter_yaw

    def solve(self, T_feet: dict[Side, np.ndarray], p_world_com: np.ndarray) -> np.ndarray:
        """One IK step: the servo targets, retried without velocity limits if need be.

        A target that moved too fast for the IK's velocity limits has no solution with them.

        Raises:
            SolverError: The IK has no solution even without velocity limits.
        """
        try:
            return self.solve_once(T_feet, p_world_com)
        except SolverError:
            try:
                self.ik.solver.enable_velocity_limits(False)
                return self.solve_once(T_feet, p_world_com)
            finally:
                self.ik.solver.enable_velocity_limits(self.ik.settings.velocity_limits)

    def solve_once(self, T_feet: dict[Side, np.ndarray], p_world_com: np.ndarray) -> np.ndarray:
        """One IK step with the IK's own limits: the servo targets, actuator order.

        Raises:
            SolverError: The IK has no solution.
        """
        T_left, T_right = T_feet[Side.LEFT], T_feet[Side.RIGHT]
        yaw_trunk = mean_yaw(
            math.atan2(T_left[1, 0], T_left[0, 0]), math.atan2(T_right[1, 0], T_right[0, 0])
        )
        return self.ik.solve(
            T_left, T_right, p_world_com, yaw_trunk, self.dt, counter_yaw=self.counter_yaw
        )

    def step_physics(self, q_target: np.ndarray, time_s: float, monitor: Monitor) -> None:
        """The physics steps of one IK step ending at ``time_s`` [s], towards ``q_target``."""
        model, data = self.world.model, self.world.data
        n_phys = self.physics_per_ik
        q_from = data.ctrl.copy()
        dq = q_target - q_from
        for j in range(n_phys):
            np.add(q_from, ((j + 1) / n_phys) * dq, out=data.ctrl)
            if self.disturbance is not None:
                self.disturbance(data, time_s - (n_phys - 1 - j) * model.opt.timestep)
            mujoco.mj_step(model, data)
            monitor.after_physics(data, time_s)
        monitor.after_ik(data)
