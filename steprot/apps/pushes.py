"""``steprot pushes``: the push-recovery table of Talos walking straight, after IHMC's tests.

Per cell (inward, outward, forward, backward at 20, 45 and 70 % of a single support, and
standing to the left, right, front and back; :mod:`steprot.campaign.pushes`) the largest
``Δv`` after which Talos walks 6 more steps (standing: stays up 5 s) with no fall and no
crossing. Prints one line per cell (``--json``: one object ``{speed, robot, model,
cells}``), draws the polar table (``--plot FILE``), runs the cells in parallel
(``--workers``). ``--map DV`` instead pushes by ``DV`` at every tenth of a step in eight
directions, one walk each, and prints which passed (``--json``: ``{speed, robot, model, dv,
map}``). ``--model reduced`` pushes the robot's walk MPC alone on the reduced model instead
(walking cells only), so that the MPC's own recovery can be told from the whole body's.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from steprot.options import add_parallel_arguments, number, output_file
from steprot.resources import DEFAULT_ROBOT
from steprot.scenario.flags import robot_argument

# The offscreen GL backend is chosen when mujoco is imported: pick one that works headless.
os.environ.setdefault("MUJOCO_GL", "egl")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``steprot pushes``."""
    parser.add_argument(
        "--speed",
        type=number(low=0.0, unit="m/s"),
        default=0.5,
        help="walking speed of the walking cells [m/s] (default: 0.5)",
    )
    robot_argument(parser, default="talos")
    parser.add_argument(
        "--model",
        default="wholebody",
        help="what is pushed: the whole body in MuJoCo, or the robot's walk MPC alone on the "
        "reduced model (a force on the CoM over the push; walking cells only) (default: "
        "wholebody)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--plot", type=output_file, metavar="FILE", help="draw the polar table (PNG)"
    )
    parser.add_argument(
        "--map",
        type=number(low=0.0, high=1.5, strict=True, unit="m/s"),
        metavar="DV",
        help="instead of the table, push by DV [m/s] at every tenth of a step in eight "
        "directions and show which walks pass",
    )
    add_parallel_arguments(parser, what="the cells")


def run(args: argparse.Namespace) -> int:
    """Run ``steprot pushes``; returns the exit status."""
    from tqdm import tqdm

    from steprot.campaign.pushes import map_points, measure_all, tasks_for
    from steprot.errors import ConfigError

    mapping = args.map is not None
    if mapping and args.plot:
        raise ConfigError("--plot draws the table; it is not drawn with --map", field="plot")
    tasks = (
        map_points(args.map, args.speed, robot=args.robot, model=args.model)
        if mapping
        else tasks_for(args.speed, robot=args.robot, model=args.model)
    )
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    unit = "walk" if mapping else "cell"
    with tqdm(total=len(tasks), unit=unit, disable=args.quiet, dynamic_ncols=True) as bar:
        entries = measure_all(
            tasks, workers=workers, scheduler=args.scheduler, on_result=lambda _: bar.update()
        )
    data: dict[str, Any] = {
        "speed": args.speed,
        "robot": args.robot or DEFAULT_ROBOT,
        "model": args.model,
    }
    if mapping:
        data.update(dv=args.map, map=entries)
        print(json.dumps(data) if args.json else describe_map(data))
        return 0
    data["cells"] = entries
    if args.plot:
        from steprot.campaign.figures import pushes_figure

        Path(args.plot).write_bytes(pushes_figure(data))
    print(json.dumps(data) if args.json else describe(data))
    return 0


def describe_map(data: dict[str, Any]) -> str:
    """The map as a grid: a row per share of the step, a column per direction."""
    angles = sorted({e["angle_deg"] for e in data["map"]})
    shares = sorted({e["share"] for e in data["map"]})
    passed = {(e["share"], e["angle_deg"]): e["passed"] for e in data["map"]}
    support = {e["share"]: e["support"] for e in data["map"]}
    lines = [
        f"pushes of {data['dv']:g} m/s, walking {data['speed']:g} m/s"
        + (", the MPC alone (reduced model)" if data.get("model") == "reduced" else "")
        + ": '.' walked out of, 'X' fell or crossed",
        "directions [deg] from ahead, 90 outward (the swing foot's side), 270 inward:",
        "step share  support  " + " ".join(f"{a:>4}" for a in angles),
    ]
    for s in shares:
        marks = " ".join(f"{'.' if passed[(s, a)] else 'X':>4}" for a in angles)
        lines.append(f"{s:>10.0%}  {support[s]:>7}  {marks}")
    return "\n".join(lines)


def describe(data: dict[str, Any]) -> str:
    """The table in words: one line per cell."""
    model = ", the MPC alone (reduced model)" if data.get("model") == "reduced" else ""
    lines = [f"push recovery, walking {data['speed']:g} m/s{model} (largest Δv walked out of):"]
    for c in data["cells"]:
        value = "none (fails unpushed)" if c["max_dv"] is None else f"{c['max_dv']:.2f} m/s"
        if c["capped"]:
            value += " (the grid's largest)"
        tried = ", ".join(f"{w['dv']:.2f}{'+' if w['passed'] else '-'}" for w in c["walks"])
        lines.append(f"  {c['phase']:>8} {c['direction']:>8}: {value:>10}  (tried {tried})")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    parser = argparse.ArgumentParser(prog="steprot pushes")
    add_arguments(parser)
    sys.exit(run(parser.parse_args()))
