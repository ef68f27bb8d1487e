"""The robot model files of robots/ and their builder, scripts/build_robot.py.

The builder regenerates the committed files exactly (``--check``); G1's model agrees with
itself across MuJoCo, Pinocchio and Placo, stands on its servos, and matches its robot.toml.
"""

from __future__ import annotations

import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from types import ModuleType
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
import placo
import pytest
from script_modules import load_script

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
G1_DIR = ROOT / "robots" / "g1"


@pytest.fixture(scope="module")
def builder() -> ModuleType:
    """scripts/build_robot.py as a module (its dataclasses look themselves up by name)."""
    return load_script("build_robot")


@pytest.fixture(scope="module")
def g1_toml() -> dict[str, Any]:
    return tomllib.loads((G1_DIR / "robot.toml").read_text())


@pytest.fixture(scope="module")
def g1_spec(builder: ModuleType) -> mujoco.MjSpec:
    """G1's MJCF with its meshes from the installed example-robot-data, on a floor."""
    spec = mujoco.MjSpec.from_file(str(G1_DIR / "g1.xml"))
    spec.meshdir = str(builder.example_robot_data_dir(builder.G1) / "meshes")
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1], contype=1, conaffinity=3
    )
    return spec


@pytest.fixture(scope="module")
def g1_model(g1_spec: mujoco.MjSpec) -> mujoco.MjModel:
    return g1_spec.compile()


def _stand(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    return data


def _actuated_joints(model: mujoco.MjModel) -> list[str]:
    return [model.joint(model.actuator_trnid[a, 0]).name for a in range(model.nu)]


@pytest.mark.parametrize("robot", ["talos", "g1"])
def test_the_builder_writes_the_committed_files(builder: ModuleType, robot: str) -> None:
    assert builder.main([robot, "--check"]) == 0


def test_check_fails_when_a_committed_file_differs(builder: ModuleType, tmp_path: Path) -> None:
    for name in ("g1.xml", "g1_placo.urdf", "robot.toml"):
        shutil.copy(G1_DIR / name, tmp_path / name)
    assert builder.main(["g1", "--check", "--out", str(tmp_path)]) == 0
    stiffer = (tmp_path / "g1.xml").read_text().replace('gainprm="3000', 'gainprm="3001', 1)
    (tmp_path / "g1.xml").write_text(stiffer)
    assert builder.main(["g1", "--check", "--out", str(tmp_path)]) == 1


def test_g1_has_the_same_joints_and_com_in_mujoco_pinocchio_and_placo(
    g1_model: mujoco.MjModel,
) -> None:
    data = _stand(g1_model)
    joints = _actuated_joints(g1_model)
    assert len(joints) == 29
    p_world_com = data.subtree_com[g1_model.body("pelvis").id]

    urdf = str(G1_DIR / "g1_placo.urdf")
    pin_model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    assert list(pin_model.names)[2:] == joints  # universe, the free flyer, then the joints
    base = data.qpos[:7]
    q = np.concatenate([base[:3], base[4:7], base[3:4], data.qpos[7:]])
    pin_data = pin_model.createData()
    pin_com = pin.centerOfMass(pin_model, pin_data, q)
    assert np.linalg.norm(pin_com - p_world_com) < 0.01
    assert sum(i.mass for i in pin_model.inertias) == pytest.approx(
        g1_model.body_subtreemass[g1_model.body("pelvis").id], rel=1e-6
    )

    robot = placo.HumanoidRobot(urdf)
    assert list(robot.joint_names()) == joints
    robot.state.q = q
    robot.update_kinematics()
    assert np.linalg.norm(np.array(robot.com_world()) - p_world_com) < 0.01


def test_placo_loads_the_g1_urdf_silently(capfd: pytest.CaptureFixture[str]) -> None:
    placo.HumanoidRobot(str(G1_DIR / "g1_placo.urdf"))
    captured = capfd.readouterr()
    assert "WARNING" not in captured.out + captured.err


def test_the_g1_servos_alone_hold_the_stand_keyframe(g1_model: mujoco.MjModel) -> None:
    data = _stand(g1_model)
    z0 = data.qpos[2]
    soles = {g1_model.geom("left_sole").id, g1_model.geom("right_sole").id}
    floor = g1_model.geom("floor").id
    non_foot_contacts = 0
    for _ in range(int(2.0 / g1_model.opt.timestep)):
        mujoco.mj_step(g1_model, data)
        pairs = [{c.geom1, c.geom2} for c in data.contact[: data.ncon]]
        non_foot_contacts += sum(floor in p and not p & soles for p in pairs)
    assert abs(data.qpos[2] - z0) < 0.02
    assert non_foot_contacts == 0


def test_g1_servos_are_within_the_urdf_effort_limits(g1_model: mujoco.MjModel) -> None:
    urdf = ET.parse(G1_DIR / "g1_placo.urdf").getroot()
    effort = {
        j.get("name"): float(j.find("limit").get("effort"))  # type: ignore[union-attr]
        for j in urdf.iter("joint")
        if j.get("type") == "revolute"
    }
    for a, name in enumerate(_actuated_joints(g1_model)):
        assert g1_model.actuator_forcerange[a].tolist() == [-effort[name], effort[name]]


def test_g1_sole_boxes_are_robot_toml_sole(
    g1_model: mujoco.MjModel, g1_toml: dict[str, Any]
) -> None:
    sole = g1_toml["sole"]
    data = _stand(g1_model)
    for side in ("left", "right"):
        feet = g1_toml["feet"][side]
        geom = g1_model.geom(feet["sole_geom"])
        assert int(geom.bodyid[0]) == g1_model.body(feet["ankle_body"]).id
        half = [0.5 * (sole["x_max"] - sole["x_min"]), sole["half_width"], 0.5 * sole["thickness"]]
        np.testing.assert_allclose(geom.size, half, atol=1e-12)
        centre_x = 0.5 * (sole["x_min"] + sole["x_max"])
        bottom = geom.pos[2] - 0.5 * sole["thickness"]
        np.testing.assert_allclose(
            [geom.pos[0], geom.pos[1], bottom], [centre_x, 0, -sole["depth"]]
        )
        # soles touch the floor and each other; the frame is the sole centre, flat on the floor
        assert (int(geom.contype[0]), int(geom.conaffinity[0])) == (1, 1)
        site = data.site(feet["frame"])
        assert abs(site.xpos[2]) < 1e-6 and site.xmat[8] == pytest.approx(1.0)
    other = [
        g
        for g in range(g1_model.ngeom)
        if g1_model.geom_contype[g] and g1_model.geom(g).name not in ("left_sole", "right_sole")
    ]
    assert {g1_model.geom(g).name for g in other if g1_model.geom_conaffinity[g]} == {"floor"}


def test_g1_robot_toml_names_are_in_the_model(
    g1_model: mujoco.MjModel, g1_toml: dict[str, Any]
) -> None:
    m = g1_toml["model"]
    assert g1_model.joint(m["free_joint"]).type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert g1_model.body(m["payload_body"]).id > 0
    imu = g1_model.site(m["imu_site"])
    assert int(imu.bodyid[0]) == g1_model.body(m["base_body"]).id
    for key in ("imu_quat", "imu_gyro", "imu_accel"):
        assert g1_model.sensor(m[key]).objid[0] == imu.id
    legs = g1_toml["joints"]["legs"]
    assert len(legs) == 12 and legs[:6] == [n.replace("right", "left") for n in legs[6:]]
    leg_order = [j for j in _actuated_joints(g1_model) if j in legs]
    assert leg_order == legs  # kinematic order, left leg first
    placo_links = {link.get("name") for link in ET.parse(G1_DIR / "g1_placo.urdf").iter("link")}
    assert {m["trunk_frame"], g1_toml["feet"]["left"]["frame"], "right_foot"} <= placo_links
