"""``steprot envelope``: asked against achieved motion over a grid, and the envelope it gives.

Each cell walks 12 s from rest at a constant asked ``(forward, left, turn rate)``
(:mod:`steprot.campaign.envelope`); the command prints one line per cell and the envelope
(``--json``: one object ``{model, robot_profile, cells, envelope}``), draws asked against
achieved (``--plot FILE``) and writes the envelope file the whole-body walk reads
(``--write [FILE]``, default ``robots/talos/envelope.toml``); without ``--write`` the whole
body's cells are compared with that file (up to date or not; a missing or malformed file is
an error naming it). ``--cells FILE`` rebuilds the output and the file from a saved
``--json`` instead of walking. ``--gait navigated`` measures the gait of the walks that are
not scripted instead (straight ahead only; its file is ``envelope_navigated.toml``).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path
from typing import Any

from steprot.errors import ConfigError
from steprot.options import add_parallel_arguments, output_file
from steprot.resources import DEFAULT_ROBOT as DEFAULT
from steprot.scenario.flags import robot_argument

log = logging.getLogger(__name__)


# The offscreen GL backend is chosen when mujoco is imported: pick one that works headless.
os.environ.setdefault("MUJOCO_GL", "egl")


def write_command(robot: str, model: str = "wholebody", gait: str = "script") -> str:
    """How a robot's generated envelope file is regenerated (its header says it).

    For Talos's whole body ``steprot envelope --json --write >
    docs/results/data/envelope_wholebody.json``; with ``--robot NAME`` and ``--gait
    navigated`` their data files suffixed ``_navigated``, ``_NAME``; with ``--model
    reduced`` and a FILE for the reduced model.
    """
    flag = "" if gait == "script" else f" --gait {gait}"
    if model != "wholebody":
        return f"steprot envelope --model {model} --robot {robot}{flag} --write FILE"
    robot_flag = "" if robot == DEFAULT else f" --robot {robot}"
    suffix = ("" if gait == "script" else f"_{gait}") + ("" if robot == DEFAULT else f"_{robot}")
    return (
        f"steprot envelope{robot_flag}{flag} --json --write > "
        f"docs/results/data/envelope_wholebody{suffix}.json"
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``steprot envelope``."""
    parser.add_argument(
        "--model",
        default="wholebody",
        help="what walks the cells: wholebody (the robot in MuJoCo) or reduced (default: "
        "wholebody)",
    )
    robot_argument(parser, default=DEFAULT)
    parser.add_argument(
        "--gait",
        default="script",
        help="which gait walks the cells: script (a script's walk segments, the full grid) "
        "or navigated (the walks that are not scripted, straight ahead) (default: script)",
    )
    parser.add_argument(
        "--robot-profile",
        metavar="NAME",
        help=f"reduced-model profile of the MPC: a robot (the same as --robot NAME), or paper "
        f"(Table I, --model reduced only) (default: {DEFAULT})",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--plot", type=output_file, metavar="FILE", help="draw asked against achieved (PNG)"
    )
    parser.add_argument(
        "--write",
        nargs="?",
        const="",
        metavar="FILE",
        help="write the envelope file (default FILE: robots/ROBOT/envelope.toml, or "
        "envelope_navigated.toml with --gait navigated, which the robot's whole-body walk "
        "reads; --model reduced needs a FILE)",
    )
    parser.add_argument(
        "--cells",
        metavar="FILE",
        help="take the cells from a saved --json output instead of walking them",
    )
    add_parallel_arguments(parser, what="the cells")


def _write_path(args: argparse.Namespace) -> Path | None:
    """Where ``--write`` writes, checked before any cell walks."""
    from steprot.options import unwritable

    if args.write is None:
        return None
    if args.write == "":
        default = _robot_path(args)
        if args.model != "wholebody":
            raise ConfigError(
                f"--write without a FILE writes robots/{args.robot_profile}/{default.name}, the "
                "whole-body walk's: give a FILE for the reduced model",
                field="write",
            )
        return default
    reason = unwritable(args.write)
    if reason is not None:
        raise ConfigError(f"--write {args.write} cannot be written: {reason}", field="write")
    return Path(args.write)


def _robot_path(args: argparse.Namespace) -> Path:
    """The robot's file of the gait: ``envelope.toml`` or ``envelope_navigated.toml``."""
    from steprot.plants.wholebody import profile

    if args.gait == "navigated":
        return profile.navigated_file(args.robot_profile)
    return profile.envelope_file(args.robot_profile)


def _check(args: argparse.Namespace) -> None:
    from steprot.campaign.envelope import GAITS
    from steprot.campaign.execute import check_model

    check_model(args.model)
    if args.gait not in GAITS:
        raise ConfigError(
            f"--gait {args.gait!r} is unknown; valid: {', '.join(GAITS)}",
            field="gait",
            value=args.gait,
        )
    from steprot.resources import robot_names

    if args.robot is not None and args.robot_profile not in (None, args.robot):
        raise ConfigError(
            f"--robot {args.robot} and --robot-profile {args.robot_profile} name different "
            "robots: give one",
            field="robot_profile",
            value=args.robot_profile,
        )
    args.robot_profile = args.robot or args.robot_profile or DEFAULT
    robots = robot_names()
    if args.robot_profile not in (*robots, "paper"):
        raise ConfigError(
            f"--robot {args.robot_profile!r} is unknown; valid: {', '.join(robots)}, paper",
            field="robot_profile",
            value=args.robot_profile,
        )
    if args.model == "wholebody" and args.robot_profile == "paper":
        raise ConfigError(
            "--robot-profile 'paper' is not walkable by the whole body; valid: "
            f"{', '.join(robots)} (paper is for --model reduced)",
            field="robot_profile",
            value=args.robot_profile,
        )


def _saved_cells(path: str, model: str, profile: str, gait: str) -> list[dict[str, Any]]:
    """The cells of a saved ``--json`` output of the same model, profile and gait."""
    file = Path(path)
    try:
        data = json.loads(file.read_text())
        cells = data["cells"]
        saved = (data["model"], data["robot_profile"], data.get("gait", "script"))
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
        raise ConfigError(
            f"--cells {path}: not a saved `steprot envelope --json` output ({e})", field="cells"
        ) from e
    if saved != (model, profile, gait):
        raise ConfigError(
            f"--cells {path} holds model {saved[0]}, profile {saved[1]}, gait {saved[2]}: asked "
            f"{model}, {profile}, {gait}",
            field="cells",
        )
    return list(cells)


def output(
    cells: list[dict[str, Any]], model: str, profile: str, gait: str = "script"
) -> dict[str, Any]:
    """The ``--json`` object of measured cells."""
    from steprot.campaign.envelope import envelope_json, envelope_of, navigated_of

    envelope: dict[str, Any] | None
    try:
        if gait == "navigated":
            tracked, walked = navigated_of(cells)
            envelope = {
                "shape": "circle",
                "tracked_mps": round(tracked, 3),
                "walked_mps": round(walked, 3),
            }
        else:
            envelope = envelope_json(envelope_of(cells))
    except ConfigError as e:  # the cells stay worth printing; --write says why it cannot
        log.warning("no envelope: %s", e)
        envelope = None
    return {
        "model": model,
        "robot_profile": profile,
        "gait": gait,
        "cells": cells,
        "envelope": envelope,
    }


def envelope_file_text(data: dict[str, Any]) -> str:
    """The envelope file of a ``--json`` object (what ``--write`` writes)."""
    from steprot.campaign.envelope import envelope_of, navigated_of
    from steprot.loop.envelope_file import envelope_text, navigated_text

    gait = data.get("gait", "script")
    header = (
        "Generated by `steprot envelope --write`: do not edit, regenerate with\n"
        f"  {write_command(data['robot_profile'], data['model'], gait)}\n"
        f"(model {data['model']}, robot profile {data['robot_profile']}, {gait} gait; "
        "docs/envelope.md). "
    )
    if gait == "navigated":
        tracked, walked = navigated_of(data["cells"])
        return navigated_text(
            tracked,
            walked,
            model=data["model"],
            robot_profile=data["robot_profile"],
            header=header
            + "The largest\nspeed straight ahead below which every cell is within tolerance "
            "(tracked),\nand below which none falls (walked: a walk that is not scripted is "
            "cut to it).",
        )
    header += (
        "The polygon of\nthe cells within tolerance in the robot's heading frame, and its turn "
        "rate."
    )
    return envelope_text(
        envelope_of(data["cells"]),
        model=data["model"],
        robot_profile=data["robot_profile"],
        header=header,
    )


def _robot_file(args: argparse.Namespace) -> Path | None:
    """The robot's envelope file these cells are compared with (whole body), read now.

    Raises:
        ConfigError: The file is missing or malformed (naming it), unless ``--write``
            rewrites it.
    """
    from steprot.loop.envelope_file import load_envelope, load_navigated

    if args.model != "wholebody" or args.write is not None:
        return None
    path = _robot_path(args)
    (load_navigated if args.gait == "navigated" else load_envelope)(path)
    return path


def run(args: argparse.Namespace) -> int:
    """Run ``steprot envelope``; returns the exit status."""
    _check(args)
    target = _write_path(args)
    current = _robot_file(args)
    if args.cells is not None:
        cells = _saved_cells(args.cells, args.model, args.robot_profile, args.gait)
    else:
        cells = _measure(args)
    data = output(cells, args.model, args.robot_profile, args.gait)
    if target is not None:
        target.write_text(envelope_file_text(data))
    if args.plot:
        from steprot.campaign.figures import envelope_figure

        Path(args.plot).write_bytes(envelope_figure(data))
    if args.json:
        print(json.dumps(data))
    else:
        _print(data)
        if target is not None:
            print(f"wrote {target}")
        elif current is not None and data["envelope"] is not None:
            same = current.read_text() == envelope_file_text(data)
            print(
                f"{current}: "
                + ("up to date" if same else "differs from these cells: rewrite it with --write")
            )
    return 0


def _measure(args: argparse.Namespace) -> list[dict[str, Any]]:
    from tqdm import tqdm

    from steprot.campaign.envelope import measure_all, tasks_for

    tasks = tasks_for(args.model, robot_profile=args.robot_profile, gait=args.gait)
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    with tqdm(total=len(tasks), unit="cell", disable=args.quiet, dynamic_ncols=True) as bar:
        return measure_all(
            tasks, workers=workers, scheduler=args.scheduler, on_result=lambda _: bar.update()
        )


def _print(data: dict[str, Any]) -> None:
    gait = data.get("gait", "script")
    print(f"{data['model']} ({data['robot_profile']} profile, {gait} gait): asked -> achieved")
    for c in data["cells"]:
        ax, ay, aw = c["asked"]
        vx, vy, wz = c["achieved"]
        verdict = "within" if c["within"] else ("FELL" if c["fell"] else "outside")
        print(
            f"  ({ax:+.2f}, {ay:+.2f}) m/s {aw:+5.1f}°/s -> ({vx:+.3f}, {vy:+.3f}) m/s "
            f"{wz:+6.2f}°/s: error {c['velocity_error_mps']:.3f} m/s, "
            f"{c['turn_rate_error_dps']:.2f}°/s, {verdict}"
        )
    e = data["envelope"]
    if e is None:
        print("envelope: none (no turn on the spot within both ways, or too few directions)")
        return
    if "tracked_mps" in e:
        print(
            f"navigated gait: tracks {e['tracked_mps']:.2f} m/s straight ahead, walks "
            f"{e['walked_mps']:.2f} without a fall"
        )
        return
    print(
        f"envelope: {e['forward_mps']:.2f} m/s forward, {e['backward_mps']:.2f} backward, "
        f"{e['left_mps']:.2f} left, {e['right_mps']:.2f} right, turning at "
        f"{e['turn_rate_dps']:.1f}°/s"
    )


if __name__ == "__main__":  # pragma: no cover
    parser = argparse.ArgumentParser(prog="steprot envelope")
    add_arguments(parser)
    sys.exit(run(parser.parse_args()))
