"""The saved outputs the results pages are made from (``docs/results/data``), read back.

- :func:`load_walks`: every ``walk_S.json`` of a folder (``steprot walk --crowd all --seed S
  --json``), by seed;
- :func:`load_campaign`: a campaign's ``summary.csv`` (``steprot experiment … --out DIR``);
- :func:`read_bench`: a ``steprot bench --json`` output;
- :func:`load_envelopes`: every ``envelope_*.json`` of a folder (``steprot envelope --json``);
- :func:`load_social`: every ``social-SCENE-VARIANT-S.json`` of a folder (a goal scene's
  crowd walks, or the ORCA point robot's episodes, of seed ``S``).

Each bad file is an :class:`~steprot.analysis.inputs.InputError` naming it (and the line or key).
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from steprot.analysis.inputs import InputError, read_batch, read_json
from steprot.config import read_toml
from steprot.errors import ConfigError

CAMPAIGN_COLUMNS = (
    "method",
    "dtheta_deg",
    "iterations",
    "navigation",
    "n",
    "infeasible_iteration_rate",
    "collision_rate",
    "failure_rate",
    "footprint_overlap_rate",
)
BENCH_KEYS = (
    "build_ms_median",
    "solve_ms_median",
    "iteration_ms_median",
    "iteration_ms_p95",
    "failures",
    "max_deviation",
)


@dataclass(frozen=True)
class WalkBatch:
    """One saved ``steprot walk --crowd all --seed S --json`` output.

    Attributes:
        seed: The crowd seed ``S`` (from the file name ``walk_S.json``).
        runs: The output's ``runs``, one dict per crowd.
    """

    seed: int
    runs: list[dict[str, Any]]


def load_walks(data: Path) -> list[WalkBatch]:
    """Every ``walk_S.json`` in ``data``, by seed.

    Raises:
        InputError: No such file, or one that is not a batch output with the keys the tables
            need (the message names the file and the key).
    """
    paths = sorted(data.glob("walk_*.json"))
    if not paths:
        raise InputError(
            f"no walk_S.json in {data}: save one with "
            "`steprot walk --crowd all --seed S --json > walk_S.json`",
            path=data,
        )
    batches = []
    for path in paths:
        match = re.fullmatch(r"walk_(\d+)\.json", path.name)
        if match is None:
            raise InputError(
                f"{path}: name it walk_S.json, S the seed it was walked with", path=path
            )
        batches.append(WalkBatch(int(match.group(1)), read_batch(path)))
    return sorted(batches, key=lambda b: b.seed)


def load_campaign(path: Path) -> list[dict[str, str]]:
    """The rows of a campaign's ``summary.csv``.

    Raises:
        InputError: The file is missing, empty, lacks a column the table needs, or has a rate
            that is not a number (the message names the line).
    """
    if not path.is_file():
        raise InputError(
            f"no {path}: copy the summary.csv of `steprot experiment scenario_b --out DIR` there",
            path=path,
        )
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in CAMPAIGN_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(
                f"{path}: no column {missing[0]!r}; is it a campaign summary.csv?",
                path=path,
                missing=missing[0],
            )
        rows = list(reader)
    if not rows:
        raise InputError(f"{path}: no rows", path=path)
    for i, row in enumerate(rows, start=2):
        for column in CAMPAIGN_COLUMNS[1:]:
            if column == "navigation":
                continue
            try:
                float(row[column])
            except (TypeError, ValueError):
                raise InputError(
                    f"{path}, line {i}: {column} = {row[column]!r} is not a number", path=path
                ) from None
    return rows


def read_bench(path: Path) -> dict[str, Any]:
    """A ``steprot bench --json`` output, each solver's entry with the keys of :data:`BENCH_KEYS`.

    Raises:
        InputError: The file is not valid JSON, has no per-solver ``solvers`` table, or a
            solver lacks a key.
    """
    result = read_json(path)
    solvers = result.get("solvers") if isinstance(result, dict) else None
    if not isinstance(solvers, dict) or not solvers:
        raise InputError(
            f"{path}: no 'solvers' table; make it with `steprot bench --json`",
            path=path,
            missing="solvers",
        )
    for name, s in solvers.items():
        missing = [k for k in BENCH_KEYS if not isinstance(s, dict) or k not in s]
        if missing:
            raise InputError(
                f"{path}: solvers.{name} has no {missing[0]!r}", path=path, missing=missing[0]
            )
    return result


def _read_checked(
    path: Path, keys: tuple[str, ...], items: str, item_keys: tuple[str, ...], command: str
) -> dict[str, Any]:
    """A saved JSON object with ``keys``, each entry of its list ``items`` with ``item_keys``.

    Raises:
        InputError: Not JSON, a key missing (the message says which and how to make the file),
            or an entry of ``items`` without one of ``item_keys``.
    """
    result = read_json(path)
    missing = [k for k in keys if not isinstance(result, dict) or k not in result]
    if missing:
        raise InputError(f"{path}: no {missing[0]!r}; make it with `{command}`", path=path)
    if not isinstance(result[items], list):
        raise InputError(f"{path}: {items!r} is not a list; make it with `{command}`", path=path)
    for k, item in enumerate(result[items]):
        absent = [key for key in item_keys if not isinstance(item, dict) or key not in item]
        if absent:
            raise InputError(f"{path}: {items}[{k}] has no {absent[0]!r}", path=path)
    return result


ENVELOPE_KEYS = ("model", "robot_profile", "cells", "envelope")
CELL_KEYS = ("asked", "achieved", "velocity_error_mps", "turn_rate_error_dps", "fell", "within")


def load_envelopes(data: Path) -> list[dict[str, Any]]:
    """Every ``envelope_*.json`` of a folder (``steprot envelope --json``), by file name.

    Raises:
        InputError: A file that is not JSON, or lacks a key of :data:`ENVELOPE_KEYS` or a
            cell's key of :data:`CELL_KEYS`.
    """
    return [
        _read_checked(path, ENVELOPE_KEYS, "cells", CELL_KEYS, "steprot envelope --json")
        for path in sorted(data.glob("envelope_*.json"))
    ]


PUSHES_KEYS = ("speed", "cells")
PUSH_CELL_KEYS = ("speed", "direction", "phase", "max_dv", "walks")


def load_pushes(data: Path) -> list[dict[str, Any]]:
    """Every ``pushes_*.json`` of a folder (``steprot pushes --json``), by file name.

    Raises:
        InputError: A file that is not JSON, or lacks a key of :data:`PUSHES_KEYS` or a
            cell's key of :data:`PUSH_CELL_KEYS`.
    """
    return [
        _read_checked(path, PUSHES_KEYS, "cells", PUSH_CELL_KEYS, "steprot pushes --json")
        for path in sorted(data.glob("pushes_*.json"))
    ]


SOCIAL_RUN_KEYS = ("success", "contact", "timeout", "fell", "time_to_goal_s")
"""The keys every run of a ``social-*.json`` file needs."""


@dataclass(frozen=True)
class SocialBatch:
    """One saved batch of a social-navigation scene.

    Attributes:
        scene: The scene (``circle_crossing``).
        variant: How it ran (``orca``, ``orca-invisible``, ``social_force``,
            ``point-robot``, ``point-robot-invisible``).
        seed: The crowd seed.
        runs: One dict per crowd.
    """

    scene: str
    variant: str
    seed: int
    runs: list[dict[str, Any]]


def load_social(data: Path) -> tuple[list[SocialBatch], dict[str, float]]:
    """Every ``social-SCENE-VARIANT-S.json`` of a folder, and each scene's time alone.

    The time alone is the time to the goal without a crowd, from ``social-SCENE-none.json``
    (``steprot walk SCENE --crowd none --json``).

    Raises:
        InputError: A file named otherwise, or a run without a key of
            :data:`SOCIAL_RUN_KEYS`.
    """
    batches: list[SocialBatch] = []
    alone: dict[str, float] = {}
    for path in sorted(data.glob("social-*.json")):
        none = re.fullmatch(r"social-([a-z_]+)-none\.json", path.name)
        if none is not None:
            walk = read_json(path)
            if not isinstance(walk, dict) or walk.get("time_to_goal_s") is None:
                raise InputError(
                    f"{path}: no 'time_to_goal_s' (a walk that reached its goal)", path=path
                )
            alone[none.group(1)] = float(walk["time_to_goal_s"])
            continue
        match = re.fullmatch(r"social-([a-z_]+)-([a-z_-]+)-(\d+)\.json", path.name)
        if match is None:
            raise InputError(
                f"{path}: name it social-SCENE-VARIANT-S.json or social-SCENE-none.json",
                path=path,
            )
        runs = _read_checked(
            path, ("runs",), "runs", SOCIAL_RUN_KEYS, "steprot walk SCENE --crowd all --json"
        )["runs"]
        if not runs:
            raise InputError(f"{path}: no 'runs'", path=path)
        scene, variant, seed = match.group(1), match.group(2), int(match.group(3))
        batches.append(SocialBatch(scene, variant, seed, runs))
    return batches, alone


SCRIPTS = ("square_walk", "side_step")
"""The scripted scenes a robot's results page reports (``SCENE.json`` in its folder)."""


@dataclass(frozen=True)
class RobotResults:
    """The saved outputs of one robot other than the crowd pages' (``robots/NAME/``).

    Attributes:
        name: The robot folder (``--robot``).
        walks: Its ``walk_S.json`` crowd batches (scenario A), by seed.
        scripts: Each scripted scene's ``steprot walk SCENE --robot NAME --json`` run.
        executability: The rows of ``steprot executability --robot NAME --json``.
        reduced: Its ``reduced_S.json`` campaigns on scenario A's crowds (``steprot
            experiment scenario_a --robot NAME --navigation sampling --seed S --json``): the
            summary rows by seed, the MPC alone on the crowds its whole body walks.
        groups: Crowd seeds pooled apart, ``(label, seeds)``, from the folder's
            ``seed_groups.toml`` (e.g. the seeds drawn after the settings were frozen).
    """

    name: str
    walks: list[WalkBatch]
    scripts: dict[str, dict[str, Any]]
    executability: list[dict[str, Any]]
    reduced: dict[int, list[dict[str, Any]]] = field(default_factory=dict)
    groups: list[tuple[str, list[int]]] = field(default_factory=list)


SEED_GROUPS = "seed_groups.toml"
"""A robot folder's optional file of seed groups: ``[[group]]`` tables of ``label`` and
``seeds`` (each with a ``walk_S.json``)."""


def _load_groups(folder: Path, seeds: set[int]) -> list[tuple[str, list[int]]]:
    path = folder / SEED_GROUPS
    if not path.is_file():
        return []
    try:
        data = read_toml(path)
    except ConfigError as e:
        raise InputError(str(e), path=path) from e
    tables = data.get("group", [])
    if set(data) - {"group"} or not isinstance(tables, list):
        raise InputError(f"{path}: only [[group]] tables belong here", path=path)
    groups = []
    for i, group in enumerate(tables):
        if (
            not isinstance(group, dict)
            or set(group) != {"label", "seeds"}
            or not isinstance(group["label"], str)
            or not group["label"]
        ):
            raise InputError(
                f"{path}: group {i + 1} must hold exactly a label (text) and seeds", path=path
            )
        label, members = group["label"], group["seeds"]
        if (
            not isinstance(members, list)
            or not members
            or not all(isinstance(m, int) and not isinstance(m, bool) for m in members)
        ):
            raise InputError(
                f"{path}: group {label!r}: seeds must be a list of integers", path=path
            )
        missing = sorted(set(members) - seeds)
        if missing:
            raise InputError(
                f"{path}: group {label!r} names seed {missing[0]}, which has no "
                f"walk_{missing[0]}.json here",
                path=path,
            )
        groups.append((label, sorted(members)))
    return groups


REDUCED_KEYS = ("navigation", "n", "collision_rate", "infeasible_iteration_rate")
"""What the robots page reads from each summary row of a ``reduced_S.json``."""


def _load_reduced(folder: Path) -> dict[int, list[dict[str, Any]]]:
    out = {}
    for path in sorted(folder.glob("reduced_*.json")):
        match = re.fullmatch(r"reduced_(\d+)\.json", path.name)
        if match is None:
            raise InputError(f"{path}: name it reduced_S.json, S the campaign seed", path=path)
        value = read_json(path)
        rows = value.get("summary") if isinstance(value, dict) else None
        if not isinstance(rows, list) or not rows:
            raise InputError(
                f"{path}: no 'summary'; save it with `steprot experiment scenario_a --robot "
                "NAME --navigation sampling --seed S --json`",
                path=path,
            )
        for row in rows:
            missing = [k for k in REDUCED_KEYS if k not in row]
            if missing:
                raise InputError(f"{path}: a summary row lacks {missing}", path=path)
        if not {"none", "sampling"} <= {row["navigation"] for row in rows}:
            raise InputError(
                f"{path}: no navigated rows; run the campaign with --navigation sampling",
                path=path,
            )
        out[int(match.group(1))] = rows
    return out


def load_robots(data: Path) -> list[RobotResults]:
    """Every robot folder of ``data/robots/`` (walk batches, scripted walks, executability).

    Raises:
        InputError: A missing or malformed file (the message names it).
    """
    results = []
    for folder in sorted(p for p in (data / "robots").glob("*") if p.is_dir()):
        scripts = {}
        for scene in SCRIPTS:
            path = folder / f"{scene}.json"
            if path.is_file():
                run = read_json(path)
                missing = [k for k in ("script", "passed", "fell") if k not in run]
                if not isinstance(run, dict) or missing:
                    raise InputError(
                        f"{path}: not a `steprot walk {scene} --robot NAME --json` output",
                        path=path,
                    )
                scripts[scene] = run
        rows: list[dict[str, Any]] = []
        path = folder / "executability.json"
        if path.is_file():
            value = read_json(path)
            if not isinstance(value, list):
                raise InputError(
                    f"{path}: expected the rows of `steprot executability --json`", path=path
                )
            rows = value
        walks = load_walks(folder)
        groups = _load_groups(folder, {b.seed for b in walks})
        results.append(
            RobotResults(folder.name, walks, scripts, rows, _load_reduced(folder), groups)
        )
    return results
