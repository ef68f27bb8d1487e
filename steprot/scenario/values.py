"""Checking and converting the values of a scenario file, table by table.

Each table has a schema ``key -> check``; a check converts a TOML value or raises a
:class:`~steprot.errors.ConfigError` naming the key (``table.key``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

from steprot.errors import ConfigError
from steprot.geometry.region import StepRegion, step_region_from_mapping
from steprot.mpc.settings import Weights

PASSTHROUGH_TABLES: tuple[str, ...] = ("walk", "navigation", "script")
"""Tables kept raw in :attr:`Scenario.extras`; register a new one by adding its name
(``script`` is an array of tables, ``[[script]]``)."""

Check = Callable[[str, Any], Any]


def _fail(key: str, value: Any, expected: str) -> ConfigError:
    return ConfigError(f"{key} = {value!r} is invalid: expected {expected}", field=key, value=value)


def as_float(key: str, value: Any) -> float:
    """A finite number (TOML integer or float) as a float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _fail(key, value, "a finite number")
    return float(value)


def as_int(key: str, value: Any) -> int:
    """An integer (booleans rejected)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(key, value, "an integer")
    return value


def as_bool(key: str, value: Any) -> bool:
    """A boolean (``true`` / ``false``)."""
    if not isinstance(value, bool):
        raise _fail(key, value, "true or false")
    return value


def as_str(key: str, value: Any) -> str:
    """A string."""
    if not isinstance(value, str):
        raise _fail(key, value, "a string")
    return value


def as_pair(key: str, value: Any) -> tuple[float, float]:
    """A list of two finite numbers, as a tuple."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise _fail(key, value, "a list of two numbers")
    return as_float(key, value[0]), as_float(key, value[1])


def as_tables(key: str, value: Any) -> list[Mapping[str, Any]]:
    """A non-empty array of tables (``[[key]]``)."""
    if not isinstance(value, list) or not value or not all(isinstance(v, Mapping) for v in value):
        raise _fail(key, value, f"a non-empty array of tables [[{key}]]")
    return value


def list_of(check: Check) -> Check:
    """A check of a non-empty list without duplicates whose items pass ``check``."""

    def parse(key: str, value: Any) -> tuple[Any, ...]:
        if not isinstance(value, (list, tuple)) or not value:
            raise _fail(key, value, "a non-empty list")
        items = tuple(check(key, v) for v in value)
        if len(set(items)) != len(items):
            raise _fail(key, value, "a list without duplicates")
        return items

    return parse


def as_optional_float(key: str, value: Any) -> float | None:
    """A number, or ``false`` for ``None`` (TOML has no null)."""
    if value is False:
        return None
    return as_float(key, value)


def as_step_region(key: str, value: Any) -> StepRegion | str:
    """A stepping region: a file name (resolved by the loader) or an inline table."""
    if isinstance(value, StepRegion | str):
        return value
    if isinstance(value, Mapping):
        return step_region_from_mapping({"region": value}, source=key)
    raise _fail(key, value, "a step region file name or a table {vertices, yaw_range_deg}")


def as_table(key: str, value: Any) -> dict[str, Any]:
    """A table (TOML mapping), as a dict."""
    if not isinstance(value, Mapping):
        raise _fail(key, value, "a table")
    return dict(value)


def parse_table(
    path: str,
    data: Mapping[str, Any],
    schema: Mapping[str, Check],
) -> dict[str, Any]:
    """Check a table's keys against a schema and convert its values."""
    unknown = sorted(set(data) - set(schema))
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        kind = "key" if path else "key or table"
        raise ConfigError(
            f"unknown {kind} {key!r}; valid keys{' of [' + path + ']' if path else ''}: "
            f"{', '.join(sorted(schema))}",
            field=key,
            value=data[unknown[0]],
        )
    return {k: schema[k](f"{path}.{k}" if path else k, v) for k, v in data.items()}


def build_config(
    path: str,
    cls: Callable[..., Any],
    kwargs: dict[str, Any],
    renamed: Mapping[str, str] | None = None,
) -> Any:
    """Construct a config dataclass; its ConfigError is re-raised naming the file key."""
    try:
        return cls(**kwargs)
    except ConfigError as e:
        name = (renamed or {}).get(e.field or "", e.field or "")
        key = ".".join(part for part in (path, name) if part)
        message = str(e) if str(e).startswith(key) else f"{key}: {e}"  # named once
        raise ConfigError(message, field=key, value=e.value) from e


ROBOT_SCHEMA: dict[str, Check] = {
    "name": as_str,
    "com_height": as_float,
    "gravity": as_float,
    "foot_length": as_float,
    "foot_width": as_float,
    "stride_length": as_float,
    "stride_width": as_float,
    "foot_separation": as_float,
    "step_forward": as_float,
    "step_backward": as_float,
    "step_width": as_float,
    "capture_margin": as_float,
    "step_region": as_step_region,
}
MPC_SCHEMA: dict[str, Check] = {
    "sampling_time": as_float,
    "horizon": as_int,
    "samples_per_step": as_int,
    "free_steps": as_int,
    "method": as_str,
    "dtheta_deg": as_float,
    "iterations": as_int,
    "solver": as_str,
    "safety_distance": as_float,
    "fov_radius": as_float,
    "screening": as_optional_float,
    "diagnose": as_bool,
    "fallback": as_str,
    "fallback_distance": as_float,
    "last_resort": as_str,
    "step_lock": as_int,
    "step_retarget": as_optional_float,
    "step_retarget_yaw": as_optional_float,
    "cop_tightening": as_float,
    "cop_tightening_samples": as_int,
    "weights": as_table,
}
WEIGHTS_SCHEMA: dict[str, Check] = {f.name: as_float for f in dataclasses.fields(Weights)}
CROWD_SCHEMA: dict[str, Check] = {
    "size": as_int,
    "velocity_x": as_float,
    "velocity_y_std": as_float,
    "area_x": as_pair,
    "area_y": as_pair,
    "radius": as_float,
    "height": as_float,
    "count": as_int,
}
GRID_SCHEMA: dict[str, Check] = {
    "navigation": list_of(as_str),
    "methods": list_of(as_str),
    "dtheta_deg": list_of(as_float),
    "iterations": list_of(as_int),
}
TOP_SCHEMA: dict[str, Check] = {
    "name": as_str,
    "description": as_str,
    "seed": as_int,
    "duration": as_float,
    "reference_velocity": as_pair,
    "violation_tolerance": as_float,
    "robot": as_table,
    "mpc": as_table,
    "crowd": as_table,
    "grid": as_table,
    **{name: as_table for name in PASSTHROUGH_TABLES},
    "script": lambda key, value: as_tables(key, value),
}
