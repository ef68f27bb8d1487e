"""The waist's counter-rotation: its law, its settings, and what it does to a walk."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from robot_fixtures import TALOS

from steprot.errors import ConfigError
from steprot.loop import Observer, Outcome
from steprot.plants.wholebody import plant as plant_module
from steprot.plants.wholebody.counter_yaw import CounterYaw, CounterYawSettings
from steprot.plants.wholebody.ik import WholeBodyIK
from steprot.plants.wholebody.plant import Frame
from steprot.plants.wholebody.profile import counter_yaw_settings
from steprot.plants.wholebody.session import WalkRunner, case_from_scenario
from steprot.scenario import load_scenario

_DT = 0.01
_SETTINGS = CounterYawSettings(gain=1.0, joint="waist")
_OFF = CounterYawSettings()


def _row(waist_inertia: float = 2.0) -> np.ndarray:
    """A yaw momentum row: one leg joint (index 0, 0.5 kg·m²) and the waist (index 1)."""
    return np.array([0.5, waist_inertia])


def test_a_burst_of_leg_momentum_is_cancelled_by_the_waist() -> None:
    counter = CounterYaw(_SETTINGS, v_offset=1)
    q = 0.0
    leg = 0.0  # the legs' momentum summed over the burst [kg·m²·rad]
    for _ in range(5):  # 0.05 s of a leg turning at 2 rad/s
        dq = np.array([2.0 * _DT, 0.0])
        leg += float(_row() @ dq)
        q = counter.angle(_row(), dq, _DT, q)
    # The waist carries the opposite momentum, less what the high-pass and the return let go.
    assert q < 0.0
    assert 0.6 * leg < -q * _row()[1] < leg


def test_a_steady_turn_is_left_to_the_sole_and_the_waist_returns() -> None:
    counter = CounterYaw(_SETTINGS, v_offset=1)
    q, extreme = 0.0, 0.0
    for _ in range(400):  # 4 s of the legs turning the robot at 0.3 rad/s
        q = counter.angle(_row(), np.array([0.3 * _DT, 0.0]), _DT, q)
        extreme = min(extreme, q)
    assert extreme < -0.01  # it answered the start of the turn ...
    assert abs(q) < 0.002  # ... and is back at the stand pose while the turn goes on


def test_the_waist_stays_within_its_limit() -> None:
    counter = CounterYaw(dataclasses.replace(_SETTINGS, limit=0.1), v_offset=1)
    q = 0.0
    for _ in range(20):
        q = counter.angle(_row(), np.array([0.2, 0.0]), _DT, q)
    assert q == pytest.approx(-0.1)


def test_a_gain_without_a_joint_is_an_error_naming_the_key() -> None:
    with pytest.raises(ConfigError, match="counter_yaw.joint"):
        CounterYawSettings(gain=1.0)
    with pytest.raises(ConfigError, match="gain"):
        CounterYawSettings(gain=-1.0, joint="torso_1_joint")


def test_an_unknown_key_of_the_table_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "wholebody.toml"
    path.write_text('[counter_yaw]\ngain = 1.0\njoint = "torso_1_joint"\nspeed = 2\n')
    with pytest.raises(ConfigError, match=r"wholebody\.toml.*speed"):
        counter_yaw_settings(path=path)


def test_an_unknown_joint_is_an_error_listing_the_joints() -> None:
    ik = WholeBodyIK(TALOS)
    with pytest.raises(ConfigError, match="not a joint of the Placo robot"):
        ik.counter_yaw(_SETTINGS)
    # Off while the IK moves the waist itself (no fixed joints: the upper body free).
    assert ik.counter_yaw(dataclasses.replace(_SETTINGS, joint="torso_1_joint")) is None


def test_talos_turns_its_waist_and_g1_does_not() -> None:
    assert counter_yaw_settings("talos").joint == "torso_1_joint"
    assert counter_yaw_settings("talos").gain > 0.0
    assert counter_yaw_settings("g1").gain == 0.0


class _YawMomentum(Observer):
    """The simulated robot's yaw angular momentum about its CoM, and the waist angle."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.momentum: list[float] = []
        self.waist: list[float] = []

    def on_frame(self, frame: object) -> None:
        if not isinstance(frame, Frame) or frame.feet is None:
            return
        data = frame.data
        copy = mujoco.MjData(data.model)
        copy.qpos[:], copy.qvel[:] = data.qpos, data.qvel
        mujoco.mj_forward(data.model, copy)
        mujoco.mj_subtreeVel(data.model, copy)
        root = data.model.body("base_link").id
        self.times.append(frame.time)
        self.momentum.append(float(copy.subtree_angmom[root][2]))
        self.waist.append(float(data.joint("torso_1_joint").qpos[0]))


def test_in_a_walk_the_waist_takes_up_the_legs_yaw_momentum(
    walk_runner: WalkRunner, monkeypatch: pytest.MonkeyPatch
) -> None:
    case = case_from_scenario(load_scenario("scenario_a"), crowd_id=None)
    case = dataclasses.replace(case, duration=4.0, navigation={})
    spread = {}
    for on in (True, False):
        if not on:
            monkeypatch.setattr(plant_module, "counter_yaw_settings", lambda robot: _OFF)
        log = _YawMomentum()
        result = walk_runner.run(case, observers=[log])
        assert result.outcome is Outcome.COMPLETED
        walking = np.array(log.times) > 1.0
        spread[on] = float(np.std(np.array(log.momentum)[walking]))
        waist = math.degrees(float(np.max(np.abs(log.waist))))
        assert (waist > 2.0) if on else (waist < 0.5)
    # The robot's yaw momentum swings less step by step (1.32 against 1.59 kg·m²/s).
    assert spread[True] < 0.9 * spread[False]
