"""Configuration of the whole-body walk: the Talos robot profile and the ``[walk]`` table.

The reduced-model robot comes from ``robots/talos/profile.toml`` through the scenario
loader (:func:`steprot.scenario.load_robot_profile`), so the reduced and whole-body layers
read the same numbers. Whole-body settings come from a scenario's ``[walk]`` table
(handed over raw by the loader) on top of the :class:`WalkSettings` defaults; unknown keys
are rejected with their name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from steprot.errors import ConfigError
from steprot.mpc.settings import RobotParams
from steprot.scenario import load_robot_profile
from steprot.wholebody.settings import WalkSettings

TALOS_PROFILE = "talos"
_DEGREE_KEYS = {"step_yaw_tolerance_deg": "step_yaw_tolerance"}
"""Angles are given in degrees in files and converted here (radians inside)."""


def talos_robot() -> RobotParams:
    """The reduced-model Talos (``robots/talos/profile.toml``): real sole, h, spacing."""
    return RobotParams(**load_robot_profile(TALOS_PROFILE))


def walk_settings(table: Mapping[str, Any] | None = None) -> WalkSettings:
    """Whole-body settings from a scenario's ``[walk]`` table.

    Args:
        table: Raw ``[walk]`` table (``Scenario.walk``); ``None`` or empty for defaults.

    Returns:
        The validated settings.

    Raises:
        ConfigError: Unknown key (the valid keys are listed) or a bad value.
    """
    values = dict(table or {})
    valid = [k for k in WalkSettings.field_names() if k not in _DEGREE_KEYS.values()]
    valid += list(_DEGREE_KEYS)
    unknown = sorted(set(values) - set(valid))
    if unknown:
        raise ConfigError(f"unknown key(s) walk.{unknown[0]} in [walk]; valid keys: "
                          f"{', '.join(sorted(valid))}", field=f"walk.{unknown[0]}")
    for deg, rad in _DEGREE_KEYS.items():
        if deg in values:
            values[rad] = math.radians(float(values.pop(deg)))
    try:
        return WalkSettings(**values)
    except TypeError as e:  # pragma: no cover - keys are checked above
        raise ConfigError(f"bad [walk] table: {e}") from e
