"""Shared pytest fixtures: heavy models are loaded once per session."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from robot_fixtures import TALOS

from steprot.plants.mujoco import robot as robot_model
from steprot.plants.mujoco.world import World, build_world


@pytest.fixture(scope="session")
def talos_world_model() -> mujoco.MjModel:
    """Compiled world (floor + Talos, no pedestrians); never mutate it."""
    return build_world(0).model


@pytest.fixture()
def talos_world(talos_world_model: mujoco.MjModel) -> World:
    """A fresh World at the stand keyframe, sharing the session's compiled model."""
    model = talos_world_model
    world = World(model, mujoco.MjData(model), np.zeros(0, dtype=int), 1.7, TALOS)
    world.reset()
    return world


@pytest.fixture(scope="session")
def stand_state(talos_world_model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Free-joint qpos (7,) and actuated joint positions (nu,) of the stand keyframe."""
    model = talos_world_model
    key = model.key(TALOS.names.stand_keyframe)
    qpos_indices = robot_model.joint_qpos_indices(model, robot_model.actuated_joint_names(model))
    return key.qpos[:7].copy(), key.qpos[qpos_indices].copy()


@pytest.fixture(scope="session")
def walk_runner():  # type: ignore[no-untyped-def]
    """A whole-body WalkRunner shared by the walk tests (worlds compiled once)."""
    from steprot.plants.wholebody.session import WalkRunner

    return WalkRunner()


@pytest.fixture()
def walk_error(capsys: pytest.CaptureFixture[str]):  # type: ignore[no-untyped-def]
    """``walk_error(argv)``: the one error line of ``steprot walk --crowd none ARGV``.

    Asserts that the walk is refused before anything runs: exit status 2, one line on stderr,
    nothing on stdout.
    """
    from steprot.cli import main

    def refused(argv: list[str]) -> str:
        try:
            status = main(["walk", "--crowd", "none", *argv])
        except SystemExit as e:
            status = e.code
        err = capsys.readouterr()
        assert status == 2
        lines = [line for line in err.err.splitlines() if line.strip()]
        assert len(lines) == 1, err.err
        assert err.out == ""
        return lines[0]

    return refused
