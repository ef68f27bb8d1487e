"""Scripted walks: segments run in order, as one :class:`~steprot.loop.reference.Reference`.

A :class:`Script` is a sequence of small frozen segments:

- :class:`Walk` — ``duration`` [s] at ``velocity = (forward, left)`` [m/s] in the robot's
  current heading frame, the heading turning at ``turn_rate`` [rad/s] meanwhile;
- :class:`Turn` — the heading turned by ``angle`` [rad] (left positive) at ``rate``, in place
  or while walking at ``velocity``; it ends once the feet face the new heading (within 3°,
  reached), or when, the reference there, they have come no closer for 2 s (not reached);
- :class:`GoTo` — walk to ``target`` [m, world frame] at ``speed``, facing the direction of
  travel, until the CoM is within ``tolerance``; more than 45° off that direction (at a
  corner) the robot turns on the spot, speeding up as its feet come round, and it slows
  down over the last half metre;
- :class:`Stand` — come to rest and stand for ``duration`` [s] (on both feet, for a full
  robot).

The script keeps a *reference heading*: the robot's heading when the script starts, turned
by the segments (a goto sets it to its direction of travel). Velocities of walk and turn
segments are in that frame. After its last segment the script stands. As it runs, it
records each segment's start and end, and whether it was reached (:meth:`Script.report`).

In files the segments are the TOML array of tables ``[[script]]`` (a scenario's, or a file of
its own, :func:`load_script`), angles in degrees::

    [[script]]
    duration = 4.0
    velocity = [0.3, 0.0]        # forward, left [m/s]
    turn_rate_deg = 0.0          # optional [deg/s]
    [[script]]
    turn_deg = 90.0              # left positive; optional turn_rate_deg, velocity
    [[script]]
    goto = [2.0, 2.0]            # world frame [m]; optional speed [m/s], tolerance [m]
    [[script]]
    stand = 2.0                  # [s]
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from steprot.errors import ConfigError
from steprot.loop.reference import Reference, ReferenceCommand

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

DEFAULT_TURN_RATE = math.radians(15.0) / 0.8
"""Heading rate of a turn when none is given [rad/s]: Δθ/2 per 0.8 s step at Δθ = 30°."""
_FACING = math.radians(3.0)  # [rad] a turn ends once the feet face its heading this closely
_TURN_GRACE = 2.0  # [s] ... or once the feet have come no closer to it for this long
_GOTO_TURN = math.radians(45.0)  # [rad] a goto this far off its direction turns on the spot
_GOTO_AIM = 0.3  # [m] a goto aims the feet at its target until this close
REST = 2.0
"""Time the robot stands after the last segment before the script is finished [s]."""


def _finite(owner: str, name: str, value: float, *, positive: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (positive and value <= 0.0):
        raise ConfigError(
            f"{owner}.{name} = {value!r} is invalid: it must be a finite number"
            + (" > 0" if positive else ""),
            field=name,
            value=value,
        )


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


@dataclass(frozen=True)
class SegmentReport:
    """How one segment went.

    Attributes:
        index: Its position in the script (0 first).
        kind: ``"walk"``, ``"turn"``, ``"goto"`` or ``"stand"``.
        start_s: When it started [s]; ``None`` if the walk ended before it.
        end_s: When it ended [s]; ``None`` if it had not when the walk ended.
        reached: A goto within its tolerance; another segment completed.
        final_position: (x, y) CoM when it ended (or at the walk's end) [m].
        final_heading_deg: The robot's heading then, in (-180°, 180°] [deg].
    """

    index: int
    kind: str
    start_s: float | None
    end_s: float | None
    reached: bool
    final_position: tuple[float, float] | None
    final_heading_deg: float | None

    def to_json(self) -> dict[str, Any]:
        """The ``script`` entry of ``steprot walk --json``."""
        return {
            "index": self.index,
            "kind": self.kind,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "reached": self.reached,
            "final_position": None if self.final_position is None else list(self.final_position),
            "final_heading_deg": self.final_heading_deg,
        }


class Script(Reference):
    """Segments run in order (module docstring).

    Args:
        segments: The segments.

    Raises:
        ConfigError: No segment, or one that is not a segment.
    """

    def __init__(self, segments: Sequence[Segment]):
        self.segments = tuple(segments)
        if not self.segments:
            raise ConfigError("a script needs at least one segment", field="script")
        for k, seg in enumerate(self.segments):
            if not isinstance(seg, Walk | Turn | GoTo | Stand):
                raise ConfigError(
                    f"script segment {k} is {seg!r}, not a Walk, Turn, GoTo or Stand",
                    field=f"script[{k}]",
                )
        self.reset()

    def reset(self) -> None:
        """Back to the first segment (a new walk)."""
        self._index = 0
        self._start: float | None = None
        self._heading: float | None = None  # the reference heading [rad]
        self._turn_from = 0.0
        self._turned_at: float | None = None
        self._aimed = False
        self._last: tuple[float, np.ndarray, float] = (0.0, np.zeros(2), 0.0)
        self._ends: list[tuple[float, tuple[float, float], float, bool]] = []
        self._starts: list[float] = []

    @property
    def done(self) -> bool:
        """Whether every segment has ended."""
        return self._index >= len(self.segments)

    @property
    def finished(self) -> bool:
        """Whether every segment has ended and the robot has then stood for :data:`REST`."""
        return self.done and self._last[0] - self._ends[-1][0] >= REST - 1e-9

    def velocity(self, time_s: float, p_world_com: np.ndarray, heading: float) -> np.ndarray:
        """The command's velocity (see :meth:`command`) [m/s]."""
        return self.command(time_s, p_world_com, heading).velocity

    def command(self, time_s: float, p_world_com: np.ndarray, heading: float) -> ReferenceCommand:
        """The current segment's command; a segment that is over hands over to the next."""
        com = np.asarray(p_world_com, dtype=float)
        self._last = (time_s, com.copy(), heading)
        if self._heading is None:
            self._heading = heading
        while not self.done:
            if self._start is None:
                self._begin(time_s)
            done, reached, command = self._step(self.segments[self._index], time_s, com, heading)
            if not done:
                return command
            self._ends.append((time_s, (float(com[0]), float(com[1])), heading, reached))
            self._index += 1
            self._start = None
        return ReferenceCommand(np.zeros(2), None, True)

    def _begin(self, time_s: float) -> None:
        self._start = time_s
        self._starts.append(time_s)
        self._turn_from = float(self._heading or 0.0)
        self._turned_at = None
        self._closest = math.inf
        self._aimed = False

    def _frame(self, velocity: tuple[float, float]) -> np.ndarray:
        psi = float(self._heading or 0.0)
        c, s = math.cos(psi), math.sin(psi)
        return np.array([c * velocity[0] - s * velocity[1], s * velocity[0] + c * velocity[1]])

    def _step(
        self, seg: Segment, time_s: float, com: np.ndarray, heading: float
    ) -> tuple[bool, bool, ReferenceCommand]:
        """``(ended, reached, command)`` of a segment at ``time_s``."""
        elapsed = time_s - float(self._start or 0.0)
        if isinstance(seg, Stand):
            return elapsed >= seg.duration - 1e-9, True, ReferenceCommand(np.zeros(2), None, True)
        if isinstance(seg, Walk):
            self._heading = self._turn_from + seg.turn_rate * elapsed
            done = elapsed >= seg.duration - 1e-9
            # The feet face the reference heading, whichever way the velocity goes.
            return done, True, ReferenceCommand(self._frame(seg.velocity), self._heading)
        if isinstance(seg, Turn):
            turned = min(abs(seg.angle), seg.rate * elapsed)
            self._heading = self._turn_from + math.copysign(turned, seg.angle)
            error = abs(math.remainder(heading - self._heading, math.tau))
            if turned >= abs(seg.angle):  # the reference is there: is the robot coming?
                if self._turned_at is None or error < self._closest - math.radians(1.0):
                    self._turned_at, self._closest = time_s, error
            facing = error <= _FACING
            late = self._turned_at is not None and time_s - self._turned_at >= _TURN_GRACE
            done = self._turned_at is not None and (facing or late)
            command = ReferenceCommand(self._frame(seg.velocity), float(self._heading))
            return done, done and facing, command
        to_go = np.asarray(seg.target) - com
        distance = float(np.hypot(to_go[0], to_go[1]))
        if distance <= seg.tolerance:
            return True, True, ReferenceCommand(np.zeros(2))
        direction = math.atan2(to_go[1], to_go[0])
        if distance > _GOTO_AIM or not self._aimed:
            self._heading, self._aimed = direction, True
        aim = direction if self._heading is None else self._heading
        off = math.remainder(aim - heading, math.tau)
        # Facing away (a corner), turn towards it on the spot first, then speed up as the
        # feet come round, so as not to swing wide; slow down over the last half metre so
        # as to stop near the target, not past it. Close to it, the CoM's sway swings the
        # direction: the feet keep the last aim.
        turned = max(0.0, math.cos(off) - math.cos(_GOTO_TURN)) / (1.0 - math.cos(_GOTO_TURN))
        speed = seg.speed * min(1.0, max(0.3, distance / 0.5)) * turned
        return False, False, ReferenceCommand(speed * to_go / distance, aim)

    def report(self) -> list[SegmentReport]:
        """Each segment: when it ran, whether it was reached, where the robot was then."""
        out = []
        time_s, com, heading = self._last
        for k, seg in enumerate(self.segments):
            start = self._starts[k] if k < len(self._starts) else None
            if k < len(self._ends):
                end, position, yaw, reached = self._ends[k]
                out.append(
                    SegmentReport(k, seg.kind, start, end, reached, position, _degrees_of(yaw))
                )
            elif start is not None:  # running when the walk ended
                position = (float(com[0]), float(com[1]))
                out.append(
                    SegmentReport(k, seg.kind, start, None, False, position, _degrees_of(heading))
                )
            else:
                out.append(SegmentReport(k, seg.kind, None, None, False, None, None))
        return out

    def expected_duration(self, start: Sequence[float] = (0.0, 0.0), heading: float = 0.0) -> float:
        """A walk long enough for the script [s], with margins.

        The timed segments, and the gotos at their speed from where the previous segments
        should leave the robot.
        """
        position, psi, total = np.asarray(start, dtype=float), heading, 0.0
        for seg in self.segments:
            if isinstance(seg, Walk | Stand):
                total += seg.duration + (1.5 if isinstance(seg, Stand) else 0.0)
                if isinstance(seg, Walk):
                    c, s = math.cos(psi), math.sin(psi)
                    u, v = seg.velocity
                    position = position + seg.duration * np.array([c * u - s * v, s * u + c * v])
                    psi += seg.turn_rate * seg.duration
            elif isinstance(seg, Turn):
                total += abs(seg.angle) / min(seg.rate, DEFAULT_TURN_RATE) + _TURN_GRACE
                psi += seg.angle
            else:
                distance = float(np.hypot(*(np.asarray(seg.target) - position)))
                total += 2.0 * distance / seg.speed + 4.0
                position = np.asarray(seg.target, dtype=float)
        return total + REST + 1.0


def _degrees_of(yaw: float) -> float:
    return -math.degrees(math.remainder(-yaw, math.tau))  # (-180, 180]


_KINDS = {"duration": "walk", "turn_deg": "turn", "goto": "goto", "stand": "stand"}
_KEYS = {
    "walk": {"duration", "velocity", "turn_rate_deg"},
    "turn": {"turn_deg", "turn_rate_deg", "velocity"},
    "goto": {"goto", "speed", "tolerance"},
    "stand": {"stand"},
}


def script_from_tables(tables: Sequence[Mapping[str, Any]], *, source: str = "script") -> Script:
    """A :class:`Script` from ``[[script]]`` tables (angles in degrees).

    Raises:
        ConfigError: One line naming the segment (``script[k]``) and the key: a segment that
            is none of the kinds or mixes two, an unknown key, a non-positive duration, rate,
            speed or tolerance, a NaN or infinite value.
    """
    if isinstance(tables, Mapping) or not isinstance(tables, Sequence) or not tables:
        raise ConfigError(
            f"{source}: expected a non-empty array of tables [[script]]", field="script"
        )
    return Script([_segment(k, t, source) for k, t in enumerate(tables)])


def _segment(k: int, table: Any, source: str) -> Segment:
    where = f"{source}[{k}]"
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where} = {table!r} is invalid: expected a table", field=where)
    kinds = sorted({_KINDS[key] for key in table if key in _KINDS})
    if len(kinds) != 1:
        raise ConfigError(
            f"{where} must be one segment of: duration (walk), turn_deg, goto, stand; "
            + (f"it mixes {' and '.join(kinds)}" if kinds else f"it has {sorted(table)}"),
            field=where,
        )
    kind = kinds[0]
    unknown = sorted(set(table) - _KEYS[kind])
    if unknown:
        raise ConfigError(
            f"{where}.{unknown[0]} is unknown in a {kind} segment; valid: "
            f"{', '.join(sorted(_KEYS[kind]))}",
            field=f"{where}.{unknown[0]}",
        )
    values = dict(table)
    try:
        return _make(kind, values)
    except ConfigError as e:
        key = {
            "duration": "stand" if kind == "stand" else "duration",
            "rate": "turn_rate_deg",
            "turn_rate": "turn_rate_deg",
            "angle": "turn_deg",
            "target": "goto",
        }.get(e.field or "", e.field or "")
        raise ConfigError(f"{where}.{key}: {e}", field=f"{where}.{key}", value=e.value) from e


def _degrees(values: dict[str, Any], key: str) -> float | None:
    value = values.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key} = {value!r} is invalid: expected a number", field=key)
    return math.radians(value)


def _make(kind: str, v: dict[str, Any]) -> Segment:
    rate = _degrees(v, "turn_rate_deg")
    if kind == "walk":
        return Walk(v["duration"], v.get("velocity", (0.3, 0.0)), rate or 0.0)
    if kind == "turn":
        angle = _degrees(v, "turn_deg")
        assert angle is not None
        return Turn(
            angle, DEFAULT_TURN_RATE if rate is None else rate, v.get("velocity", (0.0, 0.0))
        )
    if kind == "goto":
        return GoTo(v["goto"], v.get("speed", 0.3), v.get("tolerance", 0.15))
    return Stand(v["stand"])


def load_script(path: str | Path) -> Script:
    """A script from a TOML file of ``[[script]]`` tables.

    Raises:
        ConfigError: Missing file, invalid TOML, no ``[[script]]``, or a bad segment.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"script file {p} does not exist", field="script", value=str(p))
    try:
        with p.open("rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p} is not valid TOML: {e}", field="script", value=str(p)) from e
    extra = sorted(set(data) - {"script"})
    if extra or "script" not in data:
        raise ConfigError(
            f"{p}: a script file holds [[script]] tables only"
            + (f"; found {extra[0]!r}" if extra else ""),
            field="script",
        )
    return script_from_tables(data["script"], source=f"{p}: script")
