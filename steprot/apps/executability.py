"""``steprot executability``: which rotations a robot (Talos by default) executes, per Δθ and case.

For every Δθ and case (straight, turning at the interval's limit Δθ/2 per step, crowd walks)
the MPC plans with the robot's profile and its full body walks it. A row reports the largest
*planned* yaw change per step (what the reduced model allowed), the largest executed one,
the landed-step errors, the closest foot-to-foot gap, the hip-yaw margin (the asymmetric
limit −0.35…1.57 rad) and the tightest leg joint, and whether the walk passed. A planned
step the robot could not take (fall, crossing, landing off the plan) is the finding.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from steprot.scenario import Scenario

os.environ.setdefault("MUJOCO_GL", "egl")

from steprot.options import integer, number, output_file  # noqa: E402
from steprot.scenario.flags import robot_argument  # noqa: E402


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``steprot executability``."""
    parser.add_argument(
        "scenario",
        nargs="?",
        default="scenario_a",
        help="scenario giving the crowds and MPC (default: scenario_a)",
    )
    robot_argument(parser, default="the scenario's [robot] profile, else talos")
    parser.add_argument(
        "--dtheta",
        type=number(low=0.0, unit="deg"),
        nargs="+",
        default=[0.0, 15.0, 30.0],
        help="Δθ values [deg] (default: 0 15 30; a robot's stepping region is derived for "
        "relative yaws up to 30°)",
    )
    parser.add_argument(
        "--speed", type=number(low=0.0, unit="m/s"), default=0.3, help="reference speed [m/s]"
    )
    parser.add_argument(
        "--duration",
        type=number(low=0.0, strict=True, unit="s"),
        default=8.0,
        help="walk per case [s]",
    )
    parser.add_argument("--crowds", type=integer(low=0), default=2, help="crowd cases per Δθ")
    parser.add_argument(
        "--seed", type=integer(low=0), default=None, help="crowd seed (default: the scenario's)"
    )
    parser.add_argument("--png", type=output_file, default="executability.png", help="figure path")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")


def _row(label: str, dtheta_deg: float, result: Any, hip_yaws: tuple[str, ...]) -> dict[str, Any]:
    from steprot.plants.wholebody.result import WalkSummary

    steps = result.landings
    planned = [
        abs(math.remainder(s.planned.yaw - p.landed.yaw, math.tau))
        for p, s in zip(steps[:-1], steps[1:], strict=True)
    ]
    x = result.extras
    margins = x.leg_joint_margins
    hip = min((margins.get(j, math.inf) for j in hip_yaws), default=math.inf)
    legs = {k: v for k, v in margins.items() if k not in hip_yaws}
    tight = min(legs, key=lambda k: legs[k]) if legs else ""
    return {
        "dtheta_deg": dtheta_deg,
        "case": label,
        "passed": WalkSummary.of(result).passed,
        "outcome": result.outcome.value,
        "steps": len(steps),
        "planned_yaw_change_deg": math.degrees(max(planned, default=0.0)),
        "executed_yaw_change_deg": math.degrees(result.max_yaw_change),
        "step_error_mm": 1e3 * result.max_step_position_error,
        "step_yaw_error_deg": math.degrees(result.max_step_yaw_error),
        "foot_crossings": x.foot_crossings,
        "min_foot_gap_mm": 1e3 * x.min_foot_gap_m,
        "hip_yaw_margin_deg": math.degrees(hip),
        "tightest_leg_joint": tight,
        "leg_margin_deg": math.degrees(legs[tight]) if tight else math.nan,
        "infeasible_qps": result.n_infeasible,
        "event": result.event,
    }


def sweep(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Run every (Δθ, case) and return the table rows.

    Every case is built before the first walks, so a Δθ the robot's profile rejects (e.g.
    beyond the yaw range its stepping region was derived for) fails at once.
    """
    from steprot.plants.mujoco.robot import load_robot
    from steprot.plants.wholebody.session import WalkRunner

    scenario = _scenario(args)
    cases = [case for dtheta in args.dtheta for case in _cases(args, scenario, dtheta)]
    runner = WalkRunner()
    return [
        _row(label, dtheta, runner.run(case), load_robot(case.robot).hip_yaws)
        for label, dtheta, case in cases
    ]


def _scenario(args: argparse.Namespace) -> Scenario:
    """The swept scenario: its crowds drawn with ``--seed``, enough of them for ``--crowds``."""
    from steprot.errors import ConfigError
    from steprot.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if args.seed is not None:
        scenario = dataclasses.replace(scenario, seed=args.seed)
    if args.crowds > scenario.crowd_count:
        raise ConfigError(
            f"--crowds {args.crowds} is out of range: {scenario.name} stores "
            f"{scenario.crowd_count} crowds",
            field="crowds",
            value=args.crowds,
        )
    return scenario


def _cases(
    args: argparse.Namespace, scenario: Scenario, dtheta: float
) -> list[tuple[str, float, Any]]:
    """The straight, turning and crowd cases of one Δθ [deg]."""
    from steprot.crowd import crowd_for
    from steprot.plants.wholebody.session import case_from_scenario

    sc = dataclasses.replace(
        scenario, mpc=dataclasses.replace(scenario.mpc, dtheta=math.radians(dtheta))
    )
    base = dataclasses.replace(
        case_from_scenario(sc, crowd_id=None, robot=args.robot),
        speed=args.speed,
        duration=args.duration,
    )
    cases = [("straight", dtheta, base)]
    if dtheta > 0:  # turn at the interval's limit: Δθ/2 per step, 90° in all
        per_step = math.radians(dtheta / 2) / sc.mpc.step_duration
        turn = dataclasses.replace(base, turn=math.radians(90.0), turn_rate=per_step)
        cases.append(("turn", dtheta, turn))
    for i in range(args.crowds):
        crowd = crowd_for(sc.crowd, sc.seed, i)
        cases.append((f"crowd {i}", dtheta, dataclasses.replace(base, crowd=crowd)))
    return cases


def plot(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """Planned vs executed yaw change per step, pass/fail marked; margins below."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.6), dpi=90)
    ax, bx = fig.subplots(1, 2)
    for r in rows:
        style = dict(
            marker="o" if r["passed"] else "x", color="tab:green" if r["passed"] else "tab:red"
        )
        ax.scatter(r["dtheta_deg"], r["planned_yaw_change_deg"], **style)
        bx.scatter(r["dtheta_deg"], r["min_foot_gap_mm"], **style)
    dth = sorted({r["dtheta_deg"] for r in rows})
    ax.plot(dth, [d / 2 for d in dth], "k--", lw=0.8, label="interval limit Δθ/2")
    ax.set(
        xlabel="Δθ [deg]",
        ylabel="largest planned yaw change / step [deg]",
        title="o passed, x failed",
    )
    ax.legend(loc="upper left", fontsize=8)
    bx.set(xlabel="Δθ [deg]", ylabel="closest sole footprint gap [mm]")
    bx.axhline(0.0, color="k", lw=0.8)
    fig.tight_layout()
    fig.savefig(path)

    return Path(path)


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print the table, write the PNG."""
    rows = sweep(args)
    if args.json:
        print(json.dumps(rows))
    else:
        cols = (
            "dtheta_deg",
            "case",
            "passed",
            "steps",
            "planned_yaw_change_deg",
            "executed_yaw_change_deg",
            "step_error_mm",
            "step_yaw_error_deg",
            "foot_crossings",
            "min_foot_gap_mm",
            "hip_yaw_margin_deg",
            "tightest_leg_joint",
            "leg_margin_deg",
            "event",
        )
        print("| " + " | ".join(cols) + " |")
        print("|" + "---|" * len(cols))
        for r in rows:
            print(
                "| "
                + " | ".join(f"{r[c]:.1f}" if isinstance(r[c], float) else str(r[c]) for c in cols)
                + " |"
            )
    plot(rows, args.png)
    return 0
