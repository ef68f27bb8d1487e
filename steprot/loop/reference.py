"""The reference velocity ``ċ_ref`` of a walk: one type for every plant and every app.

The closed loop asks its :class:`Reference` once per MPC step for the velocity at that time,
showing it the robot's CoM (a reference that walks to a point needs it). Three kinds cover
the command line and the viewer: :class:`Constant`, :class:`Turning` (a constant speed whose
heading turns at a rate) and :class:`OfTime` (any function of time). :func:`as_reference`
turns a constant or a function into one.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from steprot.errors import ConfigError


class Reference(abc.ABC):
    """``ċ_ref`` over a walk [m/s], asked once per MPC step."""

    def reset(self) -> None:  # noqa: B027 - most references keep no state
        """Forget what an earlier walk left (called by the loop before it starts)."""

    @abc.abstractmethod
    def velocity(self, time_s: float, p_world_com: np.ndarray) -> np.ndarray:
        """The (2,) world-frame reference velocity at a time [m/s].

        Args:
            time_s: Time since the walk started [s].
            p_world_com: (2,) the robot's CoM as the MPC sees it now [m].
        """


@dataclass(frozen=True)
class Constant(Reference):
    """The same velocity all along.

    Attributes:
        value: (2,) world-frame velocity [m/s].
    """

    value: np.ndarray

    def __post_init__(self) -> None:
        v = np.array(self.value, dtype=float).reshape(-1)
        if v.shape != (2,) or not np.all(np.isfinite(v)):
            raise ConfigError(
                f"a reference velocity is a finite (vx, vy) [m/s], got {self.value!r}",
                field="reference_velocity",
                value=self.value,
            )
        object.__setattr__(self, "value", v)

    def velocity(self, time_s: float, p_world_com: np.ndarray) -> np.ndarray:
        """The constant (2,) velocity [m/s]."""
        return self.value


@dataclass(frozen=True)
class Turning(Reference):
    """A constant speed whose heading turns by ``turn`` at ``rate`` from ``start`` on.

    Attributes:
        speed: Norm of the velocity [m/s], >= 0.
        turn: Total heading change [rad], signed (positive: to the left).
        rate: Heading rate while turning [rad/s], > 0.
        start: Time the turn starts [s].
        heading: Initial heading [rad].
    """

    speed: float
    turn: float = 0.0
    rate: float = math.radians(15.0) / 0.8
    start: float = 0.8
    heading: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise ConfigError(
                f"turn rate must be > 0 rad/s, got {self.rate}", field="rate", value=self.rate
            )
        if not (math.isfinite(self.speed) and self.speed >= 0.0):
            raise ConfigError(
                f"speed must be >= 0 m/s, got {self.speed}", field="speed", value=self.speed
            )
        for name in ("turn", "start", "heading"):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(
                    f"{name} must be finite, got {getattr(self, name)}",
                    field=name,
                    value=getattr(self, name),
                )

    def velocity(self, time_s: float, p_world_com: np.ndarray) -> np.ndarray:
        """``speed (cos ψ, sin ψ)`` with ψ the heading reached at ``time_s`` [m/s]."""
        done = min(max(time_s - self.start, 0.0) * self.rate, abs(self.turn))
        psi = self.heading + math.copysign(done, self.turn)
        return self.speed * np.array([math.cos(psi), math.sin(psi)])


@dataclass(frozen=True)
class OfTime(Reference):
    """Any function of time (e.g. a viewer's sliders read at call time).

    Attributes:
        function: Time [s] -> (2,) velocity [m/s].
    """

    function: Callable[[float], npt.ArrayLike]

    def velocity(self, time_s: float, p_world_com: np.ndarray) -> np.ndarray:
        """The function's (2,) value at ``time_s`` [m/s]."""
        return np.asarray(self.function(time_s), dtype=float)


def as_reference(value: Reference | Callable[[float], npt.ArrayLike] | npt.ArrayLike) -> Reference:
    """A :class:`Reference` from a reference, a function of time or a constant (vx, vy).

    Raises:
        ConfigError: A constant that is not a finite (vx, vy).
    """
    if isinstance(value, Reference):
        return value
    if callable(value):
        return OfTime(value)
    return Constant(np.asarray(value, dtype=float))
