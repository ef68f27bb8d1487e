"""Command-line options that change a scenario's tables, shared by ``walk`` and ``experiment``.

``--crowd-model NAME`` sets ``[crowd] model``; ``--robot-invisible`` sets ``[crowd]
robot_visible = false`` (the pedestrians do not react to the robot, CrowdNav's harder setting).
``--robot NAME`` names the robot (a folder of ``robots/``, docs/robots.md): the one whose
whole body walks, and whose profile the MPC plans with; for ``experiment`` it sets
``[robot] profile``.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from steprot.crowd.params import MODELS
from steprot.errors import ConfigError
from steprot.mpc.settings import RobotParams
from steprot.resources import robot_names
from steprot.scenario.config import Scenario
from steprot.scenario.loader import load_robot_profile


def robot_argument(parser: argparse.ArgumentParser, *, default: str) -> None:
    """``--robot NAME`` (``default`` says in the help what happens without it)."""
    parser.add_argument(
        "--robot",
        metavar="NAME",
        help=f"the robot: {', '.join(robot_names())} (default: {default})",
    )


def with_robot(args: argparse.Namespace, scenario: Scenario) -> Scenario:
    """``scenario`` with ``--robot``'s profile as its ``[robot]`` (a robot or ``paper``).

    The profile replaces the scenario's whole ``[robot]`` table, its overrides included.

    Raises:
        ConfigError: An unknown profile (the valid ones are listed).
    """
    if args.robot is None:
        return scenario
    try:
        robot = RobotParams(**load_robot_profile(args.robot))
    except ConfigError as e:
        raise ConfigError(f"--robot: {e}", field="robot", value=args.robot) from e
    mpc = dataclasses.replace(scenario.mpc, robot=robot)
    return dataclasses.replace(scenario, mpc=mpc, robot_profile=args.robot)


def crowd_model_arguments(parser: argparse.ArgumentParser) -> None:
    """``--crowd-model`` and ``--robot-invisible``."""
    parser.add_argument(
        "--crowd-model",
        choices=MODELS,
        help="how the pedestrians move: the paper's constant velocity, or a model stepped "
        "with the robot (default: the scenario's [crowd] model, else constant_velocity)",
    )
    parser.add_argument(
        "--robot-invisible",
        action="store_true",
        help="the pedestrians of a stepped crowd model do not react to the robot",
    )


def with_crowd_model(args: argparse.Namespace, scenario: Scenario) -> Scenario:
    """``scenario`` with ``--crowd-model`` and ``--robot-invisible`` applied."""
    changes: dict[str, Any] = {}
    if args.crowd_model is not None:
        changes["model"] = args.crowd_model
    if args.robot_invisible:
        changes["robot_visible"] = False
    if not changes:
        return scenario
    return dataclasses.replace(scenario, crowd=dataclasses.replace(scenario.crowd, **changes))
