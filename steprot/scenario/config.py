"""The typed configuration of a crowd experiment: :class:`Scenario` and its :class:`Grid`."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, cast

from steprot.config import check, setting
from steprot.crowd import CrowdSpec
from steprot.errors import ConfigError
from steprot.geometry.constraints import Side
from steprot.loop.disturbances import disturbances_from_table
from steprot.loop.script import Script
from steprot.loop.script_file import script_from_tables
from steprot.mpc.settings import Method, MPCSettings
from steprot.navigation import Navigator, NavigatorName, navigator_from_table


@dataclass(frozen=True)
class Grid:
    """The campaign grid: every (method, Δθ, I) combination, each run on every crowd.

    Attributes:
        methods: ``"safe"`` and/or ``"sqp"``.
        dtheta_deg: Rotation interval lengths Δθ [deg] (degrees: these label the tables).
        iterations: Newton iteration counts I.
        navigation: Navigators the grid is run with: ``"none"`` (the paper) and any
            registered one (:data:`steprot.navigation.NAVIGATORS`), whose runs are extra
            rows beside the paper's.
    """

    methods: tuple[Method, ...] = setting(("safe",), non_empty=True)
    dtheta_deg: tuple[float, ...] = setting((30.0,), unit="deg", low=0.0, non_empty=True)
    iterations: tuple[int, ...] = setting((1,), low=1, non_empty=True)
    navigation: tuple[NavigatorName, ...] = setting(("none",), non_empty=True)

    def __post_init__(self) -> None:
        check(self)
        for f in dataclasses.fields(self):
            values = getattr(self, f.name)
            if len(set(values)) != len(values):
                raise ConfigError(
                    f"Grid.{f.name} = {list(values)!r} is invalid: it must be a list without "
                    "duplicates",
                    field=f.name,
                    value=values,
                )

    def points(self) -> list[tuple[Method, float, int]]:
        """Every ``(method, Δθ [deg], I)``, in grid order."""
        return [(m, d, i) for m in self.methods for d in self.dtheta_deg for i in self.iterations]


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
        violation_tolerance: See :func:`steprot.plants.reduced.simulate` [m].
        robot_profile: Name of the robot profile the robot was built from.
        description: Free text.
        extras: Raw tables of :data:`PASSTHROUGH_TABLES` present in the file (plain,
            picklable dicts: treat them as read-only).
        source: The file it was read from, if any.
    """

    name: str
    seed: int = setting(0, low=0)
    duration: float = setting(20.0, unit="s", low=0.0, strict=True)
    reference_velocity: tuple[float, float] = setting((0.5, 0.0), unit="m/s")
    mpc: MPCSettings = field(default_factory=MPCSettings)
    crowd: CrowdSpec = field(default_factory=CrowdSpec)
    crowd_count: int = setting(25, low=1)
    grid: Grid = field(default_factory=Grid)
    violation_tolerance: float = setting(1e-6, unit="m", low=0.0)
    robot_profile: str = "paper"
    description: str = ""
    extras: Mapping[str, Any] = field(default_factory=dict)
    source: Path | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        check(self)
        if "script" in self.extras:
            script_from_tables(self.extras["script"])
        disturbances_from_table(self.extras.get("disturbances"))
        try:
            navigator_from_table(self.extras.get("navigation"), mpc=self.mpc)
        except ConfigError as e:
            raise ConfigError(
                f"navigation.{e.field}: {e}", field=f"navigation.{e.field}", value=e.value
            ) from e
        for method, dtheta_deg, iterations in self.grid.points():
            try:
                self.settings_for(method, dtheta_deg, iterations)
            except ConfigError as e:
                raise ConfigError(
                    f"grid point (method={method}, dtheta_deg={dtheta_deg:g}, "
                    f"iterations={iterations}): {e}",
                    field="grid.dtheta_deg" if e.field == "dtheta" else f"grid.{e.field}",
                    value=e.value,
                ) from e

    @property
    def navigation(self) -> Mapping[str, Any]:
        """The raw ``[navigation]`` table (empty: none), checked when the scenario is made."""
        return MappingProxyType(dict(self.extras.get("navigation", {})))

    def navigator(self, name: str, settings: MPCSettings) -> Navigator | None:
        """A fresh navigator ``name`` for an MPC (``None`` for ``"none"``).

        With the ``[navigation]`` table's settings when the table names it, the
        navigator's defaults otherwise.

        Raises:
            ConfigError: An unknown navigator.
        """
        if name == "none":
            return None
        table = dict(self.navigation)
        if table.get("name") != name:
            table = {"name": name}
        return navigator_from_table(table, mpc=settings)

    @property
    def script(self) -> Script | None:
        """A fresh :class:`~steprot.loop.script.Script` of the ``[[script]]`` tables, if any.

        Scripts keep the state of a walk: each run takes its own.
        """
        tables = self.extras.get("script")
        return None if tables is None else script_from_tables(tables)

    @property
    def walk(self) -> Mapping[str, Any]:
        """The raw ``[walk]`` table (empty if absent), validated by the whole-body layer."""
        return MappingProxyType(dict(self.extras.get("walk", {})))

    def settings_for(self, method: str, dtheta_deg: float, iterations: int) -> MPCSettings:
        """MPC settings of one grid point (``method`` as a campaign record names it).

        Raises:
            ConfigError: An unknown method, or a Δθ the robot's foot does not allow.
        """
        return dataclasses.replace(
            self.mpc,
            method=cast(Method, method),  # checked by MPCSettings
            dtheta=math.radians(dtheta_deg),
            iterations=iterations,
        )

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario in the file schema (degrees, every field explicit).

        ``scenario_from_mapping(s.to_dict())`` gives back ``s``; the campaign writes it
        beside its results.
        """
        st, r = self.mpc, self.mpc.robot
        robot = {
            "profile": self.robot_profile,
            **{
                f.name: getattr(r, f.name)
                for f in dataclasses.fields(r)
                if getattr(r, f.name) is not None and f.name not in ("step_region", "navigation")
            },
        }
        if r.navigation:  # a table, as a profile's [robot.navigation] gives it
            robot["navigation"] = {
                k: list(v) if isinstance(v, tuple) else v for k, v in r.navigation
            }
        if r.step_region is not None:  # inline, so that the dict alone gives the scenario back
            region = r.step_region.for_stance(Side.RIGHT)
            robot["step_region"] = {
                "vertices": region.vertices.tolist(),
                "yaw_range_deg": [round(math.degrees(a), 9) for a in region.yaw_range],
            }
        # Every MPCSettings field (so that a new one is recorded, and checked on resume);
        # TOML has no null: None is omitted, except screening, which writes false.
        mpc: dict[str, Any] = {"dtheta_deg": round(math.degrees(st.dtheta), 9)}
        for f in dataclasses.fields(st):
            value = getattr(st, f.name)
            if f.name in ("robot", "dtheta"):
                continue
            if f.name == "weights":
                mpc["weights"] = dataclasses.asdict(value)
            elif f.name == "screening":
                mpc["screening"] = False if value is None else value
            elif value is not None:
                mpc[f.name] = value
        crowd = {**dataclasses.asdict(self.crowd), "count": self.crowd_count}
        crowd["area_x"], crowd["area_y"] = list(crowd["area_x"]), list(crowd["area_y"])
        return {
            "name": self.name,
            "description": self.description,
            "seed": self.seed,
            "duration": self.duration,
            "reference_velocity": list(self.reference_velocity),
            "violation_tolerance": self.violation_tolerance,
            "robot": robot,
            "mpc": mpc,
            "crowd": crowd,
            "grid": {
                "methods": list(self.grid.methods),
                "dtheta_deg": list(self.grid.dtheta_deg),
                "iterations": list(self.grid.iterations),
                "navigation": list(self.grid.navigation),
            },
            **{k: _plain(v) for k, v in self.extras.items()},
        }


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value
