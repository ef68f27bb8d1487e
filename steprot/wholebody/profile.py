"""Configuration of the whole-body walk: the Talos robot profile and the ``[walk]`` table.

The reduced-model robot comes from ``robots/talos/profile.toml`` through the scenario
loader (:func:`steprot.scenario.load_robot_profile`), so the reduced and whole-body layers
read the same numbers. On top of it ``robots/talos/wholebody.toml`` gives what the
whole-body walk needs and the loader cannot read from a profile yet: the effective sole,
the step box (``[robot]``, RobotParams fields) and the step lock (``[mpc]``, MPCSettings
fields). Whole-body settings come from a scenario's ``[walk]`` table (handed over raw by
the loader) on top of the :class:`WalkSettings` defaults; unknown keys are rejected with
their name.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import tomllib

from steprot.errors import ConfigError
from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.scenario import load_robot_profile
from steprot.wholebody.settings import WalkSettings

TALOS_PROFILE = "talos"
WHOLEBODY_FILE = Path(__file__).resolve().parents[2] / "robots" / TALOS_PROFILE / "wholebody.toml"
"""Whole-body MPC overrides of the Talos profile (``[robot]``, ``[mpc]``)."""
_DEGREE_KEYS = {"step_yaw_tolerance_deg": "step_yaw_tolerance"}
"""Angles are given in degrees in files and converted here (radians inside)."""


def _overrides(path: Path = WHOLEBODY_FILE) -> dict[str, dict[str, Any]]:
    """The ``[robot]`` and ``[mpc]`` tables of ``wholebody.toml``, keys checked."""
    if not path.is_file():
        return {"robot": {}, "mpc": {}}
    with path.open("rb") as f:
        data = tomllib.load(f)
    valid = {"robot": {f.name for f in dataclasses.fields(RobotParams)},
             "mpc": {f.name for f in dataclasses.fields(MPCSettings)} - {"robot", "weights"}}
    out: dict[str, dict[str, Any]] = {}
    tables = sorted(set(data) - set(valid))
    if tables:
        raise ConfigError(f"{path}: unknown table [{tables[0]}]; valid: [robot], [mpc]",
                          field=tables[0])
    for table, names in valid.items():
        values = dict(data.get(table, {}))
        unknown = sorted(set(values) - names)
        if unknown:
            raise ConfigError(f"{path}: unknown key {table}.{unknown[0]}; valid keys: "
                              f"{', '.join(sorted(names))}", field=f"{table}.{unknown[0]}")
        out[table] = values
    return out


def talos_robot() -> RobotParams:
    """The reduced-model Talos of the whole-body walk.

    ``robots/talos/profile.toml`` (real sole, h, spacing) with the ``[robot]`` overrides of
    ``robots/talos/wholebody.toml`` (effective sole, step box).
    """
    return RobotParams(**{**load_robot_profile(TALOS_PROFILE), **_overrides()["robot"]})


def talos_mpc(base: MPCSettings | None = None) -> MPCSettings:
    """``base`` (default: the paper's settings) with the Talos robot and ``[mpc]`` overrides."""
    return dataclasses.replace(base or MPCSettings(), robot=talos_robot(),
                               **_overrides()["mpc"])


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
