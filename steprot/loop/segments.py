"""The segments of a scripted walk: walk, turn, goto and stand, as small frozen values.

Each checks its values when made (a :class:`~steprot.errors.ConfigError` naming the field);
:class:`~steprot.loop.script.Script` runs them in order, :mod:`steprot.loop.script_file`
reads them from ``[[script]]`` tables.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from steprot.errors import ConfigError, require_number

DEFAULT_TURN_RATE = math.radians(15.0) / 0.8
"""Heading rate of a turn when none is given [rad/s]: Δθ/2 per 0.8 s step at Δθ = 30°."""


def _finite(owner: str, name: str, value: float, *, positive: bool = False) -> None:
    require_number(owner, name, value, low=0.0 if positive else None, strict=True)


def _pair(owner: str, name: str, value: Any) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise ConfigError(
            f"{owner}.{name} = {value!r} is invalid: expected two numbers", field=name, value=value
        )
    for v in value:
        _finite(owner, name, v)
    return float(value[0]), float(value[1])


@dataclass(frozen=True)
class Walk:
    """Walk for ``duration`` at ``velocity`` in the heading frame, turning at ``turn_rate``.

    Attributes:
        duration: [s], > 0.
        velocity: (forward, left) [m/s].
        turn_rate: Heading rate [rad/s] (left positive).
    """

    duration: float
    velocity: tuple[float, float] = (0.3, 0.0)
    turn_rate: float = 0.0

    def __post_init__(self) -> None:
        _finite("Walk", "duration", self.duration, positive=True)
        object.__setattr__(self, "velocity", _pair("Walk", "velocity", self.velocity))
        _finite("Walk", "turn_rate", self.turn_rate)

    kind = "walk"


@dataclass(frozen=True)
class Turn:
    """Turn the heading by ``angle`` at ``rate``, in place or walking at ``velocity``.

    Attributes:
        angle: [rad], left positive, not 0.
        rate: [rad/s], > 0.
        velocity: (forward, left) [m/s] while turning.
    """

    angle: float
    rate: float = DEFAULT_TURN_RATE
    velocity: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        _finite("Turn", "angle", self.angle)
        if self.angle == 0.0:
            raise ConfigError("Turn.angle = 0 is invalid: turn by a non-zero angle", field="angle")
        _finite("Turn", "rate", self.rate, positive=True)
        object.__setattr__(self, "velocity", _pair("Turn", "velocity", self.velocity))

    kind = "turn"


@dataclass(frozen=True)
class GoTo:
    """Walk to ``target`` at ``speed``, facing the way, until within ``tolerance``.

    Attributes:
        target: (x, y) in the world [m].
        speed: [m/s], > 0.
        tolerance: [m], > 0.
    """

    target: tuple[float, float]
    speed: float = 0.3
    tolerance: float = 0.15

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", _pair("GoTo", "target", self.target))
        _finite("GoTo", "speed", self.speed, positive=True)
        _finite("GoTo", "tolerance", self.tolerance, positive=True)

    kind = "goto"


@dataclass(frozen=True)
class Stand:
    """Come to rest and stand for ``duration`` [s] (> 0)."""

    duration: float

    def __post_init__(self) -> None:
        _finite("Stand", "duration", self.duration, positive=True)

    kind = "stand"


Segment = Walk | Turn | GoTo | Stand
