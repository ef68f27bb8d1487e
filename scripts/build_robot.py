"""Regenerate a robot's model files in robots/<name>/ from example-robot-data.

One builder, one recipe per robot (``RECIPES``): the source URDF inside the installed
example-robot-data, the servo gains and armature per joint group, where the stand pose comes
from, how the sole is derived and which frames Placo needs. It writes the MJCF for MuJoCo and
the mesh-free URDF for Placo next to the hand-written README.md and LICENSE (and, for robots
whose recipe says so, ``robot.toml``). The derivation steps are numbered as in
robots/talos/README.md and robots/g1/README.md.

Run ``python scripts/build_robot.py talos`` or ``... g1``; it is deterministic.
``--check`` writes nothing and exits 1 if a committed file differs from what it would write.
"""

from __future__ import annotations

import argparse
import logging
import re
import struct
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import mujoco
import numpy as np
import placo

from steprot.errors import SteprotError
from steprot.geometry.constraints import Side
from steprot.plants.mujoco.robot import SIDES
from steprot.plants.mujoco.robot import SoleGeometry as Sole
from steprot.plants.mujoco.robot import example_robot_data_dir as installed_robots_dir

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

logger = logging.getLogger("build_robot")

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
FOOT_FRAMES: dict[Side, str] = {Side.LEFT: "left_foot", Side.RIGHT: "right_foot"}
SOLE_GEOMS: dict[Side, str] = {Side.LEFT: "left_sole", Side.RIGHT: "right_sole"}
TRUNK_FRAME = "trunk"
STAND_KEYFRAME = "stand"
DAMPRATIO = 1.0
IMPRATIO = 10.0  # friction-to-normal impedance ratio of the elliptic cone (set_options)
SOLE_FRICTION = (1.0, 0.02, 0.001)

# Collision bits: floor (1, 3), soles (1, 1) touch the floor and each other, the remaining
# collision geoms (2, 0) touch the floor only, so a fall shows as a non-foot contact.
SOLE_BITS = (1, 1)
BODY_BITS = (2, 0)

# The IK of the stand pose (as steprot.plants.wholebody.ik.WholeBodyIK sets it up): hard feet,
# soft CoM and trunk, a posture regularisation, joint limits, no velocity limits.
IK_COM_WEIGHT = 1.0
IK_TRUNK_WEIGHT = 1.0
IK_POSTURE_WEIGHT = 1e-5
IK_ITERATIONS = 200
IK_DT = 0.01  # [s] (only scales velocity limits, which are off)
IK_TOLERANCE = 1e-5  # [m], [rad]


# -- recipes ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class MeshSole:
    """Step 2, a sole given by the recipe and checked against a foot collision mesh (±1 mm).

    Attributes:
        sole: The sole the model uses (mm-rounded mesh bounds).
        mesh: The foot collision mesh, relative to the meshes folder.
        sole_joint: URDF fixed joint from the ankle to the sole link, checked at ``depth``.
    """

    sole: Sole
    mesh: str
    sole_joint: str

    def derive(self, urdf: str, meshdir: Path, ankle_bodies: Mapping[Side, str]) -> Sole:
        """The recipe's sole, once the mesh and the URDF confirm it."""
        lo, hi = stl_bounds(meshdir / self.mesh)
        measured = {"x_min": lo[0], "x_max": hi[0], "half_width": hi[1], "depth": -lo[2]}
        logger.info("foot mesh bounds: %s", {k: round(float(v), 4) for k, v in measured.items()})
        for key, value in measured.items():
            if abs(getattr(self.sole, key) - value) > 1e-3:
                raise SteprotError(
                    f"sole {key}={getattr(self.sole, key)} but the mesh says {value}"
                )
        match = re.search(rf'{self.sole_joint}".*?xyz="([^"]+)"', urdf, re.S)
        if match is None or abs(float(match.group(1).split()[2]) + self.sole.depth) > 1e-6:
            raise SteprotError(f"{self.sole_joint} is not the sole depth below the ankle")
        return self.sole


@dataclass(frozen=True)
class SphereSole:
    """Step 2, a sole spanning the contact spheres of the ankle bodies' collision model.

    On a flat floor each sphere touches at the point below its centre, so the support polygon
    of that collision model is the convex hull of the sphere centres; the sole is its bounding
    rectangle, with the sole plane at the spheres' bottom. Values are rounded to the mm.
    """

    def derive(self, urdf: str, meshdir: Path, ankle_bodies: Mapping[Side, str]) -> Sole:
        """The sole from the URDF's spheres; left and right must agree."""
        soles = [_sphere_sole(ET.fromstring(urdf), ankle_bodies[side]) for side in SIDES]
        if soles[0] != soles[1]:
            raise SteprotError(f"left and right soles differ: {soles}")
        return soles[0]


def _sphere_sole(robot: ET.Element, link_name: str) -> Sole:
    spheres = []
    for link in robot.iter("link"):
        if link.get("name") != link_name:
            continue
        for collision in link.iter("collision"):
            sphere = collision.find("geometry/sphere")
            origin = collision.find("origin")
            if sphere is None or origin is None:
                raise SteprotError(f"{link_name} has a collision geometry that is not a sphere")
            xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
            spheres.append((*xyz, float(sphere.get("radius", "0"))))
    if len(spheres) < 3:
        raise SteprotError(f"{link_name} has {len(spheres)} contact spheres, a sole needs 3")
    s = np.array(spheres)  # (n, 4): x, y, z, radius
    logger.info("%s contact spheres (x, y, z, r): %s", link_name, s.tolist())
    return Sole(
        x_min=round(float(s[:, 0].min()), 3),
        x_max=round(float(s[:, 0].max()), 3),
        half_width=round(float(np.abs(s[:, 1]).max()), 3),
        depth=round(float(-(s[:, 2] - s[:, 3]).min()), 3),
    )


@dataclass(frozen=True)
class SrdfStand:
    """Step 8, the stand pose from an SRDF group state, made flat and centred by the IK.

    Attributes:
        srdf: The SRDF, relative to the robot's data folder.
        state: The group state's name.
    """

    srdf: str
    state: str

    def start(self, data_dir: Path, joint_names: list[str]) -> dict[str, float]:
        """The group state's joint values [rad]."""
        root = ET.parse(data_dir / self.srdf).getroot()
        for state in root.iter("group_state"):
            if state.get("name") == self.state:
                return {
                    j.get("name", ""): float(j.get("value", "0"))
                    for j in state.iter("joint")
                    if j.get("name") != "root_joint"
                }
        raise SteprotError(f"no {self.state} group_state in {data_dir / self.srdf}")

    @property
    def com_height(self) -> float | None:
        """Keep the group state's CoM height above the soles."""
        return None

    @property
    def rounds(self) -> int:
        """IK rounds: one, the posture target is the group state."""
        return 1

    def fixed_joints(self, legs: tuple[str, ...], joint_names: list[str]) -> list[str]:
        """Joints the IK keeps at the start pose: none, every joint follows the IK."""
        return []


@dataclass(frozen=True)
class ComputedStand:
    """Step 8, a stand pose computed by the IK: a start posture and a CoM height.

    Attributes:
        posture: Joint values of the start posture (and the IK's posture target) [rad];
            joints not named are 0.
        com_height: CoM height above the soles the IK brings the pose to [m].
        rounds: IK rounds at most, each restarting the posture target from the last pose.
    """

    posture: Mapping[str, float]
    com_height: float
    rounds: int = 10

    def start(self, data_dir: Path, joint_names: list[str]) -> dict[str, float]:
        """The start posture, every joint named."""
        if unknown := sorted(set(self.posture) - set(joint_names)):
            raise SteprotError(f"stand posture names unknown joints {unknown}")
        return {name: float(self.posture.get(name, 0.0)) for name in joint_names}

    def fixed_joints(self, legs: tuple[str, ...], joint_names: list[str]) -> list[str]:
        """Joints the IK keeps at the start posture: all but the legs'.

        With the upper body fixed, the legs and the base (18 coordinates) meet the feet, the
        CoM and the trunk (18 equations): the pose is the tasks' alone, not a compromise with
        the posture (free, the IK leant the torso 0.31 rad forward to move the CoM).
        """
        return [n for n in joint_names if n not in legs]


@dataclass(frozen=True)
class JointGroup:
    """Joints sharing one servo stiffness and one armature.

    Attributes:
        name: Group label (the servo comment of the MJCF).
        joints: URDF joint names.
        kp: Position-servo stiffness [N·m/rad]; damping ratio 1.
        armature: Reflected rotor inertia added to each joint [kg·m²].
    """

    name: str
    joints: tuple[str, ...]
    kp: float
    armature: float


@dataclass(frozen=True)
class Frame:
    """A massless fixed frame added to the Placo URDF (identity rotation)."""

    name: str
    parent: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Recipe:
    """Everything the builder needs to know about one robot.

    Attributes:
        name: Folder under robots/ and file stem (``<name>.xml``, ``<name>_placo.urdf``).
        label: Name shown in outputs (robot.toml ``name``).
        data_dir: The robot's folder in example-robot-data's ``robots/``.
        urdf: The source URDF, relative to ``data_dir``.
        groups: Joint groups, covering every revolute joint once.
        legs: The 12 leg joints, left leg first, each from hip to ankle.
        knees: The knee joints, left first.
        hip_yaws: The hip yaw joints, left first.
        sole: How the sole is derived (step 2).
        stand: Where the stand pose comes from (step 8).
        free_joint: Name of the free joint on the base.
        base_body: The floating base link (the trunk frame coincides with it).
        ankle_bodies: The links carrying the soles.
        payload_body: The body a carried payload is attached to.
        imu_site: The IMU's site on the base.
        imu_pos: The IMU site's position in the base frame [m] (axes the base's).
        frames: Frames added to the Placo URDF after the feet and the trunk.
        copyright: The Placo URDF header's copyright note.
        loader: Who sets the mesh folder at load time (the MJCF header).
        write_robot_toml: Write robot.toml (else only check it, when it exists).
    """

    name: str
    label: str
    data_dir: str
    urdf: str
    groups: tuple[JointGroup, ...]
    legs: tuple[str, ...]
    knees: tuple[str, str]
    hip_yaws: tuple[str, str]
    sole: MeshSole | SphereSole
    stand: SrdfStand | ComputedStand
    free_joint: str
    base_body: str
    ankle_bodies: Mapping[Side, str]
    payload_body: str
    imu_site: str
    imu_pos: tuple[float, float, float]
    frames: tuple[Frame, ...]
    copyright: str
    loader: str
    write_robot_toml: bool

    @property
    def mesh_prefix(self) -> str:
        """How the URDF names its meshes, up to their path in the meshes folder."""
        return f"package://example-robot-data/robots/{self.data_dir}/meshes/"

    @property
    def mjcf_name(self) -> str:
        """The MJCF's file name."""
        return f"{self.name}.xml"

    @property
    def placo_name(self) -> str:
        """The Placo URDF's file name."""
        return f"{self.name}_placo.urdf"

    def sensor_name(self, kind: str) -> str:
        """Name of the IMU sensor of one kind (``quat``, ``gyro``, ``accel``)."""
        return f"{self.imu_site}_{kind}"

    def gains_text(self) -> str:
        """The servo stiffness per group, as the MJCF header states it."""
        return "ServoGains(" + ", ".join(f"{g.name}={g.kp!r}" for g in self.groups) + ")"


def _talos_joints(part: str, count: int) -> tuple[str, ...]:
    return tuple(f"{part}_{side.label}_{i}_joint" for side in SIDES for i in range(1, count + 1))


TALOS = Recipe(
    name="talos",
    label="Talos",
    data_dir="talos_data",
    urdf="robots/talos_reduced.urdf",
    # kp 30000 on legs and torso is what single-support gaits needed (robots/talos/README.md);
    # arms and head only hold their pose.
    groups=(
        JointGroup("legs", _talos_joints("leg", 6), 30000.0, 0.1),
        JointGroup("torso", ("torso_1_joint", "torso_2_joint"), 30000.0, 0.1),
        JointGroup("arms", _talos_joints("arm", 7), 2000.0, 0.1),
        JointGroup("head", ("head_1_joint", "head_2_joint"), 300.0, 0.1),
        JointGroup("gripper", ("gripper_left_joint", "gripper_right_joint"), 100.0, 0.1),
    ),
    legs=_talos_joints("leg", 6),
    knees=("leg_left_4_joint", "leg_right_4_joint"),
    hip_yaws=("leg_left_1_joint", "leg_right_1_joint"),
    sole=MeshSole(
        sole=Sole(x_min=-0.116, x_max=0.105, half_width=0.067, depth=0.107),
        mesh="v2/ankle_X_collision.stl",
        sole_joint="leg_left_sole_fix_joint",
    ),
    stand=SrdfStand(srdf="srdf/talos.srdf", state="half_sitting"),
    free_joint="root",
    base_body="base_link",
    ankle_bodies={Side.LEFT: "leg_left_6_link", Side.RIGHT: "leg_right_6_link"},
    payload_body="torso_2_link",
    imu_site="base_imu",
    imu_pos=(0.0, 0.0, 0.0),
    frames=(
        # Placo's HumanoidRobot measures the leg spacing from these (else it warns) ...
        Frame("left_hip_yaw", "leg_left_1_link"),
        Frame("right_hip_yaw", "leg_right_1_link"),
        # ... and the head's pan/tilt and camera heights from these (else it warns).
        Frame("head_base", "head_1_link"),
        Frame("head_pitch", "head_2_link"),
        Frame("camera", "rgbd_link"),
    ),
    copyright="Original copyright: PAL Robotics (see README.md).",
    loader="steprot.plants.mujoco.robot.RobotModel.load_spec",
    write_robot_toml=False,
)

# G1's actuator families: reflected rotor inertia J_m (N1 N2)² + J_1 N2² + J_2 of their
# two-stage planetary gearboxes [kg·m²], the values Unitree's own training configurations and
# MuJoCo Menagerie's g1.xml use. The ankles and the waist's roll/pitch are driven by two 5020
# motors through a parallel linkage, hence twice the 5020 value.
ARMATURE_7520_14 = 0.010177520  # hip pitch, hip yaw, waist yaw (88 N·m)
ARMATURE_7520_22 = 0.025101925  # hip roll, knee (139 N·m)
ARMATURE_5020 = 0.003609725  # shoulders, elbows, wrist roll (25 N·m)
ARMATURE_4010 = 0.00425  # wrist pitch and yaw (5 N·m)


def _g1_joints(*names: str) -> tuple[str, ...]:
    return tuple(f"{side.label}_{n}_joint" for side in SIDES for n in names)


G1_LEG_JOINTS = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
G1 = Recipe(
    name="g1",
    label="G1",
    data_dir="g1_description",
    urdf="urdf/g1_29dof_rev_1_0.urdf",
    # Stiffness (robots/g1/README.md, gains): kp 10000 hips and knees, 3000 ankles is what held
    # single support (3000/1000 tipped back onto both feet in the 0.63 m probe); the upper body
    # only holds its pose.
    # Armature: the motor families above.
    groups=(
        JointGroup("hips_yaw_pitch", _g1_joints("hip_pitch", "hip_yaw"), 10000.0, ARMATURE_7520_14),
        JointGroup("hips_roll_knees", _g1_joints("hip_roll", "knee"), 10000.0, ARMATURE_7520_22),
        JointGroup("ankles", _g1_joints("ankle_pitch", "ankle_roll"), 3000.0, 2.0 * ARMATURE_5020),
        JointGroup("waist_yaw", ("waist_yaw_joint",), 10000.0, ARMATURE_7520_14),
        JointGroup(
            "waist_roll_pitch",
            ("waist_roll_joint", "waist_pitch_joint"),
            3000.0,
            2.0 * ARMATURE_5020,
        ),
        JointGroup(
            "arms",
            _g1_joints("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_roll"),
            300.0,
            ARMATURE_5020,
        ),
        JointGroup("wrists", _g1_joints("wrist_pitch", "wrist_yaw"), 50.0, ARMATURE_4010),
    ),
    legs=_g1_joints(*G1_LEG_JOINTS),
    knees=("left_knee_joint", "right_knee_joint"),
    hip_yaws=("left_hip_yaw_joint", "right_hip_yaw_joint"),
    sole=SphereSole(),
    stand=ComputedStand(
        posture={
            **{f"{s}_hip_pitch_joint": -0.3 for s in ("left", "right")},
            **{f"{s}_knee_joint": 0.6 for s in ("left", "right")},
            **{f"{s}_ankle_pitch_joint": -0.3 for s in ("left", "right")},
            "left_shoulder_roll_joint": 0.2,
            "right_shoulder_roll_joint": -0.2,
            **{f"{s}_elbow_joint": 1.2 for s in ("left", "right")},
        },
        com_height=0.66,
    ),
    free_joint="floating_base",
    base_body="pelvis",
    ankle_bodies={Side.LEFT: "left_ankle_roll_link", Side.RIGHT: "right_ankle_roll_link"},
    payload_body="torso_link",
    imu_site="pelvis_imu",
    imu_pos=(0.04525, 0.0, -0.08339),  # the URDF's imu_in_pelvis frame (axes the pelvis')
    frames=(
        Frame("left_hip_yaw", "left_hip_yaw_link"),
        Frame("right_hip_yaw", "right_hip_yaw_link"),
        Frame("head_base", "head_link"),
        Frame("head_pitch", "head_link"),
        Frame("camera", "d435_link"),
    ),
    copyright="Original: Unitree Robotics, BSD-3-Clause (see README.md).",
    loader="steprot.plants.mujoco.robot.RobotModel.load_spec",
    write_robot_toml=True,
)

RECIPES: dict[str, Recipe] = {r.name: r for r in (TALOS, G1)}

IMU_SENSORS: dict[str, mujoco.mjtSensor] = {
    "quat": mujoco.mjtSensor.mjSENS_FRAMEQUAT,
    "gyro": mujoco.mjtSensor.mjSENS_GYRO,
    "accel": mujoco.mjtSensor.mjSENS_ACCELEROMETER,
}


# -- 1. sources -------------------------------------------------------------------------------


def example_robot_data_dir(recipe: Recipe) -> Path:
    """The installed example-robot-data folder of one robot (``.../robots/<data_dir>``).

    Raises:
        SteprotError: example-robot-data, or this robot's URDF in it, is not installed.
    """
    data_dir = installed_robots_dir() / recipe.data_dir
    if not (data_dir / recipe.urdf).is_file():
        raise SteprotError(
            f"example-robot-data has no {recipe.data_dir}/{recipe.urdf} (in {data_dir}); "
            "`pip install 'example-robot-data>=6.0'`."
        )
    return data_dir


def stl_bounds(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds of an STL mesh (binary or ASCII) [m], two arrays of shape (3,)."""
    raw = path.read_bytes()
    if raw[:5] == b"solid" and b"facet" in raw[:512]:
        verts = np.array(
            [
                [float(v) for v in line.split()[1:4]]
                for line in raw.decode().splitlines()
                if line.strip().startswith("vertex")
            ]
        )
    else:
        (n,) = struct.unpack("<I", raw[80:84])
        dtype = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
        verts = np.frombuffer(raw[84 : 84 + 50 * n], dtype=dtype)["v"].reshape(-1, 3)
    return verts.min(axis=0), verts.max(axis=0)


def revolute_joints(urdf: str) -> dict[str, float]:
    """Effort limit of every revolute joint of a URDF, in file order [N·m]."""
    return {
        j.get("name", ""): float(lim.get("effort", "0"))
        for j in ET.fromstring(urdf).iter("joint")
        if (lim := j.find("limit")) is not None and j.get("type") == "revolute"
    }


def check_groups(recipe: Recipe, effort: Mapping[str, float]) -> None:
    """Every revolute joint in exactly one group, the legs among them."""
    grouped = [j for g in recipe.groups for j in g.joints]
    if sorted(grouped) != sorted(effort):
        raise SteprotError(
            f"{recipe.name}: joint groups {sorted(set(grouped) ^ set(effort))} do not match "
            "the URDF's revolute joints (each once)"
        )
    if len(recipe.legs) != 12 or not set(recipe.legs) <= set(effort):
        raise SteprotError(f"{recipe.name}: legs must be 12 revolute joints: {recipe.legs}")


# -- 3. Placo URDF ----------------------------------------------------------------------------


def _add_fixed_frame(robot: ET.Element, name: str, parent: str, xyz: np.ndarray) -> None:
    ET.SubElement(robot, "link", name=name)
    joint = ET.SubElement(robot, "joint", name=f"{name}_frame_joint", type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=name)
    ET.SubElement(joint, "origin", xyz=" ".join(f"{v:.6g}" for v in xyz), rpy="0 0 0")


def build_placo_urdf(recipe: Recipe, urdf: str, sole: Sole, source: str) -> str:
    """Strip meshes and Gazebo/transmission tags; add the frames Placo reads (feet, trunk, …)."""
    robot = ET.fromstring(urdf)
    for link_element in robot.findall("link"):
        for tag in ("visual", "collision"):
            for child in link_element.findall(tag):
                link_element.remove(child)
    for tag in ("gazebo", "transmission"):
        for child in robot.findall(tag):
            robot.remove(child)
    for side in SIDES:
        _add_fixed_frame(robot, FOOT_FRAMES[side], recipe.ankle_bodies[side], sole.p_ankle_center)
    _add_fixed_frame(robot, TRUNK_FRAME, recipe.base_body, np.zeros(3))
    for frame in recipe.frames:
        _add_fixed_frame(robot, frame.name, frame.parent, np.array(frame.xyz))
    ET.indent(robot)
    header = (
        f"<!-- Generated by scripts/build_robot.py from {source}; do not edit.\n"
        "     Meshes stripped; left_foot/right_foot = sole centre on the sole plane,\n"
        f"     trunk = {recipe.base_body}. {recipe.copyright} -->\n"
    )
    return '<?xml version="1.0"?>\n' + header + ET.tostring(robot, encoding="unicode") + "\n"


# -- 4.-8. MJCF -------------------------------------------------------------------------------


def import_urdf(recipe: Recipe, urdf: str, meshdir: Path) -> mujoco.MjSpec:
    """Step 4: MuJoCo's URDF import, keeping visual meshes and every link as a body."""
    urdf = urdf.replace(recipe.mesh_prefix, "")  # mesh paths relative to the meshes folder
    compiler = (
        '<mujoco><compiler discardvisual="false" fusestatic="false" strippath="false"'
        ' balanceinertia="true"/></mujoco>'
    )
    urdf = re.sub(r"(<robot[^>]*>)", r"\1" + compiler, urdf, count=1)
    spec = mujoco.MjSpec.from_string(urdf)
    spec.meshdir = str(meshdir)
    return spec


def edit_geoms(recipe: Recipe, spec: mujoco.MjSpec, sole: Sole) -> None:
    """Step 5: visual meshes in group 2, collision geoms floor-only, box soles."""
    ankles = set(recipe.ankle_bodies.values())
    for geom in list(spec.geoms):
        visual = geom.contype == 0 and geom.conaffinity == 0
        if geom.parent.name in ankles and not visual:
            spec.delete(geom)  # a box replaces the foot's collision geoms
            continue
        geom.group = 2 if visual else 3
        geom.contype, geom.conaffinity = (0, 0) if visual else BODY_BITS
        geom.rgba = [0.75, 0.75, 0.78, 1.0] if visual else [0.6, 0.3, 0.3, 0.4]
        geom.density = 0.0  # the URDF inertials are the mass model
    centre = sole.p_ankle_center
    for side in SIDES:
        ankle = spec.body(recipe.ankle_bodies[side])
        ankle.add_geom(
            name=SOLE_GEOMS[side],
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * sole.length, sole.half_width, 0.5 * sole.thickness],
            pos=[centre[0], 0.0, centre[2] + 0.5 * sole.thickness],
            contype=SOLE_BITS[0],
            conaffinity=SOLE_BITS[1],
            condim=3,
            friction=list(SOLE_FRICTION),
            density=0.0,
            group=3,
            rgba=[0.2, 0.2, 0.25, 1.0],
        )
        ankle.add_site(name=FOOT_FRAMES[side], pos=list(centre), size=[0.01, 0.01, 0.01])


def actuated_joints(spec: mujoco.MjSpec) -> list[str]:
    """The hinge joints in kinematic-tree order: the actuator order."""
    return [j.name for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]


def add_actuators(recipe: Recipe, spec: mujoco.MjSpec, effort: Mapping[str, float]) -> None:
    """Step 6: floating base, armature, position servos with the URDF effort limits."""
    spec.body(recipe.base_body).add_freejoint(name=recipe.free_joint)
    group_of = {j: g for g in recipe.groups for j in g.joints}
    for name in actuated_joints(spec):  # actuator order = joint order
        group = group_of[name]
        joint = spec.joint(name)
        joint.armature = group.armature
        act = spec.add_actuator(
            name=name.removesuffix("_joint"), target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        act.set_to_position(kp=group.kp, dampratio=DAMPRATIO)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(joint.range)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-effort[name], effort[name]]


def add_imu(recipe: Recipe, spec: mujoco.MjSpec) -> None:
    """Step 7a: an IMU on the base: orientation, angular rate, linear acceleration.

    The estimator (steprot/plants/wholebody/estimator.py) reads it with the joint encoders.
    """
    imu = spec.body(recipe.base_body).add_site(name=recipe.imu_site, size=[0.01, 0.01, 0.01])
    if any(recipe.imu_pos):
        imu.pos = list(recipe.imu_pos)
    for kind, sensor_type in IMU_SENSORS.items():
        spec.add_sensor(
            name=recipe.sensor_name(kind),
            type=sensor_type,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=recipe.imu_site,
        )


def set_options(recipe: Recipe, spec: mujoco.MjSpec) -> None:
    """Step 7: integrator, timestep, friction cone."""
    spec.option.timestep = 0.002
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # MuJoCo's default pyramidal cone (impratio 1) lets a loaded sole creep in yaw well
    # inside Coulomb's cone: standing Talos turned 1.6° in 1 s under a 20 N·m yaw moment,
    # and in single support on an edge the stance sole spun at 20°/s under 30 N·m. Harder
    # friction (elliptic cone, impratio 10) cuts the creep 16-fold (robots/talos/README.md).
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = IMPRATIO
    spec.modelname = recipe.name


def stand_pose(
    recipe: Recipe, placo_urdf: Path, start: Mapping[str, float], joint_order: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Step 8: the start pose moved so that the soles are flat and the CoM is above them.

    The feet keep the start pose's spacing, symmetric about the world origin on z = 0; the
    CoM goes above their centre at the start pose's height above the soles, or at the
    recipe's. The IK is steprot.plants.wholebody.ik.WholeBodyIK's (same tasks, weights and
    order), so that Talos's keyframe stays what that IK gave.

    Returns:
        The MuJoCo free-joint pose (x, y, z, qw, qx, qy, qz), (7,), and the joint positions
        in actuator order, (n_actuators,).
    """
    robot = placo.HumanoidRobot(str(placo_urdf))
    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(False)
    solver.enable_joint_limits(True)
    solver.enable_velocity_limits(False)
    robot.update_kinematics()
    foot_tasks = {}
    for side, frame in FOOT_FRAMES.items():
        task = solver.add_frame_task(frame, robot.get_T_world_frame(frame))
        task.configure(frame, "hard", 1.0, 1.0)
        foot_tasks[side] = task
    com_task = solver.add_com_task(robot.com_world())
    com_task.configure("com", "soft", IK_COM_WEIGHT)
    trunk_task = solver.add_orientation_task(TRUNK_FRAME, np.eye(3))
    trunk_task.configure("trunk", "soft", IK_TRUNK_WEIGHT)
    posture_task = solver.add_joints_task()
    posture_task.configure("posture", "soft", IK_POSTURE_WEIGHT)
    q_index = np.array([robot.get_joint_offset(n) for n in joint_order], dtype=int)
    posture_task.set_joints(
        dict(zip(joint_order, map(float, np.asarray(robot.state.q)[q_index]), strict=True))
    )
    for name, value in start.items():
        robot.set_joint(name, float(value))
    robot.update_kinematics()
    posture_task.set_joints({str(k): float(v) for k, v in start.items()})
    for name in recipe.stand.fixed_joints(recipe.legs, joint_order):
        solver.mask_dof(name)

    p_left = np.array(robot.get_T_world_frame(FOOT_FRAMES[Side.LEFT]))[:3, 3]
    p_right = np.array(robot.get_T_world_frame(FOOT_FRAMES[Side.RIGHT]))[:3, 3]
    half_spacing = 0.5 * (p_left[1] - p_right[1])
    com_height = recipe.stand.com_height
    if com_height is None:
        com_height = np.array(robot.com_world())[2] - 0.5 * (p_left[2] + p_right[2])
    targets = {Side.LEFT: np.eye(4), Side.RIGHT: np.eye(4)}
    targets[Side.LEFT][1, 3] = half_spacing
    targets[Side.RIGHT][1, 3] = -half_spacing
    p_world_com = np.array([0.0, 0.0, com_height])
    for _ in range(recipe.stand.rounds):
        for _ in range(IK_ITERATIONS):
            for side, T in targets.items():
                foot_tasks[side].T_world_frame = T
            com_task.target_world = p_world_com
            trunk_task.R_world_frame = np.eye(3)
            solver.dt = IK_DT
            solver.solve(True)
            robot.update_kinematics()
        residuals = [
            float(np.linalg.norm(np.array(robot.get_T_world_frame(FOOT_FRAMES[s])) - T))
            for s, T in targets.items()
        ]
        residuals.append(float(np.linalg.norm(np.array(robot.com_world()) - p_world_com)))
        logger.info("stand pose IK residuals (left, right foot, CoM): %s", residuals)
        if max(residuals) <= IK_TOLERANCE:
            break
        # The posture target pulls the CoM off its target: restart from where it got to.
        q = np.asarray(robot.state.q)
        posture_task.set_joints(dict(zip(joint_order, map(float, q[q_index]), strict=True)))
    else:
        raise SteprotError(f"stand pose IK did not converge: residuals {residuals}")
    q = np.asarray(robot.state.q)
    return np.concatenate([q[:3], q[6:7], q[3:6]]), q[q_index]


def build_mjcf(
    recipe: Recipe,
    urdf: str,
    meshdir: Path,
    sole: Sole,
    effort: Mapping[str, float],
    stand: tuple[np.ndarray, np.ndarray],
    comment: str,
) -> str:
    """Steps 4-9: import, edit, add the keyframe, write with relative mesh paths."""
    spec = import_urdf(recipe, urdf, meshdir)
    edit_geoms(recipe, spec, sole)
    add_actuators(recipe, spec, effort)
    add_imu(recipe, spec)
    set_options(recipe, spec)
    base_qpos, joint_qpos = stand
    model = spec.compile()
    qpos = model.qpos0.copy()
    qpos[:7] = base_qpos
    qpos[[model.joint(n).qposadr[0] for n in actuated_joints(spec)]] = joint_qpos
    spec.add_key(name=STAND_KEYFRAME, qpos=list(qpos), ctrl=list(joint_qpos))
    spec.comment = comment
    # to_xml recompiles (so it needs the meshes); drop the absolute meshdir afterwards: the
    # loader sets it from the installed example-robot-data.
    xml = spec.to_xml().replace(f' meshdir="{meshdir}/"', "").replace(f' meshdir="{meshdir}"', "")
    if str(meshdir) in xml:
        raise SteprotError("an absolute mesh path is left in the MJCF")
    # to_xml prints 6 significant digits: 10 µm on the base height. Rewrite the keyframe.
    key = f'<key name="{STAND_KEYFRAME}" qpos="{_floats(qpos)}" ctrl="{_floats(joint_qpos)}"/>'
    xml, count = re.subn(rf'<key name="{STAND_KEYFRAME}"[^>]*/>', key, xml)
    if count != 1:
        raise SteprotError("cannot find the stand keyframe in the written MJCF")
    final = mujoco.MjSpec.from_string(xml)
    final.meshdir = str(meshdir)
    check_stand(recipe, final.compile())
    return xml


def _floats(values: np.ndarray) -> str:
    return " ".join(f"{v:.12g}" for v in values)


def check_stand(recipe: Recipe, model: mujoco.MjModel) -> None:
    """Step 9: at ``stand`` both sole boxes lie flat on z = 0 and the CoM is above them."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(STAND_KEYFRAME).id)
    mujoco.mj_forward(model, data)
    p_world_feet = []
    for side in SIDES:
        site = data.site(FOOT_FRAMES[side])
        if abs(site.xpos[2]) > 1e-6 or abs(site.xmat[8] - 1.0) > 1e-9:
            raise SteprotError(f"{side.label} sole not flat on the floor: {site.xpos}, {site.xmat}")
        p_world_feet.append(site.xpos.copy())
    p_world_com = data.subtree_com[model.body(recipe.base_body).id]
    centre = 0.5 * (p_world_feet[0] + p_world_feet[1])
    if np.linalg.norm(p_world_com[:2] - centre[:2]) > 1e-5:
        raise SteprotError(f"CoM {p_world_com} not above the feet centre {centre}")
    logger.info("stand: CoM %s, %.4f m above the soles", p_world_com, p_world_com[2])


# -- 10. robot.toml ---------------------------------------------------------------------------


def robot_toml(recipe: Recipe, sole: Sole) -> str:
    """The names and geometry steprot reads for this robot, as robot.toml."""

    def names(values: tuple[str, ...]) -> str:
        return "[\n" + "".join(f'    "{v}",\n' for v in values) + "]"

    feet = "".join(
        f"[feet.{side.label}]\n"
        f'frame = "{FOOT_FRAMES[side]}"\n'
        f'sole_geom = "{SOLE_GEOMS[side]}"\n'
        f'ankle_body = "{recipe.ankle_bodies[side]}"\n\n'
        for side in SIDES
    )
    return (
        "# The names and geometry steprot reads for this robot (written by"
        " scripts/build_robot.py).\n"
        f'name = "{recipe.label}"\n\n'
        "[files]\n"
        f'mjcf = "{recipe.mjcf_name}"\n'
        f'placo_urdf = "{recipe.placo_name}"\n'
        f'meshes = "{recipe.data_dir}/meshes"  # relative to example-robot-data\'s'
        " share/example-robot-data/robots/\n"
        f'urdf = "{recipe.data_dir}/{recipe.urdf}"  # the meshed URDF the viewer draws\n\n'
        "[model]\n"
        f'free_joint = "{recipe.free_joint}"\n'
        f'base_body = "{recipe.base_body}"\n'
        f'trunk_frame = "{TRUNK_FRAME}"\n'
        f'stand_keyframe = "{STAND_KEYFRAME}"\n'
        f'imu_site = "{recipe.imu_site}"\n'
        f'imu_quat = "{recipe.sensor_name("quat")}"\n'
        f'imu_gyro = "{recipe.sensor_name("gyro")}"\n'
        f'imu_accel = "{recipe.sensor_name("accel")}"\n'
        f'payload_body = "{recipe.payload_body}"\n\n'
        f"{feet}"
        "[sole]  # in the ankle body's frame [m]\n"
        f"x_min = {sole.x_min!r}\n"
        f"x_max = {sole.x_max!r}\n"
        f"half_width = {sole.half_width!r}\n"
        f"depth = {sole.depth!r}  # ankle origin down to the sole plane\n"
        f"thickness = {sole.thickness!r}\n\n"
        "[joints]\n"
        f"legs = {names(recipe.legs)}  # left leg first, each from hip to ankle\n"
        f"knees = {names(recipe.knees)}\n"
        f"hip_yaws = {names(recipe.hip_yaws)}\n"
    )


def check_robot_toml(recipe: Recipe, sole: Sole, path: Path) -> list[str]:
    """Where an existing robot.toml disagrees with the recipe (none if it is absent)."""
    if not path.is_file():
        logger.info("%s does not exist: nothing to compare", path)
        return []
    expected = tomllib.loads(robot_toml(recipe, sole))
    found = tomllib.loads(path.read_text())
    return [
        f"{path}: [{table}] {key} = {found.get(table, {}).get(key)!r}, expected {value!r}"
        for table, entries in expected.items()
        for key, value in (entries.items() if isinstance(entries, dict) else [("", entries)])
        if (found.get(table, {}).get(key) if key else found.get(table)) != value
    ]


# -- main -------------------------------------------------------------------------------------


def build(recipe: Recipe, out: Path) -> dict[str, str]:
    """Build every generated file of one robot; write the Placo URDF (the IK reads it) in out.

    Returns:
        File name → text of each generated file.
    """
    data_dir = example_robot_data_dir(recipe)
    meshdir = data_dir / "meshes"
    urdf = (data_dir / recipe.urdf).read_text()
    source = (
        f"example-robot-data {version('example-robot-data')} "
        f"robots/{recipe.data_dir}/{Path(recipe.urdf).name}"
    )
    effort = revolute_joints(urdf)
    check_groups(recipe, effort)
    sole = recipe.sole.derive(urdf, meshdir, recipe.ankle_bodies)
    logger.info("sole: %s", sole)

    files = {recipe.placo_name: build_placo_urdf(recipe, urdf, sole, source)}
    placo_path = out / recipe.placo_name
    placo_path.write_text(files[recipe.placo_name])
    joint_order = actuated_joints(import_urdf(recipe, urdf, meshdir))
    start = recipe.stand.start(data_dir, joint_order)
    stand = stand_pose(recipe, placo_path, start, joint_order)
    comment = (
        f" Generated by scripts/build_robot.py from {source}; do not edit.\n"
        f"     Servo kp: {recipe.gains_text()}. Meshes resolve against example-robot-data's\n"
        f"     {recipe.data_dir}/meshes, set at load time by {recipe.loader}. "
    )
    files[recipe.mjcf_name] = build_mjcf(recipe, urdf, meshdir, sole, effort, stand, comment)
    if recipe.write_robot_toml:
        files["robot.toml"] = robot_toml(recipe, sole)
    else:
        problems = check_robot_toml(recipe, sole, ROBOTS_DIR / recipe.name / "robot.toml")
        if problems:
            raise SteprotError("robot.toml disagrees with the recipe:\n" + "\n".join(problems))
    return files


def main(argv: list[str] | None = None) -> int:
    """Regenerate (or check) one robot's model files in robots/<name>/."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", choices=sorted(RECIPES), help="the robot to build")
    parser.add_argument("--out", type=Path, help="output folder (default robots/<robot>/)")
    parser.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 if a committed file differs"
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    recipe = RECIPES[args.robot]
    out: Path = args.out if args.out is not None else ROBOTS_DIR / recipe.name
    if args.check:
        with tempfile.TemporaryDirectory() as scratch:
            files = build(recipe, Path(scratch))
        differ = [
            name
            for name, text in files.items()
            if not (out / name).is_file() or (out / name).read_text() != text
        ]
        for name in differ:
            logger.error("%s differs from what scripts/build_robot.py writes", out / name)
        return 1 if differ else 0
    out.mkdir(parents=True, exist_ok=True)
    for name, text in build(recipe, out).items():
        (out / name).write_text(text)
        logger.info("wrote %s", out / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
