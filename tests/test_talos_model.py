"""The generated Talos MJCF: structure, sole geometry, collision filter, standing still."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from robot_fixtures import SIDES, TALOS, TALOS_JOINTS

from steprot.errors import FrameNotFound, SteprotError
from steprot.geometry.constraints import Side
from steprot.plants.mujoco import robot as robot_model
from steprot.plants.mujoco.world import FLOOR_GEOM, World, build_world


def test_structure(talos_world_model: mujoco.MjModel) -> None:
    model = talos_world_model
    assert model.nu == 32
    assert tuple(model.actuator(a).name for a in range(model.nu)) == tuple(
        robot_model.actuator_name(j) for j in TALOS_JOINTS
    )
    assert robot_model.actuated_joint_names(model) == TALOS_JOINTS
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.jnt_type[model.joint(TALOS.names.free_joint).id] == mujoco.mjtJoint.mjJNT_FREE
    assert (
        model.body(model.jnt_bodyid[model.joint(TALOS.names.free_joint).id]).name
        == TALOS.names.base_body
    )
    legs = TALOS.leg_qpos_indices(model)
    assert len(set(legs)) == 12 and min(legs) >= 7
    dofs = robot_model.joint_dof_indices(model, TALOS_JOINTS)
    np.testing.assert_allclose(model.dof_armature[dofs], 0.1)
    assert model.body_subtreemass[model.body(TALOS.names.base_body).id] == pytest.approx(
        90.27, abs=0.01
    )


def test_servos_use_urdf_effort_limits(talos_world_model: mujoco.MjModel) -> None:
    model = talos_world_model
    urdf = TALOS.urdf_path()
    effort = {
        j.get("name"): float(j.find("limit").get("effort"))  # type: ignore[union-attr]
        for j in ET.parse(urdf).getroot().iter("joint")
        if j.get("type") == "revolute"
    }
    for a, joint in enumerate(TALOS_JOINTS):
        np.testing.assert_allclose(model.actuator_forcerange[a], [-effort[joint], effort[joint]])
        assert model.actuator_forcelimited[a]
    legs = robot_model.actuator_ids(model, [robot_model.actuator_name(j) for j in TALOS.leg_joints])
    np.testing.assert_allclose(model.actuator_gainprm[legs, 0], 30000.0)
    np.testing.assert_allclose(model.actuator_biasprm[legs, 1], -30000.0)


def test_sole_geometry(talos_world_model: mujoco.MjModel) -> None:
    model = talos_world_model
    assert TALOS.sole.length == pytest.approx(0.221)
    assert TALOS.sole.width == pytest.approx(0.134)
    for side, geom_id in TALOS.sole_geom_ids(model).items():
        geom = model.geom(geom_id)
        assert model.body(geom.bodyid[0]).name == TALOS.ankle_bodies[side]
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_BOX
        np.testing.assert_allclose(geom.pos[0] + geom.size[0], TALOS.sole.x_max)
        np.testing.assert_allclose(geom.pos[0] - geom.size[0], TALOS.sole.x_min)
        np.testing.assert_allclose(geom.size[1], TALOS.sole.half_width)
        np.testing.assert_allclose(geom.pos[2] - geom.size[2], -TALOS.sole.depth)
        site = model.site(TALOS.foot_frames[side])
        np.testing.assert_allclose(site.pos, TALOS.sole.p_ankle_center)


def test_mesh_paths_are_relative_and_meshes_not_copied() -> None:
    root = ET.parse(TALOS.mjcf_path).getroot()
    files = [m.get("file", "") for m in root.iter("mesh")]
    assert files and not any(Path(f).is_absolute() for f in files)
    assert all(c.get("meshdir") is None for c in root.iter("compiler"))
    copied = [p for p in TALOS.folder.rglob("*") if p.suffix.lower() in {".stl", ".dae", ".obj"}]
    assert copied == []
    urdf = TALOS.placo_urdf_path.read_text()
    assert "<mesh" not in urdf and "package://" not in urdf


def _can_collide(model: mujoco.MjModel, g1: int, g2: int) -> bool:
    return bool(
        (model.geom_contype[g1] & model.geom_conaffinity[g2])
        or (model.geom_contype[g2] & model.geom_conaffinity[g1])
    )


def test_only_the_soles_collide_with_each_other(talos_world_model: mujoco.MjModel) -> None:
    model = talos_world_model
    floor = model.geom(FLOOR_GEOM).id
    soles = sorted(TALOS.sole_geom_ids(model).values())
    robot = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    pairs = {
        (a, b) for i, a in enumerate(robot) for b in robot[i + 1 :] if _can_collide(model, a, b)
    }
    assert pairs == {tuple(soles)}
    assert all(_can_collide(model, s, floor) for s in soles)
    visual = [g for g in robot if model.geom_group[g] == 2]
    assert visual and all(not _can_collide(model, g, floor) for g in visual)


def test_stand_keyframe_is_flat_with_com_above_feet(talos_world: World) -> None:
    data = talos_world.data
    feet = [data.site(TALOS.foot_frames[s]) for s in SIDES]
    for foot in feet:
        assert foot.xpos[2] == pytest.approx(0.0, abs=1e-6)
        np.testing.assert_allclose(foot.xmat.reshape(3, 3), np.eye(3), atol=1e-6)
    centre = 0.5 * (feet[0].xpos + feet[1].xpos)
    p_world_com = data.subtree_com[talos_world.model.body(TALOS.names.base_body).id]
    np.testing.assert_allclose(p_world_com[:2], centre[:2], atol=1e-5)
    assert p_world_com[2] == pytest.approx(0.877, abs=0.001)


def test_stands_still_for_two_seconds(talos_world: World) -> None:
    model, data = talos_world.model, talos_world.data
    floor = model.geom(FLOOR_GEOM).id
    soles = set(TALOS.sole_geom_ids(model).values())
    z_base = data.qpos[2]
    non_foot_contacts = 0
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        for contact in data.contact[: data.ncon]:
            geoms = {contact.geom1, contact.geom2}
            if floor in geoms and not geoms & soles:
                non_foot_contacts += 1
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert non_foot_contacts == 0
    assert abs(data.qpos[2] - z_base) < 2e-3
    assert np.abs(data.qvel).max() < 1e-3
    touching = {g for c in data.contact[: data.ncon] for g in (c.geom1, c.geom2)}
    assert soles <= touching


def sole_turn(world: World, moment: float) -> float:
    """Largest sole yaw change [°] over 1 s of ``moment`` [N·m] about z on the base.

    Standing at the keyframe for 0.5 s first, with the model's friction as it is.
    """
    model, data = world.model, world.data
    world.reset()
    soles = list(TALOS.sole_geom_ids(model).values())
    base = model.body(TALOS.names.base_body).id

    def yaws() -> np.ndarray:
        return np.array([math.atan2(data.geom_xmat[g][3], data.geom_xmat[g][0]) for g in soles])

    for _ in range(round(0.5 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    before = yaws()
    data.xfrc_applied[base, 5] = moment
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    data.xfrc_applied[base, 5] = 0.0
    turned = np.angle(np.exp(1j * (yaws() - before)))
    return float(np.degrees(np.abs(turned)).max())


def test_loaded_soles_do_not_creep_under_a_yaw_moment(talos_world: World) -> None:
    """Friction holds a moment well inside its limit (robots/talos/README.md, step 7).

    40 N·m about the vertical on the standing robot, for 1 s. MuJoCo's default pyramidal cone,
    which breaks loose between 80 and 100 N·m, let the soles turn 3.2° in that second;
    ``talos.xml``'s elliptic cone with impratio 10 turns them 0.2°.
    """
    turned = sole_turn(talos_world, 40.0)
    assert turned < 0.5, f"the soles turned {turned}° in 1 s"


@pytest.mark.slow
def test_the_elliptic_cone_holds_the_soles_where_the_default_creeps() -> None:
    """Why ``talos.xml`` sets an elliptic cone, impratio 10 (robots/talos/README.md, step 7).

    Under 20-100 N·m about the vertical for 1 s, its soles turn under 0.6°; with MuJoCo's
    default (pyramidal cone, impratio 1) they turn over ten times as far at every moment, and
    break loose (tens of degrees) by 100 N·m.
    """
    world = build_world(0)
    kept = {m: sole_turn(world, m) for m in (20.0, 60.0, 100.0)}
    world.model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    world.model.opt.impratio = 1.0
    default = {m: sole_turn(world, m) for m in kept}
    assert max(kept.values()) < 0.6, kept
    assert all(default[m] > 10 * kept[m] for m in kept), (kept, default)
    assert default[100.0] > 30.0, default


@pytest.mark.slow
def test_stands_with_the_com_at_the_papers_height(talos_world: World) -> None:
    """The IK lowers the CoM to h = 0.80 m (the paper's) with the soles flat, and Talos stands.

    From the ``stand`` keyframe (CoM 0.877 m up), velocity-limited IK steps reach 0.80 m above
    the feet centre; held on the servos for 2 s, the base moves under 2 mm, only the soles
    touch the floor and MuJoCo warns of nothing (robots/talos/README.md, "Measured").
    """
    from steprot.plants.wholebody.ik import WholeBodyIK

    model, data = talos_world.model, talos_world.data
    key = model.key(TALOS.names.stand_keyframe)
    joints = robot_model.actuated_joint_names(model)
    qpos_indices = robot_model.joint_qpos_indices(model, joints)
    ik = WholeBodyIK(TALOS, actuated_joint_names=joints)
    ik.set_state(key.qpos[:7], key.qpos[qpos_indices])
    ik.set_posture(key.qpos[qpos_indices])
    T_left, T_right = ik.T_world_foot(Side.LEFT), ik.T_world_foot(Side.RIGHT)
    target = np.array([*ik.p_world_com()[:2], 0.80])
    for _ in range(400):  # 4 ms each
        q = ik.solve(T_left, T_right, target, 0.0, dt=0.004)
    assert ik.p_world_com()[2] == pytest.approx(0.80, abs=1e-3)
    np.testing.assert_allclose(ik.T_world_foot(Side.LEFT), T_left, atol=1e-4)
    np.testing.assert_allclose(ik.T_world_foot(Side.RIGHT), T_right, atol=1e-4)

    mujoco.mj_resetData(model, data)
    data.qpos[:] = key.qpos
    data.qpos[:7] = ik.free_joint_qpos()
    data.qpos[qpos_indices] = q
    data.ctrl[:] = q
    mujoco.mj_forward(model, data)
    floor = model.geom(FLOOR_GEOM).id
    soles = set(TALOS.sole_geom_ids(model).values())
    z_base = data.qpos[2]
    drift = 0.0
    non_foot_contacts = 0
    for _ in range(int(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        drift = max(drift, abs(data.qpos[2] - z_base))
        non_foot_contacts += sum(
            1
            for c in data.contact[: data.ncon]
            if floor in (c.geom1, c.geom2) and not {c.geom1, c.geom2} & soles
        )
    assert drift < 2e-3
    assert non_foot_contacts == 0
    assert [w.number for w in data.warning] == [0] * len(data.warning)


def test_missing_mjcf_raises(tmp_path: Path) -> None:
    with pytest.raises(SteprotError, match="build_robot.py"):
        TALOS.load_spec(tmp_path / "nope.xml")


def test_unparsable_mjcf_raises(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(SteprotError, match="cannot parse"):
        TALOS.load_spec(bad)


def test_missing_example_robot_data_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(robot_model, "ERD_SHARE", Path("no/such/example-robot-data"))
    with pytest.raises(SteprotError, match="pip install 'example-robot-data"):
        robot_model.example_robot_data_dir()


def test_unknown_names_raise_with_valid_names(talos_world_model: mujoco.MjModel) -> None:
    model = talos_world_model
    with pytest.raises(FrameNotFound, match=r"no joint named 'knee'.*leg_left_4_joint"):
        robot_model.joint_qpos_indices(model, ["knee"])
    with pytest.raises(FrameNotFound, match=r"no actuator named 'leg_left_4_joint'.*leg_left_4"):
        robot_model.actuator_ids(model, ["leg_left_4_joint"])


def test_missing_keyframe_and_soles_raise() -> None:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(FrameNotFound, match="no keyframe named 'stand'"):
        TALOS.stand_keyframe(model)
    with pytest.raises(FrameNotFound, match="no geom named 'left_sole'"):
        TALOS.sole_geom_ids(model)


def test_non_joint_actuator_raises() -> None:
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><joint/><geom size='0.1'/><site name='s'/></body></worldbody>"
        "<actuator><motor site='s' gear='1 0 0 0 0 0'/></actuator></mujoco>"
    )
    with pytest.raises(SteprotError, match="does not drive a joint"):
        robot_model.actuated_joint_names(model)
