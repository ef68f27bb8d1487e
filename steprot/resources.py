"""Where the package's data lives: robot models and profiles, scenario files.

The repository's top-level ``robots/`` and ``scenes/`` folders are installed as the packages
``steprot.robots`` and ``steprot.scenes`` (see ``pyproject.toml``), so the same files are
found from a clone (editable install) and from a wheel, whatever the working directory.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from steprot.errors import SteprotError


def _package_dir(package: str) -> Path:
    try:
        root = resources.files(package)
    except ModuleNotFoundError as e:  # pragma: no cover - a broken installation
        raise SteprotError(
            f"the data package {package} is missing: reinstall steprot (pip install .)"
        ) from e
    path = Path(str(root))
    if not path.is_dir():  # pragma: no cover - e.g. a zip import, which MuJoCo cannot read
        raise SteprotError(f"{package} is not a folder on disk ({root}); install steprot unzipped")
    return path


def robots_dir() -> Path:
    """The folder of robot models and profiles (``robots/`` of the repository)."""
    return _package_dir("steprot.robots")


def robot_dir(name: str) -> Path:
    """The folder of one robot, e.g. ``robot_dir("talos")`` (it may not exist)."""
    return robots_dir() / name


DEFAULT_ROBOT = "talos"
"""The robot of the whole-body commands when neither ``--robot`` nor the scenario names one."""
ROBOT_FILE = "robot.toml"
"""What makes a folder of ``robots/`` a robot the whole body walks (docs/robots.md)."""


def robot_names() -> tuple[str, ...]:
    """The robot folders with a ``robot.toml`` (what ``--robot`` accepts), sorted."""
    return tuple(sorted(p.parent.name for p in robots_dir().glob(f"*/{ROBOT_FILE}")))


def scenes_dir() -> Path:
    """The folder of scenario files (``scenes/`` of the repository)."""
    return _package_dir("steprot.scenes")
