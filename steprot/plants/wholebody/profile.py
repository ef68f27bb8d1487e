"""The MPC settings of the whole-body walk: the Talos robot profile and its overrides.

The reduced-model robot comes from ``robots/talos/profile.toml`` through the scenario
loader (:func:`steprot.scenario.load_robot_profile`), so the reduced and whole-body layers
read the same numbers: the real sole, h, the spacing, the CoM box and the step box. On top
of it ``robots/talos/wholebody.toml`` gives what only the whole-body walk uses: the
effective sole (``[robot]``; the reduced model keeps the real one) and the step lock
(``[mpc]``, an MPCSettings field, which a robot profile cannot hold), and the MuJoCo
model's bodies the walk names (``[model]``: where a payload goes). The whole-body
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
from steprot.loop.envelope_file import load_envelope
from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.resources import robot_dir
from steprot.scenario import load_robot_profile, robot_values

TALOS_PROFILE = "talos"
WHOLEBODY_FILE = robot_dir(TALOS_PROFILE) / "wholebody.toml"
"""Whole-body MPC overrides of the Talos profile (``[robot]``, ``[mpc]``), the reference
limits of the walk (``[reference]``) and the model's named bodies (``[model]``)."""
ENVELOPE_FILE = robot_dir(TALOS_PROFILE) / "envelope.toml"
"""What the whole-body Talos tracks, measured and written by ``steprot envelope --write``."""
_TABLES = ("robot", "mpc", "reference", "model", "sensors")
_MPC_SKIP = ("robot", "weights")
""":class:`MPCSettings` fields that ``wholebody.toml``'s ``[mpc]`` and a scenario's
``[walk.mpc]`` do not hold (the objective weights stay the scenario's)."""


def _tables(path: Path = WHOLEBODY_FILE) -> dict[str, Mapping[str, Any]]:
    """The tables of ``wholebody.toml`` (raw; a missing one empty)."""
    if not path.is_file():
        return {name: {} for name in _TABLES}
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
    return out


@dataclass(frozen=True)
class ModelBodies:
    """Bodies of the robot's MuJoCo model that the walk names (``wholebody.toml`` ``[model]``).

    Attributes:
        payload_body: Where ``[model_error] payload_kg`` is added.
    """

    payload_body: str = "torso_2_link"

    def __post_init__(self) -> None:
        check(self)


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


def sensor_noise(path: Path = WHOLEBODY_FILE) -> SensorNoise:
    """The ``[sensors]`` table of ``wholebody.toml`` (none: noise-free sensors).

    Raises:
        ConfigError: An unknown key or a bad value, naming the file.
    """
    return _table(SensorNoise, "sensors", path)


def model_bodies(path: Path = WHOLEBODY_FILE) -> ModelBodies:
    """The ``[model]`` table of ``wholebody.toml``.

    Raises:
        ConfigError: An unknown key or a bad value, naming the file.
    """
    return _table(ModelBodies, "model", path)


def _table(cls: type[T], key: str, path: Path) -> T:
    """The ``[key]`` table of a whole-body file as ``cls``, its errors naming the file."""
    try:
        return load(cls, _tables(path)[key], key=key)
    except ConfigError as e:
        raise _in_file(path, e) from e


def _in_file(path: Path, e: ConfigError) -> ConfigError:
    text = str(e) if str(e).startswith(str(path)) else f"{path}: {e}"
    return ConfigError(text, field=e.field, value=e.value)


def talos_robot(base: RobotParams | None = None) -> RobotParams:
    """The reduced-model Talos of the whole-body walk.

    Args:
        base: A Talos robot loaded from a scenario (``[robot] profile = "talos"`` plus the
            scenario's own overrides); ``None`` loads ``robots/talos/profile.toml``.

    Returns:
        ``base`` with the ``[robot]`` overrides of ``robots/talos/wholebody.toml``
        (effective sole).
    """
    if base is None:
        base = RobotParams(**load_robot_profile(TALOS_PROFILE))
    try:
        values = robot_values(_tables()["robot"], folder=WHOLEBODY_FILE.parent)
        return build(RobotParams, values, key="robot", base=base)
    except ConfigError as e:
        raise _in_file(WHOLEBODY_FILE, e) from e


def talos_mpc(
    base: MPCSettings | None = None, walk_mpc: Mapping[str, Any] | None = None
) -> MPCSettings:
    """``base`` (default: the paper's settings) for the whole-body walk of Talos.

    The robot is the Talos profile with the whole-body overrides (:func:`talos_robot`). A
    ``base`` whose robot is already the Talos profile (a scenario with
    ``[robot] profile = "talos"``) keeps that robot's values, its scenario overrides
    included, except the keys of ``wholebody.toml``'s ``[robot]`` (the effective sole),
    which are applied on top; any other robot (e.g. Table I's) is replaced. The ``[mpc]``
    overrides of ``wholebody.toml`` (step lock, retarget limits, fallback) are applied on top
    too, and last ``walk_mpc``, a scenario's ``[walk.mpc]`` table (:func:`with_walk_mpc`).
    """
    base = base or MPCSettings()
    robot = talos_robot(base.robot if base.robot.name == TALOS_PROFILE else None)
    try:
        table = _tables()["mpc"]
        mpc = load(MPCSettings, table, key="mpc", base=base, skip=_MPC_SKIP, extra={"robot": robot})
    except ConfigError as e:
        raise _in_file(WHOLEBODY_FILE, e) from e
    return with_walk_mpc(mpc, walk_mpc)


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


def reference_limits(settings: MPCSettings, path: Path = WHOLEBODY_FILE) -> ReferenceLimits:
    """What the whole-body Talos walks: the ``[reference]`` speeds of ``wholebody.toml``.

    The direction of the reference turns at most as fast as the feet can, ``Δθ/2`` per step.
    :func:`envelope_limits` is the measured envelope that is to replace these hand-set
    speeds (docs/envelope.md says when).

    Args:
        settings: The walk's MPC settings (Δθ, step duration).
        path: The whole-body file.

    Raises:
        ConfigError: A missing or bad ``[reference]`` speed.
    """
    try:
        return load(
            ReferenceLimits,
            _tables(path)["reference"],
            key="reference",
            skip=("turn_rate",),
            extra={"turn_rate": _turn_rate(settings)},
        )
    except ConfigError as e:
        raise _in_file(path, e) from e


def _turn_rate(settings: MPCSettings) -> float:
    """What the rotation interval lets the feet turn [rad/s]: ``Δθ/2`` per step.

    At Δθ = 0 the feet do not turn; the reference may still turn, slowly (5° per step).
    """
    return max(0.5 * settings.dtheta, math.radians(5.0)) / settings.step_duration


def envelope_limits(settings: MPCSettings, path: Path | None = None) -> Envelope:
    """What the whole-body Talos tracks: the measured envelope of ``envelope.toml``.

    Its turn rate is at most what the rotation interval lets the feet turn
    (:func:`reference_limits`).

    Args:
        settings: The walk's MPC settings (Δθ, step duration).
        path: The envelope file (default: :data:`ENVELOPE_FILE`).

    Raises:
        ConfigError: The file is missing or malformed (the message names it).
    """
    path = ENVELOPE_FILE if path is None else path
    source = f"robots/{TALOS_PROFILE}/envelope.toml" if path == ENVELOPE_FILE else str(path)
    envelope = load_envelope(path, source=source)
    turn_rate = min(envelope.turn_rate, _turn_rate(settings))
    return dataclasses.replace(envelope, turn_rate=turn_rate)
