"""Scenario files (scenes/*.toml) loaded into typed, validated configs.

A scenario holds every parameter of a crowd experiment (paper §V, Tables I–III)::

    name = "scenario_b"           # label (defaults to the file stem)
    description = "..."           # optional free text
    seed = 2018                   # campaign seed: crowd i is drawn from rng([seed, i])
    duration = 20.0               # simulated time per run [s]
    reference_velocity = [0.5, 0.0]  # ċ_ref [m/s]
    violation_tolerance = 1e-6    # true-constraint violation counted as round-off [m]

    [robot]                       # "paper" = Table I; other names: robots/<name>/profile.toml
    profile = "paper"
    # any RobotParams field overrides the profile: com_height, gravity, foot_length,
    # foot_width, stride_length, stride_width, foot_separation [m, m/s^2]

    [mpc]                         # MPCSettings fields; angles in degrees at this edge
    method = "safe"               # "safe" | "sqp"
    dtheta_deg = 30.0             # Δθ [deg]
    iterations = 1                # Newton iterations I
    sampling_time = 0.1           # τ [s]
    horizon = 18                  # N
    samples_per_step = 8
    free_steps = 2                # J
    solver = "quadprog"
    safety_distance = 1.0         # D [m]
    fov_radius = 4.0              # R [m]
    screening = 0.1               # [m], or false to solve every row every time

    [mpc.weights]                 # Weights fields (objective (17))

    [crowd]                       # CrowdSpec fields, plus the number of stored crowds
    size = 16                     # M
    velocity_x = -0.5             # ṁx [m/s]
    velocity_y_std = 0.5          # σ of ṁy ~ N(0, σ) [m/s]
    area_x = [2.0, 12.0]          # initial positions, uniform [m]
    area_y = [-4.0, 4.0]
    radius = 0.25                 # drawing / MuJoCo cylinders [m]
    height = 1.7
    count = 25                    # stored crowds

    [grid]                        # campaign grid; absent = the single point of [mpc]
    methods = ["safe", "sqp"]
    dtheta_deg = [0, 15, 30, 45]
    iterations = [1, 3, 5]

Every key is optional except none: omitted keys take the paper's defaults. Unknown keys
and tables are rejected with a :class:`~steprot.errors.ConfigError` naming the key (as
``table.key``) and listing the valid ones; so are bad values, with the key that held them.
Tables named in :data:`PASSTHROUGH_TABLES` (``walk``, the whole-body walk) are not
interpreted here: they are handed over raw in :attr:`Scenario.extras` for the layer that
uses them to validate.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from steprot.crowd import CrowdSpec
from steprot.errors import ConfigError
from steprot.mpc.settings import METHODS, MPCSettings, RobotParams, Weights

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPO_ROOT = Path(__file__).resolve().parents[1]
SCENES_DIR = REPO_ROOT / "scenes"
ROBOTS_DIR = REPO_ROOT / "robots"
PASSTHROUGH_TABLES: tuple[str, ...] = ("walk",)
"""Tables kept raw in :attr:`Scenario.extras`; register a new one by adding its name."""

Check = Callable[[str, Any], Any]


# ---------------------------------------------------------------------- value checks
def _fail(key: str, value: Any, expected: str) -> ConfigError:
    return ConfigError(f"{key} = {value!r} is invalid: expected {expected}", field=key,
                       value=value)


def _float(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
            value):
        raise _fail(key, value, "a finite number")
    return float(value)


def _int(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(key, value, "an integer")
    return value


def _str(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise _fail(key, value, "a string")
    return value


def _pair(key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise _fail(key, value, "a list of two numbers")
    return _float(key, value[0]), _float(key, value[1])


def _list_of(check: Check) -> Check:
    def parse(key: str, value: Any) -> tuple[Any, ...]:
        if not isinstance(value, (list, tuple)) or not value:
            raise _fail(key, value, "a non-empty list")
        items = tuple(check(key, v) for v in value)
        if len(set(items)) != len(items):
            raise _fail(key, value, "a list without duplicates")
        return items

    return parse


def _screening(key: str, value: Any) -> float | None:
    if value is False:
        return None
    return _float(key, value)


def _table(key: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise _fail(key, value, "a table")
    return dict(value)


def _parse_table(path: str, data: Mapping[str, Any], schema: Mapping[str, Check],
                 ) -> dict[str, Any]:
    """Check a table's keys against a schema and convert its values."""
    unknown = sorted(set(data) - set(schema))
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        kind = "key" if path else "key or table"
        raise ConfigError(
            f"unknown {kind} {key!r}; valid keys{' of [' + path + ']' if path else ''}: "
            f"{', '.join(sorted(schema))}",
            field=key,
            value=data[unknown[0]],
        )
    return {k: schema[k](f"{path}.{k}" if path else k, v) for k, v in data.items()}


def _build(path: str, cls: Callable[..., Any], kwargs: dict[str, Any],
           renamed: Mapping[str, str] | None = None) -> Any:
    """Construct a config dataclass; its ConfigError is re-raised naming the file key."""
    try:
        return cls(**kwargs)
    except ConfigError as e:
        name = (renamed or {}).get(e.field or "", e.field or "")
        key = ".".join(part for part in (path, name) if part)
        raise ConfigError(f"{key}: {e}", field=key, value=e.value) from e


_ROBOT_SCHEMA: dict[str, Check] = {
    "name": _str, "com_height": _float, "gravity": _float, "foot_length": _float,
    "foot_width": _float, "stride_length": _float, "stride_width": _float,
    "foot_separation": _float,
}
_MPC_SCHEMA: dict[str, Check] = {
    "sampling_time": _float, "horizon": _int, "samples_per_step": _int, "free_steps": _int,
    "method": _str, "dtheta_deg": _float, "iterations": _int, "solver": _str,
    "safety_distance": _float, "fov_radius": _float, "screening": _screening,
    "weights": _table,
}
_WEIGHTS_SCHEMA: dict[str, Check] = {f.name: _float for f in dataclasses.fields(Weights)}
_CROWD_SCHEMA: dict[str, Check] = {
    "size": _int, "velocity_x": _float, "velocity_y_std": _float, "area_x": _pair,
    "area_y": _pair, "radius": _float, "height": _float, "count": _int,
}
_GRID_SCHEMA: dict[str, Check] = {
    "methods": _list_of(_str), "dtheta_deg": _list_of(_float), "iterations": _list_of(_int),
}
_TOP_SCHEMA: dict[str, Check] = {
    "name": _str, "description": _str, "seed": _int, "duration": _float,
    "reference_velocity": _pair, "violation_tolerance": _float, "robot": _table,
    "mpc": _table, "crowd": _table, "grid": _table,
    **{name: _table for name in PASSTHROUGH_TABLES},
}


# ---------------------------------------------------------------------- configs
@dataclass(frozen=True)
class Grid:
    """The campaign grid: every (method, Δθ, I) combination, each run on every crowd.

    Attributes:
        methods: ``"safe"`` and/or ``"sqp"``.
        dtheta_deg: Rotation interval lengths Δθ [deg] (degrees: these label the tables).
        iterations: Newton iteration counts I.
    """

    methods: tuple[str, ...] = ("safe",)
    dtheta_deg: tuple[float, ...] = (30.0,)
    iterations: tuple[int, ...] = (1,)

    def __post_init__(self) -> None:
        for name in ("methods", "dtheta_deg", "iterations"):
            if not getattr(self, name):
                raise ConfigError(f"Grid.{name} is empty: give at least one value",
                                  field=name, value=getattr(self, name))
        for m in self.methods:
            if m not in METHODS:
                raise ConfigError(f"Grid.methods contains unknown method {m!r}; valid "
                                  f"methods: {', '.join(METHODS)}", field="methods", value=m)
        for i in self.iterations:
            if i < 1:
                raise ConfigError(f"Grid.iterations contains {i}: it must be >= 1",
                                  field="iterations", value=i)
        for d in self.dtheta_deg:
            if not d >= 0:
                raise ConfigError(f"Grid.dtheta_deg contains {d}: it must be >= 0",
                                  field="dtheta_deg", value=d)

    def points(self) -> list[tuple[str, float, int]]:
        """Every ``(method, Δθ [deg], I)``, in grid order."""
        return [(m, d, i) for m in self.methods for d in self.dtheta_deg
                for i in self.iterations]


@dataclass(frozen=True)
class Scenario:
    """A crowd experiment: robot, MPC, crowd distribution, campaign grid and seed.

    Attributes:
        name: Label.
        seed: Campaign seed; crowd ``i`` is ``crowd_for(crowd, seed, i)``.
        duration: Simulated time per run [s].
        reference_velocity: ``ċ_ref`` [m/s].
        mpc: Base MPC settings (robot included); the grid replaces method, Δθ and I.
        crowd: Crowd distribution.
        crowd_count: Number of stored crowds.
        grid: Campaign grid.
        violation_tolerance: See :func:`steprot.sim.reduced.simulate` [m].
        robot_profile: Name of the robot profile the robot was built from.
        description: Free text.
        extras: Raw tables of :data:`PASSTHROUGH_TABLES` present in the file (plain,
            picklable dicts: treat them as read-only).
        source: The file it was read from, if any.
    """

    name: str
    seed: int = 0
    duration: float = 20.0
    reference_velocity: tuple[float, float] = (0.5, 0.0)
    mpc: MPCSettings = field(default_factory=MPCSettings)
    crowd: CrowdSpec = field(default_factory=CrowdSpec)
    crowd_count: int = 25
    grid: Grid = field(default_factory=Grid)
    violation_tolerance: float = 1e-6
    robot_profile: str = "paper"
    description: str = ""
    extras: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    source: Path | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise ConfigError(f"seed = {self.seed} is invalid: it must be >= 0", field="seed",
                              value=self.seed)
        if not self.duration > 0:
            raise ConfigError(f"duration = {self.duration} is invalid: it must be > 0 s",
                              field="duration", value=self.duration)
        if self.crowd_count < 1:
            raise ConfigError(f"crowd.count = {self.crowd_count} is invalid: it must be >= 1",
                              field="crowd.count", value=self.crowd_count)
        if not self.violation_tolerance >= 0:
            raise ConfigError(f"violation_tolerance = {self.violation_tolerance} is invalid: "
                              f"it must be >= 0 m", field="violation_tolerance",
                              value=self.violation_tolerance)
        for method, dtheta_deg, iterations in self.grid.points():
            try:
                self.settings_for(method, dtheta_deg, iterations)
            except ConfigError as e:
                raise ConfigError(f"grid point (method={method}, dtheta_deg={dtheta_deg:g}, "
                                  f"iterations={iterations}): {e}", field="grid.dtheta_deg"
                                  if e.field == "dtheta" else f"grid.{e.field}",
                                  value=e.value) from e

    @property
    def walk(self) -> Mapping[str, Any]:
        """The raw ``[walk]`` table (empty if absent), validated by the whole-body layer."""
        return MappingProxyType(dict(self.extras.get("walk", {})))

    def settings_for(self, method: str, dtheta_deg: float, iterations: int) -> MPCSettings:
        """MPC settings of one grid point."""
        return dataclasses.replace(self.mpc, method=method, dtheta=math.radians(dtheta_deg),
                                   iterations=iterations)

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario in the file schema (degrees, every field explicit).

        ``scenario_from_mapping(s.to_dict())`` gives back ``s``; the campaign writes it
        beside its results.
        """
        st, r = self.mpc, self.mpc.robot
        robot = {"profile": self.robot_profile,
                 **{f.name: getattr(r, f.name) for f in dataclasses.fields(r)
                    if getattr(r, f.name) is not None}}
        mpc: dict[str, Any] = {
            "method": st.method, "dtheta_deg": round(math.degrees(st.dtheta), 9),
            "iterations": st.iterations, "sampling_time": st.sampling_time,
            "horizon": st.horizon, "samples_per_step": st.samples_per_step,
            "free_steps": st.free_steps, "solver": st.solver,
            "safety_distance": st.safety_distance, "fov_radius": st.fov_radius,
            "screening": False if st.screening is None else st.screening,
            "weights": dataclasses.asdict(st.weights),
        }
        crowd = {**{f.name: getattr(self.crowd, f.name)
                    for f in dataclasses.fields(self.crowd)}, "count": self.crowd_count}
        crowd["area_x"], crowd["area_y"] = list(crowd["area_x"]), list(crowd["area_y"])
        return {
            "name": self.name, "description": self.description, "seed": self.seed,
            "duration": self.duration, "reference_velocity": list(self.reference_velocity),
            "violation_tolerance": self.violation_tolerance, "robot": robot, "mpc": mpc,
            "crowd": crowd,
            "grid": {"methods": list(self.grid.methods),
                     "dtheta_deg": list(self.grid.dtheta_deg),
                     "iterations": list(self.grid.iterations)},
            **{k: _plain(v) for k, v in self.extras.items()},
        }


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


# ---------------------------------------------------------------------- loading
def available_scenarios() -> tuple[str, ...]:
    """Names of the scenarios in scenes/ (file stems)."""
    return tuple(sorted(p.stem for p in SCENES_DIR.glob("*.toml")))


def robot_profiles() -> tuple[str, ...]:
    """Names of the robot profiles: ``paper`` (Table I) and every robots/<name>/profile.toml."""
    return ("paper", *sorted(p.parent.name for p in ROBOTS_DIR.glob("*/profile.toml")))


def load_robot_profile(name: str) -> dict[str, Any]:
    """The RobotParams fields of a profile (``paper``: none, i.e. the Table I defaults).

    Raises:
        ConfigError: Unknown profile (the valid ones are listed) or a bad profile file.
    """
    if name == "paper":
        return {"name": "paper"}
    path = ROBOTS_DIR / name / "profile.toml"
    if not path.is_file():
        raise ConfigError(f"robot.profile = {name!r} is unknown; valid profiles: "
                          f"{', '.join(robot_profiles())}", field="robot.profile", value=name)
    data = _read_toml(path)
    unknown = sorted(set(data) - {"robot"})
    if unknown or not isinstance(data.get("robot"), Mapping):
        raise ConfigError(f"{path}: a robot profile holds exactly one [robot] table",
                          field="robot.profile", value=name)
    values = _parse_table("robot", data["robot"], _ROBOT_SCHEMA)
    values.setdefault("name", name)
    return values


def resolve_scenario_path(scenario: str | Path) -> Path:
    """The file of a scenario given by name (``scenario_b``) or path.

    Raises:
        ConfigError: No such file; the available scenario names are listed.
    """
    text = str(scenario)
    is_path = isinstance(scenario, Path) or text.endswith(".toml") or "/" in text
    path = Path(text) if is_path else SCENES_DIR / f"{text}.toml"
    if not path.is_file():
        raise ConfigError(
            f"scenario {text!r} not found ({path}); give a path to a .toml file or one of: "
            f"{', '.join(available_scenarios()) or '(none in ' + str(SCENES_DIR) + ')'}",
            field="scenario",
            value=text,
        )
    return path


def load_scenario(scenario: str | Path) -> Scenario:
    """Load a scenario by name or path into a validated :class:`Scenario`.

    Raises:
        ConfigError: Missing file, TOML syntax error, unknown key or bad value.
    """
    path = resolve_scenario_path(scenario)
    data = _read_toml(path)
    try:
        return scenario_from_mapping(data, source=path, default_name=path.stem)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}", field=e.field, value=e.value) from e


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path} is not valid TOML: {e}", field=None, value=str(path)) from e


def scenario_from_mapping(data: Mapping[str, Any], *, source: Path | None = None,
                          default_name: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from parsed TOML (or :meth:`Scenario.to_dict` output).

    Raises:
        ConfigError: Unknown key or bad value, naming the key.
    """
    top = _parse_table("", data, _TOP_SCHEMA)
    robot_kw = _parse_table("robot", top.get("robot", {}), {"profile": _str, **_ROBOT_SCHEMA})
    profile = robot_kw.pop("profile", "paper")
    robot = _build("robot", RobotParams, {**load_robot_profile(profile), **robot_kw})

    mpc_kw = _parse_table("mpc", top.get("mpc", {}), _MPC_SCHEMA)
    weights = _build("mpc.weights", Weights,
                     _parse_table("mpc.weights", mpc_kw.pop("weights", {}), _WEIGHTS_SCHEMA))
    dtheta_deg = mpc_kw.pop("dtheta_deg", 30.0)
    mpc_kw["dtheta"] = math.radians(dtheta_deg)
    mpc = _build("mpc", MPCSettings, {**mpc_kw, "robot": robot, "weights": weights},
                 renamed={"dtheta": "dtheta_deg"})

    crowd_kw = _parse_table("crowd", top.get("crowd", {}), _CROWD_SCHEMA)
    count = crowd_kw.pop("count", 25)
    crowd = _build("crowd", CrowdSpec, crowd_kw)

    # Without [grid] (or for a key it omits) the campaign runs the single point of [mpc].
    grid_kw = {"methods": (mpc.method,), "dtheta_deg": (dtheta_deg,),
               "iterations": (mpc.iterations,),
               **_parse_table("grid", top.get("grid", {}), _GRID_SCHEMA)}
    grid = _build("grid", Grid, grid_kw)

    scalars = {k: top[k] for k in ("seed", "duration", "reference_velocity",
                                   "violation_tolerance", "description") if k in top}
    extras = {k: copy.deepcopy(top[k]) for k in PASSTHROUGH_TABLES if k in top}
    return _build("", Scenario, {"name": top.get("name", default_name), **scalars, "mpc": mpc,
                                 "crowd": crowd, "crowd_count": count, "grid": grid,
                                 "robot_profile": profile, "extras": extras,
                                 "source": source})


__all__ = [
    "PASSTHROUGH_TABLES", "SCENES_DIR", "Grid", "Scenario", "available_scenarios",
    "load_robot_profile", "load_scenario", "resolve_scenario_path", "robot_profiles",
    "scenario_from_mapping",
]
