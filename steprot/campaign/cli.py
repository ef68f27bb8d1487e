"""``steprot experiment SCENARIO``: run a scenario's campaign and draw Fig. 5 (and Fig. 4).

Examples::

    steprot experiment scenario_b --out results/b           # 600 runs on every core
    steprot experiment scenario_b --out results/b --json    # + machine-readable summary
    steprot experiment scenario_a --plot                    # Fig. 4 in results/scenario_a
    steprot experiment scenario_b --scheduler local         # on a Dask LocalCluster
    steprot experiment scenario_b --scheduler tcp://head:8786 --save-runs
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import Any

from steprot.campaign.execute import simulate_run
from steprot.campaign.figures import fig4
from steprot.campaign.records import RunKey
from steprot.campaign.runner import CampaignResult, at_robot_speed, run_campaign
from steprot.campaign.store import CampaignStore
from steprot.errors import ConfigError
from steprot.navigation import NAVIGATORS, NavigatorName
from steprot.options import add_parallel_arguments, integer, output_folder, unwritable
from steprot.scenario import Scenario, available_scenarios, load_scenario
from steprot.scenario.flags import (
    crowd_model_arguments,
    robot_argument,
    with_crowd_model,
    with_robot,
)

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``steprot experiment``."""
    parser.add_argument(
        "scenario",
        metavar="SCENARIO",
        help=f"scenario name ({', '.join(available_scenarios())}) or path to a .toml file",
    )
    parser.add_argument(
        "--out",
        type=output_folder,
        default=None,
        metavar="DIR",
        help="output directory (default: results/<scenario name>); an "
        "existing one made with the same config is resumed",
    )
    parser.add_argument(
        "--crowds",
        type=integer(low=1),
        default=None,
        metavar="K",
        help="number of stored crowds (default: the scenario's crowd.count)",
    )
    parser.add_argument(
        "--seed",
        type=integer(low=0),
        default=None,
        metavar="S",
        help="campaign seed (default: the scenario's seed)",
    )
    add_parallel_arguments(parser, what="the runs")
    parser.add_argument(
        "--navigation",
        metavar="NAME",
        default=None,
        help="also run the grid with this navigator (e.g. sampling): its runs are extra rows "
        "beside the paper's (navigation none); 'none' runs only the paper's (default: the "
        "scenario's [grid] navigation)",
    )
    parser.add_argument(
        "--save-runs",
        action="store_true",
        help="save every run's trajectory under DIR/trajectories/*.npz",
    )
    parser.add_argument(
        "--plot",
        action="store_true",
        help="also draw Fig. 4 (footsteps, CoM and pedestrian paths) of one run",
    )
    parser.add_argument(
        "--plot-crowd",
        type=integer(low=0),
        default=None,
        metavar="ID",
        help="crowd of the Fig. 4 run (default: the first that completed the "
        "whole duration at the first grid point)",
    )
    parser.add_argument(
        "--json", action="store_true", help='print {"runs", "wall_s", "summary": [...]} on stdout'
    )
    crowd_model_arguments(parser)
    robot_argument(
        parser,
        default="the scenario's [robot] profile; a robot with its own speed ([reference] speed "
        "of its wholebody.toml, G1) walks at it",
    )


def _scenario(args: argparse.Namespace) -> Scenario:
    scenario = with_robot(args, with_crowd_model(args, load_scenario(args.scenario)))
    scenario = at_robot_speed(scenario)
    changes: dict[str, Any] = {}
    if args.crowds is not None:
        changes["crowd_count"] = args.crowds
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.navigation is not None:
        if args.navigation not in NAVIGATORS:
            raise ConfigError(
                f"--navigation {args.navigation!r} is unknown; valid: {', '.join(NAVIGATORS)}",
                field="navigation",
                value=args.navigation,
            )
        names: tuple[NavigatorName, ...] = (
            ("none",) if args.navigation == "none" else ("none", args.navigation)
        )
        changes["grid"] = dataclasses.replace(scenario.grid, navigation=names)
    return dataclasses.replace(scenario, **changes) if changes else scenario


def _plot_fig4(scenario: Scenario, result: CampaignResult, crowd: int | None) -> Path:
    method, dtheta, iterations = scenario.grid.points()[0]
    first = [
        r
        for r in result.records
        if (r.key.method, r.key.dtheta_deg, r.key.iterations) == (method, dtheta, iterations)
    ]
    if crowd is None:
        crowd = next((r.key.crowd_id for r in first if r.outcome == "completed"), 0)
    if not 0 <= crowd < scenario.crowd_count:
        raise ConfigError(
            f"--plot-crowd {crowd} is out of range 0..{scenario.crowd_count - 1}",
            field="plot_crowd",
            value=crowd,
        )
    key = RunKey(method, dtheta, iterations, crowd)
    run = simulate_run(scenario, key)  # deterministic: the same run as in the table
    settings = scenario.settings_for(method, dtheta, iterations)
    title = (
        f"{scenario.name}: {method}, Δθ = {dtheta:g}°, I = {iterations}, crowd {crowd} "
        f"(M = {scenario.crowd.size}): {run.outcome.value} at t = {run.end_time:g} s, "
        f"{len(run.extras.steps)} steps"
    )
    png = fig4(run, settings, title=title, pedestrian_radius=scenario.crowd.radius)
    return CampaignStore(result.out_dir, scenario).write("fig4.png", png)


def run(args: argparse.Namespace) -> int:
    """Run ``steprot experiment``."""
    scenario = _scenario(args)
    out = args.out if args.out is not None else Path("results") / scenario.name
    reason = unwritable(out, folder=True)  # the default one, checked before any run
    if reason is not None:
        raise ConfigError(f"--out {out} cannot be written: {reason}", field="out", value=str(out))
    result = run_campaign(
        scenario,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        save_runs=args.save_runs,
        progress=not args.quiet,
    )
    if args.plot:
        path = _plot_fig4(scenario, result, args.plot_crowd)
        log.info("Fig. 4 written to %s", path)
    if args.json:
        json.dump(result.to_json(), sys.stdout)
        sys.stdout.write("\n")
    else:
        print(
            f"{len(result.records)} runs ({result.executed} executed, {result.resumed} "
            f"resumed) in {result.wall_s:.1f} s -> {result.out_dir}",
            file=sys.stderr,
        )
        for g in result.summary:
            print(
                f"  {g.method:4s} Δθ={g.dtheta_deg:4g}° I={g.iterations}"
                + ("" if g.navigation == "none" else f" {g.navigation}")
                + f": infeasible {100 * g.infeasible_iteration_rate:5.2f} %, collisions "
                f"{100 * g.collision_rate:5.1f} %, failures {100 * g.failure_rate:5.1f} %, "
                f"footprint overlaps {100 * g.footprint_overlap_rate:5.1f} % (n={g.n})",
                file=sys.stderr,
            )
    return 0
