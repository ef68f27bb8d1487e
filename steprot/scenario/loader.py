"""Finding and reading scenario files and robot profiles (the package's data folders)."""

from __future__ import annotations

import copy
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from steprot.crowd import CrowdSpec
from steprot.errors import ConfigError
from steprot.geometry.region import load_step_region
from steprot.mpc.settings import MPCSettings, RobotParams, Weights
from steprot.resources import robots_dir, scenes_dir
from steprot.scenario.config import Grid, Scenario
from steprot.scenario.values import (
    CROWD_SCHEMA,
    GRID_SCHEMA,
    MPC_SCHEMA,
    PASSTHROUGH_TABLES,
    ROBOT_SCHEMA,
    TOP_SCHEMA,
    WEIGHTS_SCHEMA,
    as_str,
    build_config,
    parse_table,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SCENES_DIR = scenes_dir()
ROBOTS_DIR = robots_dir()


def available_scenarios() -> tuple[str, ...]:
    """Names of the scenarios in scenes/ (file stems)."""
    return tuple(sorted(p.stem for p in SCENES_DIR.glob("*.toml")))


def robot_profiles() -> tuple[str, ...]:
    """Names of the robot profiles: ``paper`` (Table I) and every robots/<name>/profile.toml."""
    return ("paper", *sorted(p.parent.name for p in ROBOTS_DIR.glob("*/profile.toml")))


def load_robot_profile(name: str) -> dict[str, Any]:
    """The RobotParams fields of a profile (``paper``: none, i.e. the Table I defaults).

    Raises:
        ConfigError: Unknown profile (the valid ones are listed) or a bad profile file.
    """
    if name == "paper":
        return {"name": "paper"}
    path = ROBOTS_DIR / name / "profile.toml"
    if not path.is_file():
        raise ConfigError(
            f"robot.profile = {name!r} is unknown; valid profiles: {', '.join(robot_profiles())}",
            field="robot.profile",
            value=name,
        )
    data = _read_toml(path)
    unknown = sorted(set(data) - {"robot"})
    if unknown or not isinstance(data.get("robot"), Mapping):
        raise ConfigError(
            f"{path}: a robot profile holds exactly one [robot] table",
            field="robot.profile",
            value=name,
        )
    values = parse_table("robot", data["robot"], ROBOT_SCHEMA)
    values.setdefault("name", name)
    return _resolve_region(values, path.parent)


def _resolve_region(values: dict[str, Any], folder: Path) -> dict[str, Any]:
    """A ``step_region`` given as a file name, read from ``folder`` (absolute names too)."""
    region = values.get("step_region")
    if isinstance(region, str):
        values["step_region"] = load_step_region(folder / region)
    return values


def resolve_scenario_path(scenario: str | Path) -> Path:
    """The file of a scenario given by name (``scenario_b``) or path.

    Raises:
        ConfigError: No such file; the available scenario names are listed.
    """
    text = str(scenario)
    is_path = isinstance(scenario, Path) or text.endswith(".toml") or "/" in text
    path = Path(text) if is_path else SCENES_DIR / f"{text}.toml"
    if not path.is_file():
        raise ConfigError(
            f"scenario {text!r} not found ({path}); give a path to a .toml file or one of: "
            f"{', '.join(available_scenarios()) or '(none in ' + str(SCENES_DIR) + ')'}",
            field="scenario",
            value=text,
        )
    return path


def load_scenario(scenario: str | Path) -> Scenario:
    """Load a scenario by name or path into a validated :class:`Scenario`.

    Raises:
        ConfigError: Missing file, TOML syntax error, unknown key or bad value.
    """
    path = resolve_scenario_path(scenario)
    data = _read_toml(path)
    try:
        return scenario_from_mapping(data, source=path, default_name=path.stem)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}", field=e.field, value=e.value) from e


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path} is not valid TOML: {e}", field=None, value=str(path)) from e


def scenario_from_mapping(
    data: Mapping[str, Any], *, source: Path | None = None, default_name: str = "scenario"
) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML (or :meth:`Scenario.to_dict` output).

    Raises:
        ConfigError: Unknown key or bad value, naming the key.
    """
    top = parse_table("", data, TOP_SCHEMA)
    robot_kw = parse_table("robot", top.get("robot", {}), {"profile": as_str, **ROBOT_SCHEMA})
    robot_kw = _resolve_region(robot_kw, source.parent if source is not None else Path.cwd())
    profile = robot_kw.pop("profile", "paper")
    robot = build_config("robot", RobotParams, {**load_robot_profile(profile), **robot_kw})

    mpc_kw = parse_table("mpc", top.get("mpc", {}), MPC_SCHEMA)
    weights = build_config(
        "mpc.weights",
        Weights,
        parse_table("mpc.weights", mpc_kw.pop("weights", {}), WEIGHTS_SCHEMA),
    )
    dtheta_deg = mpc_kw.pop("dtheta_deg", 30.0)
    mpc_kw["dtheta"] = math.radians(dtheta_deg)
    mpc = build_config(
        "mpc",
        MPCSettings,
        {**mpc_kw, "robot": robot, "weights": weights},
        renamed={"dtheta": "dtheta_deg"},
    )

    crowd_kw = parse_table("crowd", top.get("crowd", {}), CROWD_SCHEMA)
    count = crowd_kw.pop("count", 25)
    crowd = build_config("crowd", CrowdSpec, crowd_kw)

    # Without [grid] (or for a key it omits) the campaign runs the single point of [mpc].
    grid_kw = {
        "methods": (mpc.method,),
        "dtheta_deg": (dtheta_deg,),
        "iterations": (mpc.iterations,),
        **parse_table("grid", top.get("grid", {}), GRID_SCHEMA),
    }
    grid = build_config("grid", Grid, grid_kw)

    scalars: dict[str, Any] = {
        k: top[k]
        for k in ("seed", "duration", "reference_velocity", "violation_tolerance", "description")
        if k in top
    }
    extras = {k: copy.deepcopy(top[k]) for k in PASSTHROUGH_TABLES if k in top}
    return build_config(
        "",
        Scenario,
        {
            "name": top.get("name", default_name),
            **scalars,
            "mpc": mpc,
            "crowd": crowd,
            "crowd_count": count,
            "grid": grid,
            "robot_profile": profile,
            "extras": extras,
            "source": source,
        },
    )
