"""A robot for the browser: its meshed URDF of example-robot-data, posed from MuJoCo's qpos.

The robot's MuJoCo model (e.g. ``robots/talos/talos.xml``) and its URDF (``robot.toml``
``[files] urdf``) share joint names and the base link, so a qpos maps to the URDF's
configuration by name. The URDF refers to its meshes as
``package://example-robot-data/...``; :func:`package_handler` maps them to the installed
share folder.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from steprot.errors import FrameNotFound
from steprot.plants.mujoco.robot import RobotModel, example_robot_data_dir

logger = logging.getLogger(__name__)

PACKAGE_PREFIX = "package://example-robot-data/"


def package_handler(share_dir: Path) -> Callable[[str], str]:
    """A yourdfpy filename handler resolving ``package://example-robot-data/...``.

    Args:
        share_dir: The installed ``share/example-robot-data`` folder.

    Returns:
        A function from a URDF file name to a local path.
    """

    def handler(fname: str) -> str:
        if fname.startswith(PACKAGE_PREFIX):
            return str(share_dir / fname[len(PACKAGE_PREFIX) :])
        return fname

    return handler


def load_robot_urdf(robot: RobotModel) -> Any:
    """Load a robot's meshed URDF with yourdfpy (visual meshes only, ~0.3 s for Talos).

    Returns:
        The ``yourdfpy.URDF``.

    Raises:
        SteprotError: example-robot-data is not installed, or lacks the URDF.
    """
    import yourdfpy

    path = robot.urdf_path()
    urdf = yourdfpy.URDF.load(
        str(path),
        filename_handler=package_handler(example_robot_data_dir().parent),
        load_meshes=True,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )
    logger.debug("loaded %s (%d actuated joints)", path, len(urdf.actuated_joint_names))
    return urdf


class QposMap:
    """Maps a robot's MuJoCo qpos to its URDF's configuration and base pose.

    Args:
        urdf_joint_names: The URDF's actuated joint names, in its order.
        robot: The robot (its MJCF's joints and their qpos addresses).

    Raises:
        FrameNotFound: A URDF joint has no MuJoCo counterpart (the names are listed).
    """

    def __init__(self, urdf_joint_names: Sequence[str], robot: RobotModel):
        model = robot.load_model()
        index = {
            model.joint(j).name: int(model.jnt_qposadr[j])
            for j in range(model.njnt)
            if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE
        }
        missing = [n for n in urdf_joint_names if n not in index]
        if missing:
            raise FrameNotFound(
                f"URDF joints {missing} are not {robot.label} MuJoCo joints; known: "
                f"{', '.join(index)}"
            )
        self.qpos_index = np.array([index[n] for n in urdf_joint_names], dtype=int)

    def configuration(self, qpos: np.ndarray) -> np.ndarray:
        """URDF joint configuration [rad], shape (n_joints,)."""
        return np.asarray(qpos, dtype=float)[self.qpos_index]

    @staticmethod
    def base(qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base link position [m] (3,) and orientation ``(w, x, y, z)`` (4,)."""
        q = np.asarray(qpos, dtype=float)
        return q[:3].copy(), q[3:7] / np.linalg.norm(q[3:7])
