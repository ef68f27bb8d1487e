"""Pool several ``steprot walk --crowd all --json`` outputs into one row of the crowd tables.

The pooled rows of README.md and docs/wholebody.md ("Through the crowds") are these rows:
save each seed's output, then pool them, e.g.::

    for s in 701 702 703 704; do steprot walk --crowd all --seed $s --json > walk_$s.json; done
    python scripts/pool_walks.py walk_70*.json

Prints a markdown row: walks passed, falls, walks with crossings, completed walks with a
landed step beyond tolerance, collision-free share, median infeasible QP share, median
distance, median largest |yaw|, the median and worst landing of the walks that did not fall,
and the median CPU real-time factor (steprot.apps.crowds.crowd_summary gives the shared ones).
``--totals`` adds a line of the fallback table's counts (docs/wholebody.md, "When no QP is
feasible"): stops on both feet and the time standing, MPC steps on a relaxed plan and on the last
resort's plan without pedestrians, pedestrian collisions, walks in which a pedestrian came
within 0.5 m, and MPC steps that started from a stumble (``stumble_steps``; 0 in outputs from
before it was counted).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

from steprot.apps.crowds import crowd_summary


def load_runs(paths: list[Path]) -> list[dict[str, Any]]:
    """The ``runs`` of each batch output, concatenated."""
    runs: list[dict[str, Any]] = []
    for path in paths:
        try:
            batch = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise SystemExit(f"pool_walks: cannot read {path}: {e}") from e
        if not isinstance(batch, dict) or "runs" not in batch:
            raise SystemExit(
                f"pool_walks: {path} is not a batch output (no 'runs'); make it with "
                "`steprot walk --crowd all --seed S --json`"
            )
        runs.extend(batch["runs"])
    return runs


def beyond_tolerance(run: dict[str, Any]) -> bool:
    """A completed walk that landed a step beyond its position or yaw tolerance."""
    return (
        run["outcome"] == "completed"
        and not run["fell"]
        and (
            run["max_step_position_error_m"] > run["step_position_tolerance"]
            or run["max_step_yaw_error_deg"] > run["step_yaw_tolerance_deg"]
        )
    )


def pooled_row(label: str, runs: list[dict[str, Any]]) -> str:
    """The markdown row of the crowd tables for ``runs``."""
    s = crowd_summary(runs)
    standing = [r for r in runs if not r["fell"]]
    if not standing:
        landing = worst = "–"
    else:
        median_mm = 1e3 * statistics.median(r["max_step_position_error_m"] for r in standing)
        median_deg = statistics.median(r["max_step_yaw_error_deg"] for r in standing)
        worst_mm = 1e3 * max(r["max_step_position_error_m"] for r in standing)
        worst_deg = max(r["max_step_yaw_error_deg"] for r in standing)
        landing = f"{median_mm:.1f} mm / {median_deg:.2f}°"
        worst = f"{worst_mm:.1f} mm / {worst_deg:.2f}°"
    cells = [
        f"{s['passed']}/{s['runs']}",
        str(s["falls"]),
        str(s["walks_with_crossings"]),
        str(sum(beyond_tolerance(r) for r in runs)),
        f"{100 * s['collision_free_share']:.0f} %",
        f"{s['median_infeasible_share']:.3f}",
        f"{s['median_distance_m']:.2f}",
        f"{s['median_max_abs_yaw_deg']:.0f}",
        landing,
        worst,
        f"{s['median_cpu_realtime_factor']:.1f}",
    ]
    return f"| {label} | " + " | ".join(cells) + " |"


def totals(runs: list[dict[str, Any]]) -> str:
    """The fallback table's counts over ``runs``, in words."""
    s = crowd_summary(runs)
    stops = sum(int(r["stops"]) for r in runs)
    standing = sum(float(r["standing_s"]) for r in runs)
    collisions = sum(int(r["pedestrian_collisions"]) for r in runs)
    close = sum(float(r["min_pedestrian_distance_m"]) < 0.5 for r in runs)
    return (
        f"{stops} stops on both feet ({standing:.1f} s standing), {s['relaxed_plans']} MPC steps "
        f"on a relaxed plan ({s['plans_without_pedestrians']} without pedestrians), "
        f"{collisions} pedestrian collisions, a pedestrian within 0.5 m in {close} walks, "
        f"{s['stumble_steps']} MPC steps from a stumble"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("batches", nargs="+", type=Path, help="outputs of steprot walk --json")
    parser.add_argument("--label", default="pooled", help="first cell of the row")
    parser.add_argument("--totals", action="store_true", help="also the fallback table's counts")
    args = parser.parse_args(argv)
    runs = load_runs(args.batches)
    print(pooled_row(args.label, runs))
    if args.totals:
        print(totals(runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
