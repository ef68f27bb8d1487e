"""The Talos robot folder as the tests name it (``robots/talos/robot.toml``)."""

from steprot.plants.mujoco.robot import SIDES, actuated_joint_names, load_robot
from steprot.plants.wholebody.ik import upper_body_joints

TALOS = load_robot("talos")
"""Talos's model files, names and sole."""
TALOS_JOINTS = actuated_joint_names(TALOS.load_model())
"""Talos's 32 actuated joints, in actuator (MJCF tree) order."""

TALOS_UPPER_BODY = upper_body_joints(TALOS, TALOS_JOINTS)
"""Every actuated joint of Talos but the legs'."""

__all__ = ["SIDES", "TALOS", "TALOS_JOINTS", "TALOS_UPPER_BODY"]
