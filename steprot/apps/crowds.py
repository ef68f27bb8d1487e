"""Whole-body walks through many crowds, in parallel, and what they add up to.

``steprot walk --crowd all`` runs one :class:`WalkTask` per stored crowd on a process pool or
a Dask cluster (the executors of :mod:`steprot.campaign.executors`); each worker process keeps
its compiled worlds and its Placo robot between walks. Every walk is a pure function of its
task, so the worker count never changes a result. :func:`crowd_summary` (from
:mod:`steprot.analysis.pool`) gives the figures a user looks at: falls, crossings,
collision-free runs, infeasible QPs, distance, rotation used, landing errors.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from steprot.analysis.pool import crowd_summary as crowd_summary
from steprot.plants.wholebody.result import WalkSummary
from steprot.plants.wholebody.session import WalkCase, WalkRunner
from steprot.resources import DEFAULT_ROBOT


@dataclass(frozen=True)
class WalkTask:
    """One walk of a batch.

    Attributes:
        label: How the walk is named in the output (``"crowd 3"``, ``"no crowd"``).
        crowd: Stored crowd index, or ``None``.
        case: The walk.
    """

    label: str
    crowd: int | None
    case: WalkCase


# One runner (compiled worlds, Placo robot) per worker thread: an in-process Dask cluster runs
# several workers as threads of one process, and a runner is not thread-safe.
_runners = threading.local()


def walk_task(task: WalkTask) -> dict[str, Any]:
    """Walk one task; its JSON summary with ``case`` and ``crowd``."""
    runner = getattr(_runners, "runner", None)
    if runner is None:
        runner = _runners.runner = WalkRunner()
    result = runner.run(task.case)
    return {"case": task.label, "crowd": task.crowd, **WalkSummary.of(result).to_json()}


def walk_all(
    tasks: Sequence[WalkTask],
    *,
    workers: int = 1,
    scheduler: Any = None,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every task; the summaries in the tasks' order.

    Args:
        tasks: The walks.
        workers: Processes (or LocalCluster workers); 1 walks in this process.
        scheduler: ``None`` for the local pool, ``"local"`` or an address for Dask.
        on_result: Called with each summary as it arrives (a progress bar).

    Raises:
        ConfigError: Dask is missing or its scheduler cannot be reached.
    """
    from steprot.campaign.executors import run_in_order

    return run_in_order(walk_task, tasks, workers=workers, scheduler=scheduler, on_result=on_result)


def _label(summary: dict[str, Any]) -> str:
    """How the walk's robot is named (its ``robot.toml`` label)."""
    from steprot.plants.mujoco.robot import load_robot

    return load_robot(str(summary.get("robot", DEFAULT_ROBOT))).label


def describe_walk(summary: dict[str, Any], *, safety_distance: float) -> str:
    """A walk's summary in words (what ``steprot walk`` prints first)."""
    s = summary
    qps, infeasible = int(s["qps"]), int(s["infeasible_qps"])
    causes = ", ".join(f"{k} {v}" for k, v in s["infeasible_causes"].items())
    relaxed, blind = int(s["relaxed_plans"]), int(s["plans_without_pedestrians"])
    worst = float(s["max_relaxation_m"])
    lines = [
        f"{_label(s)} walked {s['duration']:.1f} s ({s['case']}): {s['steps']} steps, "
        f"{s['distance_m']:.2f} m from the start ({s['path_length_m']:.2f} m of path); its "
        f"feet turned up to {s['max_abs_yaw_deg']:.0f}° from the start heading.",
        f"It stopped on both feet {s['stops']} time{'s' * (s['stops'] != 1)} "
        f"({s['standing_s']:.1f} s standing); {infeasible} of {qps} QPs were infeasible"
        + (f" ({causes}; {1e3 * worst:.1f} mm from feasible at most)" if causes else "")
        + (f", {relaxed} of those steps ran the fallback's relaxed plan" if relaxed else "")
        + (f" ({blind} of them without the pedestrians, the last resort)" if blind else "")
        + ".",
    ]
    stumbles = int(s["stumble_steps"])
    if stumbles:
        lines.append(
            f"{stumbles} MPC step{'s' * (stumbles != 1)} started from a stumble (the measured "
            "capture point more than state_feedback_limit from the plan's; the MPC was given "
            "the excess in full)."
        )
    if math.isfinite(s["min_pedestrian_distance_m"]):
        collided = int(s["pedestrian_collisions"])
        lines.append(
            f"Closest pedestrian {s['min_pedestrian_distance_m']:.2f} m; "
            + (
                f"{collided} pedestrian{'s' * (collided != 1)} came within D = "
                f"{safety_distance:g} m."
                if collided
                else f"nobody came within D = {safety_distance:g} m."
            )
        )
    for seg in s.get("script", []):
        start = "-" if seg["start_s"] is None else f"{seg['start_s']:.1f}"
        end = "..." if seg["end_s"] is None else f"{seg['end_s']:.1f} s"
        where = ""
        if seg["final_position"] is not None:
            x, y = seg["final_position"]
            where = f", at ({x:.2f}, {y:.2f}) m heading {seg['final_heading_deg']:.0f}°"
        state = "reached" if seg["reached"] else "NOT reached"
        lines.append(f"  script[{seg['index']}] {seg['kind']:5s} {start}-{end}: {state}{where}")
    verdict = "passed" if s["passed"] else "FAILED"
    lines.append(
        f"Checks: {'a fall' if s['fell'] else 'no fall'}, {s['foot_crossings']} foot "
        f"crossings, landings within {1e3 * s['max_step_position_error_m']:.1f} mm / "
        f"{s['max_step_yaw_error_deg']:.2f}° -> {verdict}"
        + (f" ({s['event']})" if s["event"] else "")
        + "."
    )
    return "\n".join(lines)


def describe_batch(summary: dict[str, Any]) -> str:
    """A batch's :func:`crowd_summary` in words."""
    s = summary
    causes = ", ".join(f"{k} {v}" for k, v in list(s["infeasible_causes"].items())[:4])
    relaxed, blind = int(s["relaxed_plans"]), int(s["plans_without_pedestrians"])
    stumbles = int(s["stumble_steps"])
    return (
        f"{s['passed']} of {s['runs']} walks passed: {s['falls']} "
        f"fall{'s' * (s['falls'] != 1)}, {s['walks_with_crossings']} with foot crossings; "
        f"{100 * s['collision_free_share']:.0f} % without a pedestrian within D; median "
        f"{s['median_distance_m']:.2f} m walked, feet turned {s['median_max_abs_yaw_deg']:.0f}°, "
        f"{100 * s['median_infeasible_share']:.1f} % infeasible QPs"
        + (f" ({causes})" if causes else "")
        + f", {s['median_standing_s']:.1f} s standing"
        + (f"; {relaxed} steps on a fallback's relaxed plan" if relaxed else "")
        + (f" ({blind} without the pedestrians)" if blind else "")
        + (f"; {stumbles} steps from a stumble" if stumbles else "")
        + f"; worst landing {1e3 * s['worst_step_position_error_m']:.1f} mm / "
        f"{s['worst_step_yaw_error_deg']:.2f}°."
    )
