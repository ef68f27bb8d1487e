"""The package installs whole: every subpackage listed, the data found through the package."""

from __future__ import annotations

import sys
from pathlib import Path

import steprot
from steprot.resources import robot_dir, scenes_dir
from steprot.scenario import available_scenarios, load_robot_profile

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_is_listed_for_the_wheel() -> None:
    listed = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    on_disk = {
        "steprot." + ".".join(p.parent.relative_to(ROOT / "steprot").parts)
        for p in (ROOT / "steprot").rglob("__init__.py")
    }
    on_disk = {name.rstrip(".") for name in on_disk}
    robots = {f"steprot.robots.{p.name}" for p in (ROOT / "robots").iterdir() if p.is_dir()}
    robots -= {"steprot.robots.__pycache__"}
    missing = (on_disk | robots | {"steprot.robots", "steprot.scenes"}) - listed
    assert not missing, f"add to [tool.setuptools] packages in pyproject.toml: {sorted(missing)}"


def test_data_is_found_through_the_package_not_the_working_directory(monkeypatch, tmp_path) -> None:
    monkeypatch.chdir(tmp_path)
    assert (robot_dir("talos") / "talos.xml").is_file()
    assert {"scenario_a", "scenario_b"} <= set(available_scenarios())
    assert (scenes_dir() / "scenario_a.toml").is_file()
    assert load_robot_profile("talos")["name"] == "talos"
    assert Path(steprot.__file__).parent.name == "steprot"
