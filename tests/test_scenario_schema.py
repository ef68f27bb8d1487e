"""Every MPC and robot setting can be written in a scenario file (the schemas do not drift)."""

import dataclasses

from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.scenario.values import MPC_SCHEMA, ROBOT_SCHEMA


def test_robot_schema_covers_robot_params():
    assert {f.name for f in dataclasses.fields(RobotParams)} == set(ROBOT_SCHEMA)


def test_mpc_schema_covers_mpc_settings():
    fields = {f.name for f in dataclasses.fields(MPCSettings)} - {"robot", "dtheta"}
    assert fields | {"dtheta_deg"} == set(MPC_SCHEMA)
