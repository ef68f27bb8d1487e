"""Every robot folder is a robot the whole body walks: it stands, steps straight and turns.

The folders are found as ``--robot`` finds them (a ``robots/<name>/robot.toml``), so a new
robot is tested by adding its folder.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np
import pytest

from steprot.errors import ConfigError, FrameNotFound
from steprot.loop import Outcome, Stand, Turn, Walk
from steprot.plants.mujoco.robot import load_robot
from steprot.plants.wholebody.profile import reference_speed, walk_mpc
from steprot.plants.wholebody.result import WalkSummary
from steprot.plants.wholebody.session import WalkCase, WalkRunner, case_from_scenario
from steprot.plants.wholebody.settings import WalkSettings
from steprot.resources import robot_dir, robot_names
from steprot.scenario import load_scenario

ROBOTS = robot_names()
REQUIRED = (
    "robot.toml",
    "profile.toml",
    "wholebody.toml",
    "step_region.toml",
    "envelope.toml",
    "envelope_navigated.toml",
    "README.md",
)


def test_the_robot_folders_are_talos_and_g1() -> None:
    assert set(ROBOTS) >= {"talos", "g1"}


@pytest.mark.parametrize("name", ROBOTS)
def test_a_robot_folder_holds_its_required_files(name: str) -> None:
    folder = robot_dir(name)
    robot = load_robot(name)
    missing = [f for f in REQUIRED if not (folder / f).is_file()]
    assert not missing, f"robots/{name} lacks {missing}"
    assert robot.mjcf_path.is_file() and robot.placo_urdf_path.is_file()


@pytest.mark.parametrize("name", ROBOTS)
def test_every_robot_stands_steps_straight_and_turns(name: str) -> None:
    """Stand 1 s, walk 3 s at the robot's speed, turn 45° on the spot: no fall, no crossing,
    every landing within 2 cm and 2° of its plan."""
    speed = reference_speed(name) or 0.3
    script = (
        Stand(1.0),
        Walk(3.2, velocity=(speed, 0.0)),
        Turn(math.radians(45.0), rate=math.radians(15.0)),
    )
    mpc = walk_mpc(robot=name)
    case = WalkCase(
        mpc=mpc, walk=WalkSettings(), duration=12.0, script=script, robot=name, navigation={}
    )
    result = WalkRunner().run(case)
    summary = WalkSummary.of(result)
    assert result.outcome is Outcome.COMPLETED, result.event
    assert not result.extras.fell and result.extras.foot_crossings == 0
    assert len(result.landings) >= 6
    assert summary.max_step_position_error_m <= 0.02
    assert summary.max_step_yaw_error_deg <= 2.0
    # Every step lands inside the robot's stepping region (a convex polygon: StepRegion
    # rejects any other), the turn's and the straight walk's alike.
    region = mpc.robot.step_region
    assert region is not None
    for g in result.landings:
        prev, c, si = g.previous, math.cos(g.previous.yaw), math.sin(g.previous.yaw)
        d = np.asarray(g.landed.position) - np.asarray(prev.position)
        q = np.array([c * d[0] + si * d[1], -si * d[0] + c * d[1]])
        assert region.for_stance(prev.side).contains(q, tolerance=0.005), (g.time, q)
    # It walked forward, then turned the asked 45° (within the tolerance of a turn segment).
    reports = result.script
    assert reports[1].final_position[0] > 0.5 * speed * 3.2
    assert reports[2].reached
    heading = reports[2].final_heading_deg - reports[1].final_heading_deg
    assert abs(heading - 45.0) < 5.0


def test_an_unknown_robot_is_a_one_line_error_naming_the_valid_ones() -> None:
    with pytest.raises(ConfigError, match=r"--robot 'nao' is unknown; valid robots: .*talos"):
        case_from_scenario(load_scenario("scenario_a"), robot="nao")


def test_the_walking_robot_comes_from_the_option_then_the_scenario() -> None:
    scenario = load_scenario("scenario_a")  # [robot] profile = "paper": Talos walks it
    assert case_from_scenario(scenario, crowd_id=None).robot == "talos"
    g1 = case_from_scenario(scenario, crowd_id=None, robot="g1")
    assert g1.robot == "g1" and g1.mpc.robot.name == "g1"
    assert g1.speed == pytest.approx(reference_speed("g1"))
    assert g1.mpc.safety_distance == scenario.mpc.safety_distance  # the same D
    square = load_scenario("square_walk")  # [robot] profile = "talos"
    assert case_from_scenario(square, crowd_id=None).robot == "talos"


def test_the_reduced_campaign_walks_at_the_robots_own_speed_as_the_whole_body_does() -> None:
    from steprot.campaign import at_robot_speed
    from steprot.scenario.flags import with_robot

    scenario = load_scenario("scenario_a")  # 0.5 m/s straight ahead, Table I
    assert at_robot_speed(scenario) is scenario
    talos = at_robot_speed(with_robot(argparse.Namespace(robot="talos"), scenario))
    assert talos.reference_velocity == scenario.reference_velocity  # no [reference] speed
    turned = dataclasses.replace(scenario, reference_velocity=(0.3, 0.4), robot_profile="g1")
    g1 = at_robot_speed(turned)
    np.testing.assert_allclose(g1.reference_velocity, np.array([0.6, 0.8]) * reference_speed("g1"))


def test_g1_is_a_different_robot_in_every_layer() -> None:
    talos, g1 = load_robot("talos"), load_robot("g1")
    assert g1.sole.length < talos.sole.length and g1.names.base_body != talos.names.base_body
    mass = [float(r.load_model().body_subtreemass[1]) for r in (talos, g1)]
    assert mass[1] == pytest.approx(33.34, abs=0.05) and mass[0] > 2 * mass[1]
    h = [walk_mpc(robot=r).robot.com_height for r in ("talos", "g1")]
    assert h == [0.80, 0.64]  # each robot's profile.toml, not a shared default


def test_a_g1_walk_log_names_its_robot_and_the_viewer_draws_g1(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from steprot.plants.wholebody.log import WalkLog
    from steprot.viewer.recording import load_recording
    from steprot.viewer.robot import QposMap, load_robot_urdf

    g1 = load_robot("g1")
    case = WalkCase(
        mpc=walk_mpc(robot="g1"), walk=WalkSettings(), duration=1.0, speed=0.2, robot="g1"
    )
    log = WalkLog()
    result = WalkRunner().run(case, observers=[log])
    assert WalkSummary.of(result).to_json()["robot"] == "g1"
    path = log.save(tmp_path / "g1.npz", result)
    with np.load(path) as a:
        assert str(a["robot"]) == "g1" and str(a["push_body"]) == "pelvis"
        np.testing.assert_allclose(a["sole_size"], [g1.sole.length, g1.sole.width], atol=1e-9)
        qpos = a["qpos"][-1]
    rec = load_recording(path)
    assert rec.geometry.robot == "g1"
    urdf = load_robot_urdf(g1)
    qmap = QposMap(urdf.actuated_joint_names, g1)
    q = qmap.configuration(qpos)
    assert len(q) == len(urdf.actuated_joint_names) == 29
    knee = urdf.actuated_joint_names.index("left_knee_joint")
    assert q[knee] == pytest.approx(qpos[g1.load_model().joint("left_knee_joint").qposadr[0]])
    with pytest.raises(FrameNotFound, match="not Talos MuJoCo joints"):
        QposMap(urdf.actuated_joint_names, load_robot("talos"))
    # The scene the viewer builds for this recording draws G1's meshes, posed by its joints.
    import viser

    from steprot.viewer.scene import WalkScene

    server = viser.ViserServer(port=0, verbose=False)
    try:
        scene = WalkScene(server, rec.geometry, full_robot=True)
        names = scene.urdf.get_actuated_joint_names()
        assert "left_knee_joint" in names and "leg_left_4_joint" not in names
    finally:
        server.stop()


def test_the_g1_profile_drives_the_reduced_model() -> None:
    """The reduced model walks G1's MPC (its profile and step region) with every
    true constraint kept, at its own reference speed."""
    from steprot.loop import Outcome
    from steprot.mpc.controller import WalkingMPC
    from steprot.plants.reduced import simulate

    settings = walk_mpc(robot="g1")
    assert settings.robot.name == "g1" and settings.robot.step_region is not None
    speed = reference_speed("g1")
    assert speed is not None
    run = simulate(WalkingMPC(settings), duration=8.0, reference_velocity=(speed, 0.0))
    assert run.outcome is Outcome.COMPLETED and run.n_infeasible == 0
    assert run.extras.max_violation <= 1e-6
    assert run.extras.com[-1, 0] > 0.5 * speed * 8.0


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: t.replace('sole_geom = "left_sole"\n', ""), "missing key feet.left.sole_geom"),
        (lambda t: t.replace("depth = 0.107", ""), "missing key sole.depth"),
        (lambda t: t + "\n[hands]\nleft = 1\n", "unknown key 'hands'"),
        (lambda t: t.replace('"leg_right_6_joint",\n]', "]"), "joints.legs"),
    ],
)
def test_a_bad_robot_toml_is_an_error_naming_the_file_and_key(
    tmp_path, monkeypatch, edit, match
) -> None:  # type: ignore[no-untyped-def]
    from steprot.plants.mujoco import robot as robot_module

    folder = tmp_path / "bad"
    folder.mkdir()
    text = (robot_dir("talos") / "robot.toml").read_text()
    (folder / "robot.toml").write_text(edit(text))
    monkeypatch.setattr(robot_module, "robot_dir", lambda name: tmp_path / name)
    robot_module.load_robot.cache_clear()
    try:
        with pytest.raises(ConfigError, match=match) as e:
            load_robot("bad")
        assert str(folder / "robot.toml") in str(e.value)
    finally:
        robot_module.load_robot.cache_clear()


def test_a_robots_navigator_settings_reach_its_whole_body_walk_and_its_mpc_alone() -> None:
    """G1's profile.toml [robot.navigation] sets the navigator of both its walks; Talos, with
    none, keeps the settings matched to its MPC."""
    from steprot.navigation import SamplingSettings, navigator_from_table
    from steprot.scenario import load_robot_profile
    from steprot.scenario.flags import with_robot

    own = dict(load_robot_profile("g1")["navigation"])
    assert own and "navigation" not in load_robot_profile("talos")
    scenario = load_scenario("scenario_a")
    whole = case_from_scenario(scenario, robot="g1")
    walk_nav = navigator_from_table(whole.navigation, mpc=whole.mpc)
    reduced = with_robot(argparse.Namespace(robot="g1"), scenario)
    alone_nav = reduced.navigator("sampling", reduced.mpc)
    for nav in (walk_nav, alone_nav):
        settings = nav.settings  # type: ignore[union-attr]
        assert {k: getattr(settings, k) for k in own} == own
    talos = case_from_scenario(scenario, robot="talos")
    talos_nav = navigator_from_table(talos.navigation, mpc=talos.mpc)
    assert talos_nav.settings == SamplingSettings.for_mpc(talos.mpc)  # type: ignore[attr-defined]


def test_the_campaign_api_walks_the_robots_own_speed_as_the_command_does(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from steprot.campaign import at_robot_speed, run_campaign
    from steprot.scenario.flags import with_robot

    g1 = with_robot(argparse.Namespace(robot="g1"), load_scenario("scenario_a"))
    g1 = dataclasses.replace(g1, crowd_count=1, duration=0.5)
    assert at_robot_speed(at_robot_speed(g1)) == at_robot_speed(g1)  # once is enough
    run_campaign(g1, tmp_path / "api", workers=1)
    stored = json.loads((tmp_path / "api" / "manifest.json").read_text())
    speed = float(np.hypot(*stored["config"]["reference_velocity"]))
    assert speed == pytest.approx(reference_speed("g1"))
