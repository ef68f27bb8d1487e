"""The MPC settings of a robot's whole-body walk: its robot profile and its overrides.

The reduced-model robot comes from ``robots/<robot>/profile.toml`` through the scenario
loader (:func:`steprot.scenario.load_robot_profile`), so the reduced and whole-body layers
read the same numbers: the real sole, h, the spacing, the CoM box and the step box. On top
of it ``robots/<robot>/wholebody.toml`` gives what only the whole-body walk uses: the
effective sole (``[robot]``; the reduced model keeps the real one), MPCSettings fields such
as the step lock (``[mpc]``, which a robot profile cannot hold), what a scripted walk
changes on top (``[script]``, e.g. its step duration), the robot's walking speed
(``[reference]``), the sensors' noise (``[sensors]``), the waist's counter-rotation
(``[counter_yaw]``, :mod:`steprot.plants.wholebody.counter_yaw`) and the tracking settings
that differ from the defaults for this robot (``[tracking]``, under a scenario's
``[walk.tracking]``). ``robots/<robot>/envelope.toml``
and ``envelope_navigated.toml`` are what its two gaits were measured to walk
(``steprot envelope --write``), and the limits of its references. The whole-body
settings themselves come from a scenario's ``[walk]`` table
(:func:`steprot.plants.wholebody.settings.walk_settings`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from steprot.config import build, check, load, read_toml, setting
from steprot.errors import ConfigError
from steprot.loop import Envelope, ReferenceLimits
from steprot.loop.envelope_file import load_envelope, load_navigated
from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.plants.wholebody.counter_yaw import CounterYawSettings
from steprot.plants.wholebody.settings import TrackingSettings
from steprot.resources import DEFAULT_ROBOT, robot_dir
from steprot.scenario import load_robot_profile, robot_values

WHOLEBODY_NAME = "wholebody.toml"
"""A robot's whole-body MPC overrides (``[robot]``, ``[mpc]``, ``[script]``), its walking
speed (``[reference]``) and its sensors' noise (``[sensors]``)."""
ENVELOPE_NAME = "envelope.toml"
"""What a robot's whole body tracks, measured and written by ``steprot envelope --write``."""
NAVIGATED_NAME = "envelope_navigated.toml"
"""What its navigated gait walks straight ahead (``steprot envelope --gait navigated
--write``)."""
_REFERENCE_KEYS = ("speed",)
_TABLES = ("robot", "mpc", "script", "reference", "sensors", "counter_yaw", "tracking")
_MPC_SKIP = ("robot", "weights")
""":class:`MPCSettings` fields that ``wholebody.toml``'s ``[mpc]`` and a scenario's
``[walk.mpc]`` do not hold (the objective weights stay the scenario's)."""


def wholebody_file(robot: str = DEFAULT_ROBOT) -> Path:
    """``robots/<robot>/wholebody.toml``."""
    return robot_dir(robot) / WHOLEBODY_NAME


def envelope_file(robot: str = DEFAULT_ROBOT) -> Path:
    """``robots/<robot>/envelope.toml``."""
    return robot_dir(robot) / ENVELOPE_NAME


def navigated_file(robot: str = DEFAULT_ROBOT) -> Path:
    """``robots/<robot>/envelope_navigated.toml``."""
    return robot_dir(robot) / NAVIGATED_NAME


def _measured_file(robot: str, name: str, path: Path | None) -> tuple[Path, str]:
    """A generated file of the robot (or ``path`` instead) and how a notice names it."""
    default = robot_dir(robot) / name
    if path is None or path == default:
        return default, f"robots/{robot}/{name}"
    return path, str(path)


def _tables(path: Path) -> dict[str, Mapping[str, Any]]:
    """The tables of a ``wholebody.toml`` (raw; a missing table empty).

    Raises:
        ConfigError: The file is missing (a walkable robot folder has one), or holds an
            unknown table.
    """
    if not path.is_file():
        raise ConfigError(
            f"{path} is missing: a robot the whole body walks has one (docs/robots.md)",
            field="robot",
        )
    data = read_toml(path)
    tables = sorted(set(data) - set(_TABLES))
    if tables:
        raise ConfigError(
            f"{path}: unknown table [{tables[0]}]; valid: "
            + ", ".join(f"[{name}]" for name in _TABLES),
            field=tables[0],
        )
    out = {name: data.get(name, {}) for name in _TABLES}
    for name, table in out.items():
        if not isinstance(table, Mapping):
            raise ConfigError(
                f"{path}: {name} = {table!r} is invalid: expected a table [{name}]", field=name
            )
    stale = sorted(set(out["reference"]) - set(_REFERENCE_KEYS))
    if stale:
        raise ConfigError(
            f"{path}: reference.{stale[0]} is not a key: [reference] holds only speed; a walk's "
            f"limits are measured, in {ENVELOPE_NAME} (scripted walks) and {NAVIGATED_NAME} "
            "(the others; `steprot envelope --gait navigated --write`)",
            field=f"reference.{stale[0]}",
        )
    return out


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the robot's sensors (``wholebody.toml`` ``[sensors]``).

    White Gaussian noise, drawn at each IK step by the kinematic estimator
    (:mod:`steprot.plants.wholebody.estimator`).

    Attributes:
        imu_orientation_rad: On each axis of the IMU's orientation (a small rotation) [rad].
        gyro_radps: On each axis of the gyro's angular rate [rad/s].
        encoder_rad: On each joint encoder's angle [rad].
        encoder_velocity_radps: On each joint velocity [rad/s].
    """

    imu_orientation_rad: float = setting(0.0, unit="rad", low=0.0)
    gyro_radps: float = setting(0.0, unit="rad/s", low=0.0)
    encoder_rad: float = setting(0.0, unit="rad", low=0.0)
    encoder_velocity_radps: float = setting(0.0, unit="rad/s", low=0.0)

    def __post_init__(self) -> None:
        check(self)

    @property
    def any(self) -> bool:
        """Whether any sensor is noisy."""
        return any(v > 0.0 for v in dataclasses.astuple(self))


T = TypeVar("T")


def sensor_noise(robot: str = DEFAULT_ROBOT, path: Path | None = None) -> SensorNoise:
    """The ``[sensors]`` table of the robot's ``wholebody.toml`` (none: noise-free sensors).

    Args:
        robot: The robot folder.
        path: Another whole-body file to read instead.

    Raises:
        ConfigError: An unknown key or a bad value, naming the file.
    """
    return _table(SensorNoise, "sensors", robot, path)


def counter_yaw_settings(
    robot: str = DEFAULT_ROBOT, path: Path | None = None
) -> CounterYawSettings:
    """The ``[counter_yaw]`` table of the robot's ``wholebody.toml`` (none: off).

    Args:
        robot: The robot folder.
        path: Another whole-body file to read instead.

    Raises:
        ConfigError: An unknown key or a bad value, naming the file.
    """
    return _table(CounterYawSettings, "counter_yaw", robot, path)


def tracking_settings(robot: str = DEFAULT_ROBOT, path: Path | None = None) -> TrackingSettings:
    """The robot's tracking settings: its ``wholebody.toml`` ``[tracking]`` over the defaults.

    A scenario's ``[walk.tracking]`` replaces them key by key
    (:func:`steprot.plants.wholebody.settings.walk_settings`).

    Args:
        robot: The robot folder.
        path: Another whole-body file to read instead.

    Raises:
        ConfigError: An unknown key or a bad value, naming the file.
    """
    return _table(TrackingSettings, "tracking", robot, path)


def _table(cls: type[T], key: str, robot: str, path: Path | None) -> T:
    """The ``[key]`` table of the robot's whole-body file (or ``path``) as ``cls``.

    Its errors name the file.
    """
    path = wholebody_file(robot) if path is None else path
    try:
        return load(cls, _tables(path)[key], key=key)
    except ConfigError as e:
        raise _in_file(path, e) from e


def _in_file(path: Path, e: ConfigError) -> ConfigError:
    text = str(e) if str(e).startswith(str(path)) else f"{path}: {e}"
    return ConfigError(text, field=e.field, value=e.value)


def walk_robot(base: RobotParams | None = None, *, robot: str = DEFAULT_ROBOT) -> RobotParams:
    """The reduced-model robot of a robot's whole-body walk.

    Args:
        base: That robot loaded from a scenario (``[robot] profile = "<robot>"`` plus the
            scenario's own overrides); ``None`` loads ``robots/<robot>/profile.toml``.
        robot: The robot folder.

    Returns:
        ``base`` with the ``[robot]`` overrides of ``robots/<robot>/wholebody.toml``
        (effective sole).
    """
    if base is None:
        base = RobotParams(**load_robot_profile(robot))
    path = wholebody_file(robot)
    try:
        values = robot_values(_tables(path)["robot"], folder=path.parent)
        return build(RobotParams, values, key="robot", base=base)
    except ConfigError as e:
        raise _in_file(path, e) from e


def walk_mpc(
    base: MPCSettings | None = None,
    walk_table: Mapping[str, Any] | None = None,
    *,
    robot: str = DEFAULT_ROBOT,
) -> MPCSettings:
    """``base`` (default: the paper's settings) for the whole-body walk of ``robot``.

    The MPC's robot is the robot's profile with the whole-body overrides
    (:func:`walk_robot`). A ``base`` whose robot is already that profile (a scenario with
    ``[robot] profile = "<robot>"``) keeps that robot's values, its scenario overrides
    included, except the keys of ``wholebody.toml``'s ``[robot]`` (the effective sole),
    which are applied on top; any other robot (e.g. Table I's) is replaced. The ``[mpc]``
    overrides of ``wholebody.toml`` (step lock, retarget limits, fallback) are applied on top
    too, and last ``walk_table``, a scenario's ``[walk.mpc]`` table (:func:`with_walk_mpc`).
    """
    base = base or MPCSettings()
    params = walk_robot(base.robot if base.robot.name == robot else None, robot=robot)
    path = wholebody_file(robot)
    try:
        table = _tables(path)["mpc"]
        mpc = load(
            MPCSettings, table, key="mpc", base=base, skip=_MPC_SKIP, extra={"robot": params}
        )
    except ConfigError as e:
        raise _in_file(path, e) from e
    return with_walk_mpc(mpc, walk_table)


def script_mpc(
    settings: MPCSettings, *, robot: str = DEFAULT_ROBOT, path: Path | None = None
) -> MPCSettings:
    """``settings`` for a scripted walk of ``robot``: its ``wholebody.toml`` ``[script]``.

    A scripted walk (a script and no navigator: ``steprot walk --script FILE --navigation
    none``, a scene's ``[[script]]``, the envelope's cells) walks the robot's script gait:
    the ``[script]`` table's MPCSettings keys on top of the walk's settings, its
    ``[script.robot]`` RobotParams keys on top of their robot. For Talos it is
    0.6 s steps, which track 0.6 m/s forward and 0.15 m/s sideways, where the crowd walk's
    0.8 s steps saturate at 0.49 and 0.12 (docs/envelope.md); the navigated walks keep the
    0.8 s steps their settings were chosen with. No table: ``settings`` unchanged.

    Args:
        settings: The walk's MPC settings (:func:`walk_mpc`).
        robot: The robot folder.
        path: Another whole-body file to read instead of the robot's.

    Raises:
        ConfigError: An unknown key or a bad value, naming the file and ``script.<key>``.
    """
    path = wholebody_file(robot) if path is None else path
    table = dict(_tables(path)["script"])
    if not table:
        return settings
    try:
        params = settings.robot
        robot_table = table.pop("robot", None)
        if robot_table is not None:
            if not isinstance(robot_table, Mapping):
                raise ConfigError(
                    f"script.robot = {robot_table!r} is invalid: expected a table "
                    "[script.robot] of RobotParams keys",
                    field="script.robot",
                )
            values = robot_values(robot_table, folder=path.parent, key="script.robot")
            params = build(RobotParams, values, key="script.robot", base=params)
        return load(
            MPCSettings, table, key="script", base=settings, skip=_MPC_SKIP, extra={"robot": params}
        )
    except ConfigError as e:
        raise _in_file(path, e) from e


def with_walk_mpc(settings: MPCSettings, table: Any) -> MPCSettings:
    """``settings`` with a scenario's ``[walk.mpc]`` table applied (``None``: unchanged).

    The table takes the keys of a scenario's ``[mpc]`` (``dtheta_deg`` in degrees), the
    weights excepted, for the whole-body walk only: the reduced experiments never read it.

    Raises:
        ConfigError: Not a table, an unknown key (the valid ones are listed) or a bad value,
            naming ``walk.mpc.<key>``.
    """
    if table is None:
        return settings
    return load(MPCSettings, table, key="walk.mpc", base=settings, skip=_MPC_SKIP)


def navigated_limits(
    settings: MPCSettings, path: Path | None = None, *, robot: str = DEFAULT_ROBOT
) -> ReferenceLimits:
    """What a robot's navigated gait tracks: its measured speed, whichever way.

    A walk that is not scripted (a navigator's, a constant or turning reference) faces its
    motion, so its limit is one speed whichever way it goes: the fastest its gait tracks
    straight ahead (``tracked_mps`` of ``envelope_navigated.toml``). The reference's
    direction turns at most as fast as the feet can, ``Δθ/2`` per step.

    Args:
        settings: The walk's MPC settings (Δθ, step duration).
        path: Another file to read instead of the robot's (:func:`navigated_file`).
        robot: The robot folder.

    Raises:
        ConfigError: The file is missing or malformed (the message names it).
    """
    path, source = _measured_file(robot, NAVIGATED_NAME, path)
    speeds = load_navigated(path, source=source)
    return ReferenceLimits.circle(speeds.tracked, turn_rate=_turn_rate(settings), source=source)


def reference_speed(robot: str = DEFAULT_ROBOT, path: Path | None = None) -> float | None:
    """The robot's walking speed, ``[reference] speed`` of its ``wholebody.toml`` [m/s].

    It replaces the speed of a scenario's reference velocity in the robot's whole-body walks
    (a smaller robot walks scenario A at its own speed); ``None`` (no such key, Talos): the
    scenario's speed.

    Raises:
        ConfigError: A speed that is not a number > 0, naming the file.
    """
    path = wholebody_file(robot) if path is None else path
    speed = _tables(path)["reference"].get("speed")
    if speed is None:
        return None
    if isinstance(speed, bool) or not isinstance(speed, int | float) or not speed > 0.0:
        raise ConfigError(
            f"{path}: reference.speed = {speed!r} is invalid: expected a number > 0 [m/s]",
            field="reference.speed",
            value=speed,
        )
    return float(speed)


def _turn_rate(settings: MPCSettings) -> float:
    """What the rotation interval lets the feet turn [rad/s]: ``Δθ/2`` per step.

    At Δθ = 0 the feet do not turn; the reference may still turn, slowly (5° per step).
    """
    return max(0.5 * settings.dtheta, math.radians(5.0)) / settings.step_duration


def envelope_limits(
    settings: MPCSettings, path: Path | None = None, *, robot: str = DEFAULT_ROBOT
) -> Envelope:
    """What a robot's whole body tracks: the measured envelope of its ``envelope.toml``.

    Its turn rate is at most what the rotation interval lets the feet turn, ``Δθ/2`` per
    step.

    Args:
        settings: The walk's MPC settings (Δθ, step duration).
        path: Another envelope file to read instead of the robot's (:func:`envelope_file`).
        robot: The robot folder.

    Raises:
        ConfigError: The file is missing or malformed (the message names it).
    """
    path, source = _measured_file(robot, ENVELOPE_NAME, path)
    envelope = load_envelope(path, source=source)
    turn_rate = min(envelope.turn_rate, _turn_rate(settings))
    return dataclasses.replace(envelope, turn_rate=turn_rate)
