"""The MuJoCo world: floor, a robot and K pedestrians as mocap cylinders.

Composed in code with ``mujoco.MjSpec`` (a scene file that ``<include>``s the robot would break
the mesh paths, docs/design.md "Talos in MuJoCo"). The pedestrians are mocap bodies moved
from outside, e.g. from the crowd model's positions; this module knows nothing about the
crowd model. They are visual only (no contact): a collision with a pedestrian is a distance
test on the CoM, as in the paper.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from steprot.errors import ConfigError
from steprot.plants.mujoco.robot import RobotModel, load_robot
from steprot.resources import DEFAULT_ROBOT

logger = logging.getLogger(__name__)

FLOOR_GEOM = "floor"
FLOOR_BITS = (1, 3)
"""Floor (contype, conaffinity): soles (1, 1) and the robot's other collision meshes (2, 0)."""
PARKED_XY = np.array([1000.0, 1000.0])
"""Where pedestrians wait before their first position is set [m]."""


@dataclass(frozen=True)
class World:
    """A compiled world and the indices needed to drive it.

    Attributes:
        model: The compiled model.
        data: Its data, reset to the robot's stand keyframe.
        mocap_ids: Mocap index of each pedestrian, shape (K,).
        pedestrian_height: Cylinder height [m].
        robot: The robot in it.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    mocap_ids: np.ndarray
    pedestrian_height: float
    robot: RobotModel

    @property
    def n_pedestrians(self) -> int:
        """Number of pedestrians K."""
        return int(self.mocap_ids.size)

    def set_pedestrian_xy(self, p_world_pedestrians: npt.ArrayLike) -> None:
        """Move the pedestrians (takes effect at the next step or forward call).

        Args:
            p_world_pedestrians: Ground positions of the K pedestrians [m], shape (K, 2).

        Raises:
            ConfigError: The array is not (K, 2) or is not finite.
        """
        xy = np.asarray(p_world_pedestrians, dtype=float)
        if xy.shape != (self.n_pedestrians, 2) or not np.all(np.isfinite(xy)):
            raise ConfigError(
                f"pedestrian positions must be a finite ({self.n_pedestrians}, 2) array, "
                f"got shape {xy.shape}"
            )
        self.data.mocap_pos[self.mocap_ids, :2] = xy
        self.data.mocap_pos[self.mocap_ids, 2] = 0.5 * self.pedestrian_height

    def reset(self) -> None:
        """Reset the data to the robot's stand keyframe, pedestrians parked far away."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.robot.stand_keyframe(self.model))
        self.set_pedestrian_xy(np.tile(PARKED_XY, (self.n_pedestrians, 1)))
        mujoco.mj_forward(self.model, self.data)


def build_world_spec(
    n_pedestrians: int = 0,
    *,
    pedestrian_radius: float = 0.25,
    pedestrian_height: float = 1.7,
    robot_path: Path | None = None,
    robot: RobotModel | None = None,
) -> mujoco.MjSpec:
    """Compose the world spec: the robot (meshes resolved), a floor, light, K pedestrians.

    Args:
        n_pedestrians: Number K of pedestrian cylinders.
        pedestrian_radius: Cylinder radius [m].
        pedestrian_height: Cylinder height [m].
        robot_path: MJCF variant of the robot; defaults to its folder's.
        robot: The robot (default: :data:`~steprot.plants.mujoco.robot.DEFAULT_ROBOT`).

    Returns:
        The spec, not compiled; pedestrian bodies are named ``pedestrian_<k>``.

    Raises:
        ConfigError: A negative count or a non-positive size.
        SteprotError: The robot model cannot be loaded.
    """
    if n_pedestrians < 0:
        raise ConfigError(
            f"n_pedestrians must be >= 0, got {n_pedestrians}",
            field="n_pedestrians",
            value=n_pedestrians,
        )
    for name, value in (
        ("pedestrian_radius", pedestrian_radius),
        ("pedestrian_height", pedestrian_height),
    ):
        if not value > 0.0:
            raise ConfigError(f"{name} must be > 0 m, got {value}", field=name, value=value)
    robot = load_robot(DEFAULT_ROBOT) if robot is None else robot
    spec = robot.load_spec(robot_path)
    _add_floor_and_lights(spec)
    for k in range(n_pedestrians):
        body = spec.worldbody.add_body(
            name=f"pedestrian_{k}",
            mocap=True,
            pos=[*PARKED_XY, 0.5 * pedestrian_height],
        )
        body.add_geom(
            name=f"pedestrian_{k}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[pedestrian_radius, 0.5 * pedestrian_height, 0.0],
            contype=0,
            conaffinity=0,
            group=1,
            rgba=[0.9, 0.45, 0.1, 0.8],
        )
    return spec


def _add_floor_and_lights(spec: mujoco.MjSpec) -> None:
    """The floor (the robot file has none: Menagerie habit, scenes add it), sky and lights."""
    # The robot file has no floor (Menagerie habit: scenes add it); add the world here.
    spec.worldbody.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        contype=FLOOR_BITS[0],
        conaffinity=FLOOR_BITS[1],
        rgba=[0.85, 0.85, 0.8, 1.0],
        material="floor",
    )
    # Rendering only (no effect on the physics): a checker floor, a sky, and a directional
    # sun plus headlight so that the floor is lit to the horizon (a spot light at 5 m left
    # everything beyond a few metres black in docs/walk.png).
    spec.add_texture(
        name="floor",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=512,
        height=512,
        rgb1=[0.82, 0.82, 0.78],
        rgb2=[0.68, 0.7, 0.72],
    )
    floor_material = spec.add_material(name="floor", texrepeat=[1.0, 1.0], texuniform=True)
    floor_material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor"
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        width=256,
        height=256,
        rgb1=[0.6, 0.75, 0.9],
        rgb2=[0.95, 0.95, 0.95],
    )
    # Parked pedestrians (1 km away) make the model extent ~1000 m, and MuJoCo scales the
    # clip planes by it (znear = 0.01 extent = 10 m: nothing near the camera was drawn).
    spec.stat.extent = 2.0
    spec.stat.center = [0.0, 0.0, 0.8]
    spec.visual.map.zfar = 60.0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    sun = spec.worldbody.add_light(name="sun", pos=[0.0, 0.0, 5.0], dir=[0.3, 0.2, -1.0])
    sun.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    sun.castshadow = False  # shadow acne on the floor with the small extent above


def build_world(
    n_pedestrians: int = 0,
    *,
    pedestrian_radius: float = 0.25,
    pedestrian_height: float = 1.7,
    robot_path: Path | None = None,
    robot: RobotModel | None = None,
) -> World:
    """Compile the world of :func:`build_world_spec` and reset it to the stand keyframe.

    Args:
        n_pedestrians: Number K of pedestrian cylinders.
        pedestrian_radius: Cylinder radius [m].
        pedestrian_height: Cylinder height [m].
        robot_path: MJCF variant of the robot; defaults to its folder's.
        robot: The robot (default: :data:`~steprot.plants.mujoco.robot.DEFAULT_ROBOT`).

    Returns:
        The world, at the stand keyframe with the pedestrians parked far away.
    """
    robot = load_robot(DEFAULT_ROBOT) if robot is None else robot
    spec = build_world_spec(
        n_pedestrians,
        pedestrian_radius=pedestrian_radius,
        pedestrian_height=pedestrian_height,
        robot_path=robot_path,
        robot=robot,
    )
    model = spec.compile()
    mocap_ids = np.array(
        [model.body_mocapid[model.body(f"pedestrian_{k}").id] for k in range(n_pedestrians)],
        dtype=int,
    )
    world = World(model, mujoco.MjData(model), mocap_ids, pedestrian_height, robot)
    world.reset()
    logger.debug("world: %d bodies, %d pedestrians", model.nbody, n_pedestrians)
    return world
