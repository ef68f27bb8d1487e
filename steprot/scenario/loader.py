"""Finding and reading scenario files and robot profiles (the package's data folders)."""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from steprot.config import build, file_key, file_keys, load, parse_value, read_toml, unknown_key
from steprot.crowd import CrowdSpec
from steprot.errors import ConfigError
from steprot.geometry.region import load_step_region
from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.navigation import SamplingSettings
from steprot.resources import robots_dir, scenes_dir
from steprot.scenario.config import Grid, Scenario
from steprot.scenario.schema import MPC_SKIP, PASSTHROUGH_TABLES, SCALARS, scenario_schema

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

    Returns:
        The fields the profile sets, converted and checked (its step region read).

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
    data = read_toml(path)
    unknown = sorted(set(data) - {"robot"})
    if unknown or not isinstance(data.get("robot"), Mapping):
        raise ConfigError(
            f"{path}: a robot profile holds exactly one [robot] table",
            field="robot.profile",
            value=name,
        )
    try:
        values = robot_values(data["robot"], folder=path.parent)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}", field=e.field, value=e.value) from e
    values.setdefault("name", name)
    return values


def robot_values(table: Mapping[str, Any], *, folder: Path, key: str = "robot") -> dict[str, Any]:
    """The :class:`RobotParams` fields of a ``[robot]`` table, converted and checked.

    A ``step_region`` given as a file name is read from ``folder`` (absolute names too). A
    ``navigation`` sub-table holds settings of the sampling navigator (:func:`navigation_pairs`).

    Raises:
        ConfigError: An unknown key (the valid ones are listed) or a bad value, naming
            ``key.<field>``.
    """
    values = dict(table)
    valid = file_keys(RobotParams)
    for k, v in values.items():
        if k not in valid:
            raise unknown_key(key, k, valid, v)
    if isinstance(values.get("step_region"), str):
        values["step_region"] = load_step_region(folder / values["step_region"])
    navigation = values.pop("navigation", None)
    parsed = {k: parse_value(RobotParams, k, v, key=f"{key}.{k}") for k, v in values.items()}
    if navigation is not None:
        parsed["navigation"] = navigation_pairs(navigation, key=f"{key}.navigation")
    return parsed


def navigation_pairs(table: Any, *, key: str = "robot.navigation") -> tuple[tuple[str, Any], ...]:
    """A robot's ``[robot.navigation]`` table as :attr:`RobotParams.navigation` pairs.

    The keys are those of a scenario's ``[navigation]`` table but ``name`` (the navigator is
    the one the walk asks for); the values are checked as
    :class:`~steprot.navigation.SamplingSettings` checks them.

    Raises:
        ConfigError: Not a table, an unknown key (the valid ones are listed) or a bad
            value, naming ``key.<field>``.
    """
    settings = load(SamplingSettings, table, key=key)
    chosen = [f.name for f in dataclasses.fields(SamplingSettings) if file_key(f) in table]
    return tuple((name, getattr(settings, name)) for name in sorted(chosen))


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
    data = read_toml(path)
    try:
        return scenario_from_mapping(data, source=path, default_name=path.stem)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}", field=e.field, value=e.value) from e


def scenario_from_mapping(
    data: Mapping[str, Any], *, source: Path | None = None, default_name: str = "scenario"
) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML (or :meth:`Scenario.to_dict` output).

    Raises:
        ConfigError: Unknown key or bad value, naming the key.
    """
    schema = scenario_schema()
    for k, v in data.items():
        if k not in schema[""]:
            raise unknown_key("", k, schema[""], v)
    tables = {k: _table(k, data.get(k, {})) for k in ("robot", "mpc", "crowd", "grid")}
    for table in ("robot", "crowd"):  # the keys the scenario adds to the settings' own
        for k, v in tables[table].items():
            if k not in schema[table]:
                raise unknown_key(table, k, schema[table], v)

    robot_kw = dict(tables["robot"])
    profile = parse_value(
        Scenario, "robot_profile", robot_kw.pop("profile", "paper"), key="robot.profile"
    )
    folder = source.parent if source is not None else Path.cwd()
    robot_kw = robot_values(robot_kw, folder=folder)
    robot = build(RobotParams, {**load_robot_profile(profile), **robot_kw}, key="robot")
    mpc = load(MPCSettings, tables["mpc"], key="mpc", skip=MPC_SKIP, extra={"robot": robot})

    crowd_kw = dict(tables["crowd"])
    count = parse_value(Scenario, "crowd_count", crowd_kw.pop("count", 25), key="crowd.count")
    crowd = load(CrowdSpec, crowd_kw, key="crowd")

    # Without [grid] (or for a key it omits) the campaign runs the single point of [mpc].
    grid = load(
        Grid,
        tables["grid"],
        key="grid",
        base=Grid(
            methods=(mpc.method,),
            dtheta_deg=(float(tables["mpc"].get("dtheta_deg", 30.0)),),
            iterations=(mpc.iterations,),
        ),
    )

    scalars = {k: parse_value(Scenario, k, data[k], key=k) for k in SCALARS if k in data}
    scalars.setdefault("name", default_name)
    extras = {k: copy.deepcopy(data[k]) for k in PASSTHROUGH_TABLES if k in data}
    for k in ("walk", "navigation", "disturbances", "model_error", "sensing"):
        if k in extras:
            _table(k, extras[k])
    if "script" in extras and not (
        isinstance(extras["script"], list)
        and extras["script"]
        and all(isinstance(t, Mapping) for t in extras["script"])
    ):
        raise ConfigError(
            f"script = {extras['script']!r} is invalid: expected a non-empty array of tables "
            "[[script]]",
            field="script",
            value=extras["script"],
        )
    if crowd.layout != "ahead" and not any(
        isinstance(t, Mapping) and "goto" in t for t in extras.get("script", ())
    ):
        raise ConfigError(
            f"crowd.layout = {crowd.layout!r} is a goal-directed layout: the robot needs its "
            f"goal, a [[script]] goto = [{crowd.placement.goal_distance:g}, 0.0] "
            f"(placement.goal_distance ahead)",
            field="crowd.layout",
            value=crowd.layout,
        )
    return build(
        Scenario,
        {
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


def _table(key: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(
            f"{key} = {value!r} is invalid: expected a table [{key}]", field=key, value=value
        )
    return value
