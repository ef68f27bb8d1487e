"""Pedestrians who move as a model stepped with the robot (ORCA, social force).

A :class:`SteppedCrowd` has the interface of :class:`~steprot.crowd.model.Crowd` that the loop,
the plants and the viewer read (``initial``, ``size``, ``velocities``, :meth:`positions`,
:meth:`in_view`, :meth:`predict`) and one more: :meth:`advance`, which the loop calls at the
start of every MPC period with what the pedestrians see of the robot (its CoM position and
velocity). The model then chooses each pedestrian's velocity for the period, and the
pedestrians walk it at constant velocity until the next call::

    p(t) = p_k + (t - t_k) v_k        for t_k <= t <= t_k + tau

so that the MuJoCo cylinders move smoothly between periods, and every time already walked is
kept (:meth:`positions` of a past time replays it, as a walk log and the viewer do). The
controller sees ``p_k`` and ``v_k``, never the model (it predicts them at constant velocity,
the paper's assumption).

A stepped crowd is a simulation: :meth:`reset` (called by the loop when a run starts) puts it
back at its initial state, so the same object can be run again with the same result.

Each pedestrian walks towards a goal at its preferred speed, or, without a goal, at its
preferred velocity for ever (scenario A: the drawn velocity is the preferred one).
"""

from __future__ import annotations

import time
from copy import deepcopy
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from steprot.errors import ConfigError
from steprot.geometry import field_of_view as fov

GOAL_SLOWDOWN = 1.0
"""[m] Within this of its goal a pedestrian's preferred speed falls linearly to 0."""


class Motion(Protocol):
    """A pedestrian-dynamics model: the velocities of one period from the state now."""

    def reset(self, positions: np.ndarray, velocities: np.ndarray) -> None:
        """Start from these (K, 2) positions and velocities."""
        ...

    def step(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        preferred: np.ndarray,
        robot: RobotSeen | None,
        dt: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The (K, 2) velocities seen now and the (K, 2) mean velocities walked over ``dt``.

        A model that chooses a velocity and holds it (ORCA) gives it twice; one that
        integrates forces finer (social force) gives its velocities at the step's start,
        which an observer sees, and the mean over the step, which keeps the crowd's
        positions on the model's own.

        Args:
            positions: (K, 2) positions now [m].
            velocities: (K, 2) velocities of the last period [m/s].
            preferred: (K, 2) preferred velocities (towards each goal) [m/s].
            robot: What the pedestrians see of the robot, ``None`` when it is invisible.
            dt: The period [s].
        """
        ...


@dataclass(frozen=True)
class RobotSeen:
    """What the pedestrians see of the robot: a disc moving at a velocity.

    Attributes:
        position: (2,) CoM position [m].
        velocity: (2,) CoM velocity [m/s].
        radius: Body radius [m].
    """

    position: np.ndarray
    velocity: np.ndarray
    radius: float


class SteppedCrowd:
    """A crowd stepped with the robot by a :class:`Motion` (module docstring).

    Args:
        initial: (K, 2) positions at t = 0 [m].
        preferred: (K, 2) preferred velocities [m/s]; the first period walks them.
        motion: The pedestrian dynamics.
        period: The loop's period ``tau`` [s] (an :meth:`advance` per period).
        goals: (K, 2) goals [m], or ``None``: each walks its preferred velocity for ever.
        robot_visible: Whether the pedestrians react to the robot.
        robot_radius: The robot's body radius as the pedestrians see it [m].
        radius: The pedestrians' body radius [m].
        name: The model's name (``[crowd] model``).
    """

    def __init__(
        self,
        initial: npt.ArrayLike,
        preferred: npt.ArrayLike,
        motion: Motion,
        *,
        period: float,
        goals: npt.ArrayLike | None = None,
        robot_visible: bool = True,
        robot_radius: float = 0.3,
        radius: float = 0.25,
        name: str = "",
    ):
        self.initial = np.array(initial, dtype=float)
        self.preferred = np.array(preferred, dtype=float)
        if self.initial.ndim != 2 or self.initial.shape[1] != 2:
            raise ConfigError(
                f"SteppedCrowd needs (K, 2) initial positions, got {self.initial.shape}",
                field="initial",
                value=self.initial.shape,
            )
        if self.preferred.shape != self.initial.shape:
            raise ConfigError(
                f"SteppedCrowd needs preferred velocities of the positions' shape "
                f"{self.initial.shape}, got {self.preferred.shape}",
                field="preferred",
                value=self.preferred.shape,
            )
        self.goals = None if goals is None else np.array(goals, dtype=float)
        if self.goals is not None and self.goals.shape != self.initial.shape:
            raise ConfigError(
                f"SteppedCrowd needs goals of the positions' shape {self.initial.shape}, got "
                f"{self.goals.shape}",
                field="goals",
                value=self.goals.shape,
            )
        if not period > 0.0:
            raise ConfigError(
                f"period = {period!r} s is invalid: it must be > 0", field="period", value=period
            )
        self.motion, self.period = motion, float(period)
        self.robot_visible, self.robot_radius = bool(robot_visible), float(robot_radius)
        self.speeds = np.hypot(self.preferred[:, 0], self.preferred[:, 1])
        self.radius, self.name = float(radius), name
        self.reset()

    # -- the Crowd interface -------------------------------------------------------------

    @property
    def size(self) -> int:
        """Number of pedestrians."""
        return int(self.initial.shape[0])

    @property
    def velocities(self) -> np.ndarray:
        """(K, 2) velocities now [m/s]: what an observer sees at the current period's start."""
        return self._seen

    def _period(self, time_s: float) -> int | None:
        """The walked period holding a past time (-1: before the first; ``None``: now or later)."""
        if time_s >= self._time - 1e-12 or not self._times:
            return None
        return int(np.searchsorted(self._times, time_s, side="right")) - 1

    def positions(self, time_s: float) -> np.ndarray:
        """(K, 2) positions at a time [m]: walked, or on from the current period."""
        k = self._period(time_s)
        if k is None:
            return self._position + (time_s - self._time) * self._velocity
        if k < 0:
            return self.initial + time_s * self._velocities[0]
        return self._positions[k] + (time_s - self._times[k]) * self._velocities[k]

    def in_view(self, time_s: float, centre: npt.ArrayLike, radius: float) -> np.ndarray:
        """(K,) mask of pedestrians within ``radius`` of ``centre`` at a time."""
        return fov.in_view(self.positions(time_s), np.asarray(centre, dtype=float), radius)

    def predict(
        self, time_s: float, offsets: npt.ArrayLike, *, mask: npt.ArrayLike | None = None
    ) -> np.ndarray:
        """Constant-velocity prediction from the state at ``time_s`` (what the MPC does)."""
        pos, vel = self.positions(time_s), self.velocity_at(time_s)
        if mask is not None:
            sel = np.asarray(mask, dtype=bool)
            pos, vel = pos[sel], vel[sel]
        return fov.predict(pos, vel, np.asarray(offsets, dtype=float))

    # -- stepping ------------------------------------------------------------------------

    def reset(self) -> None:
        """Back to t = 0: the initial positions, walking their preferred velocities."""
        self._time = 0.0
        self._position = self.initial.copy()
        self._velocity = self.preferred.copy()
        self._seen = self.preferred.copy()
        self._seen_track: list[np.ndarray] = []
        self.cpu_s = 0.0  # CPU time spent stepping the crowd [s]
        self._times: list[float] = []
        self._positions: list[np.ndarray] = []
        self._velocities: list[np.ndarray] = []
        self.motion.reset(self._position.copy(), self._velocity.copy())

    def advance(
        self, time_s: float, robot_position: npt.ArrayLike, robot_velocity: npt.ArrayLike
    ) -> None:
        """The velocities of the period starting at ``time_s``, seeing the robot.

        Args:
            time_s: Start of the period [s]: the crowd walks on to it first.
            robot_position: (2,) the robot's CoM [m].
            robot_velocity: (2,) the robot's CoM velocity [m/s].

        Raises:
            ValueError: ``time_s`` is before the last period's start.
        """
        if self._times and time_s < self._times[-1] - 1e-9:
            raise ValueError(
                f"a crowd steps forward only: {time_s} s is before {self._times[-1]} s"
            )
        cpu0 = time.process_time()
        self._position = self.positions(time_s)
        self._time = float(time_s)
        robot = (
            RobotSeen(
                np.array(robot_position[:2], dtype=float),  # type: ignore[index]
                np.array(robot_velocity[:2], dtype=float),  # type: ignore[index]
                self.robot_radius,
            )
            if self.robot_visible
            else None
        )
        seen, walked = self.motion.step(
            self._position.copy(),
            self._velocity.copy(),
            self.preferred_velocities(self._position),
            robot,
            self.period,
        )
        self._velocity = np.array(walked, dtype=float)
        self._seen = np.array(seen, dtype=float)
        self._times.append(self._time)
        self._positions.append(self._position.copy())
        self._velocities.append(self._velocity.copy())
        self._seen_track.append(self._seen.copy())
        self.cpu_s += time.process_time() - cpu0

    def preferred_velocities(self, positions: np.ndarray) -> np.ndarray:
        """(K, 2) where each pedestrian wants to walk from ``positions`` [m/s].

        Towards its goal at its preferred speed, slowing to 0 over the last
        :data:`GOAL_SLOWDOWN`; without goals, the preferred velocity itself.
        """
        if self.goals is None:
            return self.preferred.copy()
        to_goal = self.goals - positions
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        speed = self.speeds * np.minimum(1.0, dist / GOAL_SLOWDOWN)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(dist[:, None] > 1e-9, to_goal / dist[:, None], 0.0)
        return unit * speed[:, None]

    def velocity_at(self, time_s: float) -> np.ndarray:
        """(K, 2) velocities seen at the start of the period holding a time [m/s]."""
        k = self._period(time_s)
        return self._seen if k is None else self._seen_track[max(k, 0)]

    def without_robot(self) -> SteppedCrowd:
        """A copy at its start that does not see the robot (the pedestrians' own paths)."""
        copy = SteppedCrowd(
            self.initial,
            self.preferred,
            deepcopy(self.motion),
            period=self.period,
            goals=self.goals,
            robot_visible=False,
            robot_radius=self.robot_radius,
            radius=self.radius,
            name=self.name,
        )
        return copy

    def track(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What was walked: period start times (P,), positions (P, K, 2), velocities (P, K, 2)."""
        k = self.size
        if not self._times:
            return np.zeros(0), np.zeros((0, k, 2)), np.zeros((0, k, 2))
        return np.array(self._times), np.array(self._positions), np.array(self._velocities)
