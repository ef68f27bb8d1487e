"""A humanoid's model files, names and sole, read from ``robots/<name>/robot.toml``.

Every robot the whole body walks is a folder of generated files (``scripts/build_robot.py``
writes them from example-robot-data's URDFs; docs/robots.md lists what a folder holds) and a
``robot.toml`` naming what the code drives in them: the free joint, the base, the trunk frame
the IK keeps upright, each foot's frame, sole geom and ankle body, the IMU and its sensors,
the leg joints, the stand keyframe, and the sole rectangle in the ankle frame. The plants,
the IK, the checks and the viewer take a :class:`RobotModel` and name nothing themselves.

The MJCF references meshes by paths relative to a folder of the installed example-robot-data
(``[files] meshes``); :meth:`RobotModel.load_spec` points the spec's mesh directory there, so
no mesh is copied into the repository.
"""

from __future__ import annotations

import functools
import logging
import site
import sys
import sysconfig
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from steprot.config import check, load, read_toml, setting
from steprot.errors import ConfigError, FrameNotFound, SteprotError
from steprot.geometry.constraints import Side
from steprot.resources import DEFAULT_ROBOT, ROBOT_FILE, robot_dir, robot_names

logger = logging.getLogger(__name__)

SIDES: tuple[Side, Side] = (Side.LEFT, Side.RIGHT)
"""Both feet, left first: the order of every per-side array (logs, monitors)."""
ERD_SHARE = Path("cmeel.prefix/share/example-robot-data/robots")
"""Where example-robot-data installs its robots, relative to site-packages."""
_TABLES = ("name", "files", "model", "feet", "sole", "joints")


@dataclass(frozen=True)
class SoleGeometry:
    """The rectangular sole of a foot, in its ankle body's frame.

    Attributes:
        x_min: Heel edge [m].
        x_max: Toe edge [m].
        half_width: Half the sole width [m].
        depth: Distance from the ankle body's origin down to the sole plane [m].
        thickness: Thickness of the MuJoCo box geom standing for the sole [m].
    """

    x_min: float = setting(unit="m", high=0.0)
    x_max: float = setting(unit="m", low=0.0)
    half_width: float = setting(unit="m", low=0.005)
    depth: float = setting(unit="m", low=0.0)
    thickness: float = setting(0.01, unit="m", low=0.001)

    def __post_init__(self) -> None:
        check(self)

    @property
    def length(self) -> float:
        """Sole length along the foot's x axis [m]."""
        return self.x_max - self.x_min

    @property
    def width(self) -> float:
        """Sole width along the foot's y axis [m]."""
        return 2.0 * self.half_width

    @property
    def p_ankle_center(self) -> np.ndarray:
        """Sole centre on the sole plane, in the ankle frame [m], shape (3,)."""
        return np.array([0.5 * (self.x_min + self.x_max), 0.0, -self.depth])


@dataclass(frozen=True)
class Files:
    """The generated model files of a robot folder (``[files]``).

    Attributes:
        mjcf: MuJoCo model, in the folder.
        placo_urdf: Mesh-free URDF for Placo and Pinocchio, in the folder.
        meshes: The meshes' folder, relative to example-robot-data's ``robots/`` folder.
        urdf: The meshed URDF the viewer draws, relative to the same folder.
    """

    mjcf: str = setting()
    placo_urdf: str = setting()
    meshes: str = setting()
    urdf: str = setting()

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class ModelNames:
    """Names in the model files that the walk drives (``[model]``).

    Attributes:
        free_joint: The MJCF's floating base joint.
        base_body: The body the free joint moves (pushes act on it).
        trunk_frame: The Placo frame the IK keeps upright.
        imu_site: The IMU's site (the base origin, axes the base's).
        imu_quat: Its orientation sensor (``framequat``).
        imu_gyro: Its angular-rate sensor.
        imu_accel: Its accelerometer.
        payload_body: Where ``[model_error] payload_kg`` is added.
        stand_keyframe: The MJCF keyframe a walk starts from.
    """

    free_joint: str = setting()
    base_body: str = setting()
    trunk_frame: str = setting()
    imu_site: str = setting()
    imu_quat: str = setting()
    imu_gyro: str = setting()
    imu_accel: str = setting()
    payload_body: str = setting()
    stand_keyframe: str = setting("stand")

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class FootNames:
    """One foot's names (``[feet.left]``, ``[feet.right]``).

    Attributes:
        frame: Site of the MJCF and frame of the Placo URDF at the sole centre on the sole
            plane: a footstep (x, y, θ) is this frame's pose.
        sole_geom: The MJCF's sole box.
        ankle_body: The body the sole is fixed to (its frame is :class:`SoleGeometry`'s).
    """

    frame: str = setting()
    sole_geom: str = setting()
    ankle_body: str = setting()

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class RobotModel:
    """A robot folder: where its files are and what the code names in them.

    Attributes:
        name: The folder's name (``--robot``), e.g. ``"talos"``.
        label: How outputs name it, e.g. ``"Talos"``.
        folder: The robot folder.
        files: Its model files.
        names: Names in the model files.
        feet: Each foot's names.
        sole: The sole rectangle, in the ankle body's frame.
        leg_joints: The 12 leg joints, left leg first, each from hip to ankle.
        knees: The knee joints, left first.
        hip_yaws: The hip yaw joints, left first (they turn the feet).
    """

    name: str
    label: str
    folder: Path
    files: Files
    names: ModelNames
    feet: Mapping[Side, FootNames]
    sole: SoleGeometry
    leg_joints: tuple[str, ...]
    knees: tuple[str, str]
    hip_yaws: tuple[str, str]

    def __hash__(self) -> int:
        return hash((self.name, self.folder))

    @property
    def mjcf_path(self) -> Path:
        """The MuJoCo model file."""
        return self.folder / self.files.mjcf

    @property
    def placo_urdf_path(self) -> Path:
        """The mesh-free URDF of Placo and Pinocchio."""
        return self.folder / self.files.placo_urdf

    @property
    def foot_frames(self) -> dict[Side, str]:
        """Each foot's frame (MJCF site, Placo frame), keyed by side."""
        return {s: self.feet[s].frame for s in SIDES}

    @property
    def sole_geoms(self) -> dict[Side, str]:
        """Each foot's sole geom, keyed by side."""
        return {s: self.feet[s].sole_geom for s in SIDES}

    @property
    def ankle_bodies(self) -> dict[Side, str]:
        """Each foot's ankle body, keyed by side."""
        return {s: self.feet[s].ankle_body for s in SIDES}

    @property
    def imu_sensors(self) -> dict[mujoco.mjtSensor, str]:
        """The IMU's sensors, by type."""
        return {
            mujoco.mjtSensor.mjSENS_FRAMEQUAT: self.names.imu_quat,
            mujoco.mjtSensor.mjSENS_GYRO: self.names.imu_gyro,
            mujoco.mjtSensor.mjSENS_ACCELEROMETER: self.names.imu_accel,
        }

    def mesh_dir(self) -> Path:
        """The installed meshes the MJCF's relative mesh paths start from.

        Raises:
            SteprotError: example-robot-data is not installed, or lacks this robot's meshes.
        """
        return example_robot_data_dir() / self.files.meshes

    def urdf_path(self) -> Path:
        """The installed meshed URDF (what the viewer draws).

        Raises:
            SteprotError: example-robot-data is not installed, or lacks this URDF.
        """
        path = example_robot_data_dir() / self.files.urdf
        if not path.is_file():
            raise SteprotError(
                f"{self.label}'s URDF {self.files.urdf} is not in the installed "
                f"example-robot-data ({path}); install `example-robot-data>=6.0`"
            )
        return path

    def load_spec(self, path: Path | None = None) -> mujoco.MjSpec:
        """The MJCF as an editable spec with meshes taken from example-robot-data.

        Args:
            path: MJCF file of an actuation variant; defaults to :attr:`mjcf_path`.

        Raises:
            SteprotError: The MJCF file is missing (run ``scripts/build_robot.py``), cannot
                be parsed, or example-robot-data is not installed.
        """
        path = self.mjcf_path if path is None else Path(path)
        if not path.is_file():
            raise SteprotError(
                f"{self.label} MJCF {path} does not exist; regenerate it with "
                f"`python scripts/build_robot.py {self.name}`."
            )
        meshdir = self.mesh_dir()
        if not meshdir.is_dir():
            raise SteprotError(
                f"{self.label}'s meshes {self.files.meshes} are not in the installed "
                f"example-robot-data ({meshdir}); install `example-robot-data>=6.0`"
            )
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except ValueError as e:
            raise SteprotError(f"cannot parse the {self.label} MJCF {path}: {e}") from e
        spec.meshdir = str(meshdir)
        logger.debug("loaded %s with meshes from %s", path, meshdir)
        return spec

    def load_model(self, path: Path | None = None) -> mujoco.MjModel:
        """The robot alone compiled (no floor); see :meth:`load_spec`."""
        return self.load_spec(path).compile()

    def stand_keyframe(self, model: mujoco.MjModel) -> int:
        """Index of the stand keyframe, for ``mujoco.mj_resetDataKeyframe``.

        Raises:
            FrameNotFound: The model has no such keyframe.
        """
        key = [self.names.stand_keyframe]
        return int(_ids(model, mujoco.mjtObj.mjOBJ_KEY, key, "keyframe")[0])

    def sole_geom_ids(self, model: mujoco.MjModel) -> dict[Side, int]:
        """Geom ids of the two sole boxes, keyed by side.

        Raises:
            FrameNotFound: A sole geom is missing.
        """
        ids = _ids(model, mujoco.mjtObj.mjOBJ_GEOM, self.sole_geoms.values(), "geom")
        return dict(zip(SIDES, (int(i) for i in ids), strict=True))

    def leg_qpos_indices(self, model: mujoco.MjModel) -> np.ndarray:
        """Addresses in ``qpos`` of the 12 leg joints, in :attr:`leg_joints` order, (12,)."""
        return joint_qpos_indices(model, self.leg_joints)


@functools.cache
def load_robot(name: str) -> RobotModel:
    """The robot of ``robots/<name>/``, read from its ``robot.toml`` (cached).

    Raises:
        ConfigError: No such robot (the valid ones are listed), or its ``robot.toml`` has
            an unknown or missing key or a bad value (the message names the file and key).
    """
    folder = robot_dir(name)
    path = folder / ROBOT_FILE
    if not path.is_file():
        valid = ", ".join(robot_names()) or "none"
        raise ConfigError(
            f"robot {name!r} is unknown: no {path}; valid robots: {valid}",
            field="robot",
            value=name,
        )
    data = read_toml(path)
    try:
        return _robot(name, folder, data)
    except ConfigError as e:
        text = str(e) if str(e).startswith(str(path)) else f"{path}: {e}"
        raise ConfigError(text, field=e.field, value=e.value) from e


def _robot(name: str, folder: Path, data: Mapping[str, Any]) -> RobotModel:
    unknown = sorted(set(data) - set(_TABLES))
    if unknown:
        raise ConfigError(
            f"unknown key {unknown[0]!r}; valid: {', '.join(_TABLES)}", field=unknown[0]
        )
    label = data.get("name", name)
    if not isinstance(label, str) or not label:
        raise ConfigError(f"name = {label!r} is invalid: expected a non-empty string", field="name")
    files = load(Files, _table(data, "files"), key="files")
    names = load(ModelNames, _table(data, "model"), key="model")
    feet_table = _table(data, "feet")
    extra = sorted(set(feet_table) - {s.label for s in SIDES})
    if extra:
        raise ConfigError(f"unknown table [feet.{extra[0]}]; valid: left, right", field="feet")
    feet = {
        s: load(FootNames, _table(feet_table, s.label, "feet."), key=f"feet.{s.label}")
        for s in SIDES
    }
    sole = load(SoleGeometry, _table(data, "sole"), key="sole")
    joints = _table(data, "joints")
    if set(joints) != {"legs", "knees", "hip_yaws"}:
        raise ConfigError("[joints] holds exactly the keys legs, knees, hip_yaws", field="joints")
    legs = _names(joints, "legs", 12, "the 12 leg joints, left leg first, each from hip to ankle")
    knees = _names(joints, "knees", 2, "the two knee joints, left first")
    hip_yaws = _names(joints, "hip_yaws", 2, "the two hip yaw joints, left first")
    if not set(knees + hip_yaws) <= set(legs):
        raise ConfigError("joints.knees and joints.hip_yaws must be leg joints", field="joints")
    return RobotModel(
        name=name,
        label=label,
        folder=folder,
        files=files,
        names=names,
        feet=feet,
        sole=sole,
        leg_joints=legs,
        knees=(knees[0], knees[1]),
        hip_yaws=(hip_yaws[0], hip_yaws[1]),
    )


def _names(table: Mapping[str, Any], key: str, count: int, what: str) -> tuple[str, ...]:
    names = table[key]
    if (
        not isinstance(names, list)
        or len(names) != count
        or not all(isinstance(n, str) and n for n in names)
        or len(set(names)) != count
    ):
        raise ConfigError(
            f"joints.{key} = {names!r} is invalid: expected {what}, distinct",
            field=f"joints.{key}",
        )
    return tuple(names)


def _table(data: Mapping[str, Any], key: str, prefix: str = "") -> Mapping[str, Any]:
    table = data.get(key)
    if not isinstance(table, Mapping):
        raise ConfigError(
            f"[{prefix}{key}] is missing or not a table", field=f"{prefix}{key}", value=table
        )
    return table


def log_sole(log: Mapping[str, Any]) -> np.ndarray:
    """(2,) the real sole (length, width) of a walk log [m].

    Its ``sole_size``, else (older logs) the sole of its ``robot`` (Talos's when it names
    none).
    """
    if "sole_size" in log:
        return np.asarray(log["sole_size"], dtype=float)
    sole = load_robot(str(log["robot"]) if "robot" in log else DEFAULT_ROBOT).sole
    return np.array([sole.length, sole.width])


def example_robot_data_dir() -> Path:
    """Locate the installed example-robot-data ``robots/`` folder.

    Returns:
        Path of ``.../cmeel.prefix/share/example-robot-data/robots``.

    Raises:
        SteprotError: example-robot-data is not installed in this environment.
    """
    candidates: list[Path] = [Path(sysconfig.get_paths()["purelib"])]
    candidates += [Path(p) for p in site.getsitepackages()]
    candidates += [Path(p) for p in sys.path if p]
    for root in candidates:
        share = root / ERD_SHARE
        if share.is_dir():
            return share
    raise SteprotError(
        "example-robot-data (the robots' meshes and URDFs) is not installed: no "
        f"{ERD_SHARE} under {[str(c) for c in candidates[:3]]}. "
        "Install it with `pip install 'example-robot-data>=6.0'`."
    )


def actuator_name(joint_name: str) -> str:
    """Name of the position actuator driving a joint (the joint name without ``_joint``).

    Args:
        joint_name: A joint name, e.g. ``"leg_left_4_joint"``.

    Returns:
        The actuator name, e.g. ``"leg_left_4"``.
    """
    return joint_name.removesuffix("_joint")


def _ids(model: mujoco.MjModel, obj: mujoco.mjtObj, names: Iterable[str], kind: str) -> np.ndarray:
    ids = []
    for name in names:
        i = mujoco.mj_name2id(model, obj, name)
        if i < 0:
            count = {
                mujoco.mjtObj.mjOBJ_JOINT: model.njnt,
                mujoco.mjtObj.mjOBJ_ACTUATOR: model.nu,
                mujoco.mjtObj.mjOBJ_SITE: model.nsite,
                mujoco.mjtObj.mjOBJ_GEOM: model.ngeom,
                mujoco.mjtObj.mjOBJ_KEY: model.nkey,
            }[obj]
            valid = [mujoco.mj_id2name(model, obj, k) for k in range(count)]
            raise FrameNotFound(f"no {kind} named {name!r} in the model; valid names: {valid}")
        ids.append(i)
    return np.asarray(ids, dtype=int)


def joint_qpos_indices(model: mujoco.MjModel, names: Sequence[str]) -> np.ndarray:
    """Addresses in ``qpos`` of one-degree-of-freedom joints.

    Raises:
        FrameNotFound: A joint name is unknown (the message lists the valid ones).
    """
    return model.jnt_qposadr[_ids(model, mujoco.mjtObj.mjOBJ_JOINT, names, "joint")]


def joint_dof_indices(model: mujoco.MjModel, names: Sequence[str]) -> np.ndarray:
    """Addresses in ``qvel`` of one-degree-of-freedom joints.

    Raises:
        FrameNotFound: A joint name is unknown.
    """
    return model.jnt_dofadr[_ids(model, mujoco.mjtObj.mjOBJ_JOINT, names, "joint")]


def actuator_ids(model: mujoco.MjModel, names: Sequence[str]) -> np.ndarray:
    """Indices in ``ctrl`` of actuators.

    Raises:
        FrameNotFound: An actuator name is unknown.
    """
    return _ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names, "actuator")


def floating_base(model: mujoco.MjModel) -> int:
    """The body of the model's free joint: the robot's base (pedestrians are mocap bodies).

    Raises:
        FrameNotFound: The model has no free joint.
    """
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            return int(model.jnt_bodyid[j])
    raise FrameNotFound("the model has no free joint: no floating base to push")


def actuated_joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Name of the joint each actuator drives, in actuator order.

    Raises:
        SteprotError: An actuator drives something other than a joint.
    """
    names = []
    for a in range(model.nu):
        if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            raise SteprotError(f"actuator {model.actuator(a).name!r} does not drive a joint")
        names.append(model.joint(model.actuator_trnid[a, 0]).name)
    return tuple(names)
