"""Scenario files and their loader."""

from __future__ import annotations

import math
import pickle

import pytest

from steprot.errors import ConfigError
from steprot.scenario import (
    SCENES_DIR,
    available_scenarios,
    load_scenario,
    robot_profiles,
    scenario_from_mapping,
)


def test_scenario_files_hold_tables_i_to_iii():
    a = load_scenario("scenario_a")
    b = load_scenario("scenario_b")
    for s in (a, b):
        r = s.mpc.robot
        assert (r.com_height, r.foot_length, r.foot_width) == (0.80, 0.25, 0.125)
        assert (r.stride_length, r.stride_width) == (0.30, 0.30)
        assert (s.mpc.safety_distance, s.mpc.fov_radius, s.mpc.horizon) == (1.0, 4.0, 18)
        assert s.reference_velocity == (0.5, 0.0)
        assert s.duration == 20.0 and s.crowd_count == 25
        assert (s.crowd.velocity_x, s.crowd.velocity_y_std) == (-0.5, 0.5)
        assert (s.crowd.area_x, s.crowd.area_y) == ((2.0, 12.0), (-4.0, 4.0))
    assert a.crowd.size == 20
    assert a.grid.points() == [("safe", 30.0, 1)]
    assert math.isclose(a.mpc.dtheta, math.radians(30)) and a.mpc.iterations == 1
    assert b.crowd.size == 16
    assert len(b.grid.points()) == 24
    assert set(b.grid.methods) == {"safe", "sqp"}
    assert b.grid.dtheta_deg == (0.0, 15.0, 30.0, 45.0) and b.grid.iterations == (1, 3, 5)


def test_named_or_path_and_round_trip():
    by_path = load_scenario(SCENES_DIR / "scenario_b.toml")
    by_name = load_scenario("scenario_b")
    assert by_path == by_name
    assert {"scenario_a", "scenario_b"} <= set(available_scenarios())
    assert scenario_from_mapping(by_name.to_dict()) == by_name
    assert pickle.loads(pickle.dumps(by_name)) == by_name


def test_missing_scenario_lists_the_available_ones():
    with pytest.raises(ConfigError, match="scenario 'scenario_z' not found.*scenario_a"):
        load_scenario("scenario_z")


def test_robot_profile_with_overrides():
    assert "talos" in robot_profiles()
    s = scenario_from_mapping({"robot": {"profile": "talos", "com_height": 0.85}})
    assert s.mpc.robot.name == "talos"
    assert (s.mpc.robot.foot_length, s.mpc.robot.com_height) == (0.221, 0.85)
    assert s.robot_profile == "talos"
    with pytest.raises(ConfigError, match="robot.profile = 'nao' is unknown.*paper, g1, talos"):
        scenario_from_mapping({"robot": {"profile": "nao"}})


@pytest.mark.parametrize(
    ("data", "key", "message"),
    [
        ({"speed": 1.0}, "speed", r"unknown key or table 'speed'; valid keys: .*duration"),
        ({"viewer": {"port": 1}}, "viewer", r"unknown key or table 'viewer'"),
        ({"mpc": {"dtheta": 0.5}}, "mpc.dtheta", r"unknown key 'mpc.dtheta'.*dtheta_deg"),
        (
            {"mpc": {"weights": {"cop_weight": 1.0}}},
            "mpc.weights.cop_weight",
            r"valid keys of \[mpc.weights\]: alignment",
        ),
        ({"crowd": {"people": 3}}, "crowd.people", r"valid keys of \[crowd\]: area_x"),
        ({"grid": {"dtheta": [0]}}, "grid.dtheta", r"unknown key 'grid.dtheta'"),
    ],
)
def test_unknown_keys_rejected_naming_the_key(data, key, message):
    with pytest.raises(ConfigError, match=message) as info:
        scenario_from_mapping(data)
    assert info.value.field == key


@pytest.mark.parametrize(
    ("data", "key", "message"),
    [
        ({"mpc": {"dtheta_deg": 60.5}}, "mpc.dtheta_deg", r"mpc.dtheta_deg: .*2 asin\(w/l\)"),
        ({"grid": {"dtheta_deg": [0.0, 75.0]}}, "grid.dtheta_deg", r"dtheta_deg=75.*asin"),
        ({"crowd": {"size": -3}}, "crowd.size", r"crowd.size = -3 is invalid: .* integer >= 0"),
        ({"crowd": {"count": 0}}, "crowd.count", r"crowd.count = 0"),
        ({"crowd": {"area_x": [1.0]}}, "crowd.area_x", r"a list of two finite numbers \[m\]"),
        ({"seed": "x"}, "seed", r"seed = 'x' is invalid: it must be an integer >= 0"),
        ({"duration": -1.0}, "duration", r"duration = -1.0"),
        ({"mpc": {"method": "ipopt"}}, "mpc.method", r"'ipopt' .* one of 'safe', 'sqp'"),
        ({"grid": {"methods": ["safe", "newton"]}}, "grid.methods", r"'newton'"),
        ({"mpc": {"iterations": True}}, "mpc.iterations", r"True is invalid: .* an integer"),
        ({"mpc": {"weights": {"cop": -1.0}}}, "mpc.weights.cop", r"cop = -1.0 .* number >= 0"),
        ({"robot": {"foot_width": 0.3}}, "robot.foot_width", r"smaller than foot_length"),
        ({"mpc": {"solver": "nope"}}, "mpc.solver", r"nope"),
    ],
)
def test_bad_values_rejected_naming_the_key(data, key, message):
    with pytest.raises(ConfigError, match=message) as info:
        scenario_from_mapping(data)
    assert info.value.field == key


def test_bad_file_errors_name_the_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("seed = \n")
    with pytest.raises(ConfigError, match="broken.toml is not valid TOML"):
        load_scenario(path)
    path.write_text("[crowd]\nsize = -1\n")
    with pytest.raises(ConfigError, match=r"broken.toml: crowd.size"):
        load_scenario(path)


def test_walk_table_is_passed_through_raw():
    s = scenario_from_mapping({"walk": {"speed": 0.2, "steps": 10}})
    assert dict(s.walk) == {"speed": 0.2, "steps": 10}
    assert dict(scenario_from_mapping({}).walk) == {}
    assert scenario_from_mapping(s.to_dict()) == s
    with pytest.raises(TypeError):
        s.walk["speed"] = 1.0  # type: ignore[index]


def test_screening_can_be_switched_off_and_grid_defaults_to_the_mpc_point():
    s = scenario_from_mapping({"mpc": {"screening": False, "method": "sqp", "iterations": 3}})
    assert s.mpc.screening is None
    assert s.grid.points() == [("sqp", 30.0, 3)]


def test_dtheta_equal_to_the_critical_interval_rejected():
    with pytest.raises(ConfigError, match="mpc.dtheta_deg"):
        scenario_from_mapping({"mpc": {"dtheta_deg": 60.0}})


def test_resolved_config_records_every_mpc_and_robot_setting():
    s = scenario_from_mapping(
        {
            "mpc": {
                "step_lock": 2,
                "screening": False,
                "step_retarget": 0.03,
                "cop_tightening": 0.005,
            },
            "robot": {"profile": "talos", "step_width": 0.3},
        }
    )
    d = s.to_dict()
    assert d["mpc"]["step_lock"] == 2 and d["mpc"]["screening"] is False
    assert d["mpc"]["step_retarget"] == 0.03 and s.mpc.step_retarget == 0.03
    assert d["mpc"]["cop_tightening"] == 0.005 and s.mpc.cop_tightening == 0.005
    assert "step_retarget" not in scenario_from_mapping({}).to_dict()["mpc"]  # None: omitted
    assert d["robot"]["step_width"] == 0.3 and d["robot"]["profile"] == "talos"
    assert scenario_from_mapping(d) == s


def test_a_robot_table_may_hold_the_robots_navigator_settings():
    s = scenario_from_mapping(
        {"robot": {"profile": "talos", "navigation": {"horizon": 7.0, "speed_shares": [0, 1]}}}
    )
    assert s.mpc.robot.navigation == (("horizon", 7.0), ("speed_shares", (0.0, 1.0)))
    navigator = s.navigator("sampling", s.mpc)
    assert navigator is not None and navigator.settings.horizon == 7.0  # type: ignore[attr-defined]
    d = s.to_dict()
    assert d["robot"]["navigation"] == {"horizon": 7.0, "speed_shares": [0.0, 1.0]}
    assert scenario_from_mapping(d) == s
    assert "navigation" not in scenario_from_mapping({}).to_dict()["robot"]
    with pytest.raises(ConfigError, match=r"robot\.navigation\.horizn"):
        scenario_from_mapping({"robot": {"navigation": {"horizn": 7.0}}})
    with pytest.raises(ConfigError, match=r"robot\.navigation\.horizon"):
        scenario_from_mapping({"robot": {"navigation": {"horizon": -1.0}}})
