"""A robot's measured envelope on disk: ``robots/<robot>/envelope.toml``, read and written.

``steprot envelope --write`` writes the file (:func:`envelope_text`) from the cells it
measured; the whole-body walk reads it (:func:`load_envelope`) to keep its references within
what the robot tracks. The file is one ``[envelope]`` table, angles in degrees::

    [envelope]
    shape = "polygon"            # star-shaped about the origin, in the heading frame
    model = "wholebody"          # what was measured
    robot_profile = "talos"
    directions_deg = [-135.0, -90.0, ...]   # from the heading, left positive, increasing
    reach_mps = [0.1, 0.05, ...]            # the largest tracked speed along each [m/s]
    turn_rate_dps = 20.0                    # the largest tracked turn rate [deg/s]

The navigated gait's (the walks that are not scripted) is ``robots/<robot>/
envelope_navigated.toml``, one ``[navigated]`` table of two speeds (:func:`load_navigated`,
:func:`navigated_text`)::

    [navigated]
    model = "wholebody"
    robot_profile = "talos"
    tracked_mps = 0.5       # every cell straight ahead up to it within tolerance [m/s]
    walked_mps = 1.0        # every cell up to it without a fall [m/s]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from steprot.config import read_toml
from steprot.errors import ConfigError
from steprot.loop.reference import Envelope

_KEYS = ("shape", "model", "robot_profile", "directions_deg", "reach_mps", "turn_rate_dps")
_NAVIGATED_KEYS = ("model", "robot_profile", "tracked_mps", "walked_mps")


@dataclass(frozen=True)
class NavigatedSpeeds:
    """What the navigated gait walks straight ahead, as measured.

    Attributes:
        tracked: The largest asked speed it tracks within tolerance [m/s].
        walked: The largest asked speed it walks without a fall [m/s], >= ``tracked``.
        source: Where it was read from, for a notice.
    """

    tracked: float
    walked: float
    source: str


def load_envelope(path: Path, *, source: str | None = None) -> Envelope:
    """The envelope a file holds.

    Args:
        path: The ``envelope.toml`` file.
        source: How the notice names the file (default: the path).

    Raises:
        ConfigError: The file is missing, not TOML, or not an ``[envelope]`` table of the
            keys above; the message names the file.
    """
    table = _table(
        path, "envelope", _KEYS, f"measure the envelope with `steprot envelope --write {path}`"
    )
    if table["shape"] != "polygon":
        raise ConfigError(
            f"{path} is malformed: shape = {table['shape']!r}; valid: 'polygon'",
            field="envelope",
            value=str(path),
        )
    try:
        directions = tuple(math.radians(_number(a)) for a in _list(table["directions_deg"]))
        reach = tuple(_number(r) for r in _list(table["reach_mps"]))
        return Envelope(
            directions,
            reach,
            turn_rate=math.radians(_number(table["turn_rate_dps"])),
            source=source or str(path),
        )
    except (ConfigError, TypeError, ValueError) as e:
        raise ConfigError(f"{path} is malformed: {e}", field="envelope", value=str(path)) from e


def load_navigated(path: Path, *, source: str | None = None) -> NavigatedSpeeds:
    """The navigated gait's speeds a file holds.

    Raises:
        ConfigError: The file is missing, not TOML, or not a ``[navigated]`` table of the
            keys above with ``0 < tracked_mps <= walked_mps``; the message names the file.
    """
    table = _table(
        path,
        "navigated",
        _NAVIGATED_KEYS,
        "measure it with `steprot envelope --gait navigated --write`",
    )
    try:
        tracked, walked = _number(table["tracked_mps"]), _number(table["walked_mps"])
    except TypeError as e:
        raise ConfigError(f"{path} is malformed: {e}", field="envelope", value=str(path)) from e
    if not 0.0 < tracked <= walked or not math.isfinite(walked):
        raise ConfigError(
            f"{path} is malformed: expected 0 < tracked_mps <= walked_mps, got {tracked} and "
            f"{walked}",
            field="envelope",
            value=str(path),
        )
    return NavigatedSpeeds(tracked, walked, source or str(path))


def _table(path: Path, name: str, keys: tuple[str, ...], how: str) -> Mapping[str, Any]:
    """The one table ``[name]`` of a file, with exactly ``keys``; ``how`` to make a missing one."""
    if not path.is_file():
        raise ConfigError(f"{path} is missing: {how}", field="envelope", value=str(path))
    data = read_toml(path, field="envelope")
    table = data.get(name)
    if set(data) != {name} or not isinstance(table, Mapping):
        raise ConfigError(
            f"{path} is malformed: expected exactly one [{name}] table, got "
            f"{', '.join(sorted(data)) or 'nothing'}",
            field="envelope",
            value=str(path),
        )
    unknown = sorted(set(table) - set(keys))
    missing = [k for k in keys if k not in table]
    if unknown or missing:
        what = f"unknown key {unknown[0]!r}" if unknown else f"no {missing[0]!r}"
        raise ConfigError(
            f"{path} is malformed: [{name}] has {what}; keys: {', '.join(keys)}",
            field="envelope",
            value=str(path),
        )
    return table


def _list(value: Any) -> list[Any]:
    if not isinstance(value, list):
        raise TypeError(f"expected a list of numbers, got {value!r}")
    return value


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"expected a number, got {value!r}")
    return float(value)


def envelope_text(envelope: Envelope, *, model: str, robot_profile: str, header: str) -> str:
    """The ``envelope.toml`` of an envelope (what :func:`load_envelope` reads back).

    Args:
        envelope: The measured envelope.
        model: ``"wholebody"`` or ``"reduced"``.
        robot_profile: The MPC's robot profile.
        header: Comment lines at the top (without ``#``), e.g. the command that wrote it.
    """
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    directions = ", ".join(f"{math.degrees(a):.1f}" for a in envelope.directions)
    reach = ", ".join(f"{r:.3f}" for r in envelope.reach)
    lines += [
        "[envelope]",
        'shape = "polygon"',
        f'model = "{model}"',
        f'robot_profile = "{robot_profile}"',
        f"directions_deg = [{directions}]",
        f"reach_mps = [{reach}]",
        f"turn_rate_dps = {math.degrees(envelope.turn_rate):.1f}",
    ]
    return "\n".join(lines) + "\n"


def navigated_text(
    tracked: float, walked: float, *, model: str, robot_profile: str, header: str
) -> str:
    """The ``envelope_navigated.toml`` of the navigated gait's speeds (:func:`load_navigated`)."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    lines += [
        "[navigated]",
        f'model = "{model}"',
        f'robot_profile = "{robot_profile}"',
        f"tracked_mps = {tracked:.3f}",
        f"walked_mps = {walked:.3f}",
    ]
    return "\n".join(lines) + "\n"
