"""The keys of a scenario file, table by table, derived from the settings dataclasses.

Each table of a scenario file is a settings class (:func:`steprot.config.file_keys`): a
field added to :class:`~steprot.mpc.settings.MPCSettings` is a key of ``[mpc]`` with
nothing to edit here. The scenario's own layout adds ``[robot] profile`` and
``[crowd] count`` and keeps the tables of :data:`PASSTHROUGH_TABLES` raw.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from steprot.config import file_keys
from steprot.crowd import CrowdSpec
from steprot.mpc.settings import MPCSettings, RobotParams, Weights
from steprot.scenario.config import Grid

PASSTHROUGH_TABLES: tuple[str, ...] = (
    "walk",
    "navigation",
    "script",
    "disturbances",
    "model_error",
    "sensing",
)
"""Tables kept raw in :attr:`Scenario.extras`; register a new one by adding its name
(``script`` is an array of tables, ``[[script]]``; ``disturbances``, ``model_error`` and
``sensing`` are read by the whole-body walk, docs/disturbances.md, and the pushes of
``disturbances`` and the noise and delay of ``sensing`` by the reduced runs too)."""

SCALARS: tuple[str, ...] = (
    "name",
    "description",
    "seed",
    "duration",
    "reference_velocity",
    "violation_tolerance",
)
"""The top-level keys of a scenario file: :class:`Scenario` fields of the same name."""

MPC_SKIP: tuple[str, ...] = ("robot",)
""":class:`MPCSettings` fields that ``[mpc]`` does not hold (``[robot]`` does)."""


def scenario_schema() -> MappingProxyType[str, tuple[str, ...]]:
    """The keys of every table of a scenario file (``""``: the top level), sorted.

    Returns:
        ``{table: keys}``: ``""``, ``robot``, ``mpc``, ``mpc.weights``, ``crowd``, ``grid``.
    """
    schema: dict[str, Any] = {
        "": tuple(sorted({*SCALARS, "robot", "mpc", "crowd", "grid", *PASSTHROUGH_TABLES})),
        "robot": tuple(sorted({"profile", *file_keys(RobotParams)})),
        "mpc": file_keys(MPCSettings, skip=MPC_SKIP),
        "mpc.weights": file_keys(Weights),
        "crowd": tuple(sorted({"count", *file_keys(CrowdSpec)})),
        "grid": file_keys(Grid),
    }
    return MappingProxyType(schema)
