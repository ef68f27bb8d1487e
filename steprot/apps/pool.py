"""``steprot pool FILES...``: several ``steprot walk --crowd all --json`` outputs in one row.

    for s in 701 702 703 704; do steprot walk --crowd all --seed $s --json > walk_$s.json; done
    steprot pool walk_70*.json [--label pooled] [--totals] [--intervals] [--json]

Prints the markdown row of the crowd tables (:mod:`steprot.analysis.pool`): walks passed,
falls, walks with crossings, completed walks with a landed step beyond tolerance,
collision-free share, median infeasible QP share, median distance, median largest |yaw|, the
median and worst landing of the walks that did not fall, and the median CPU real-time factor.
``--totals`` adds a line of the fallback table's counts: stops on both feet and the time
standing, MPC steps on a relaxed plan and on the last resort's plan without pedestrians,
pedestrian collisions, walks in which a pedestrian came within 0.5 m, and MPC steps that
started from a stumble (0 in outputs from before it was counted). ``--intervals`` adds a
line of the walk rates (passed, falls, collision-free, landed beyond tolerance, with
crossings), each with its exact 95 % interval: a rate is a result only when its interval
excludes what it is compared with.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``steprot pool``."""
    parser.add_argument(
        "batches", nargs="+", metavar="FILES", help="outputs of steprot walk --crowd all --json"
    )
    parser.add_argument("--label", default="pooled", help="first cell of the row")
    parser.add_argument("--totals", action="store_true", help="also the fallback table's counts")
    parser.add_argument(
        "--intervals",
        action="store_true",
        help="also each walk rate with its exact 95 %% interval",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object: {label, files, row, summary, beyond_tolerance, landings, "
        "totals, rates}",
    )


def run(args: argparse.Namespace) -> int:
    """Run ``steprot pool``; returns the exit status."""
    from steprot.analysis import pool

    runs = pool.load_runs(args.batches)
    row = pool.pooled_row(args.label, runs)
    if args.json:
        out: dict[str, Any] = {
            "label": args.label,
            "files": list(args.batches),
            "row": row,
            "summary": pool.crowd_summary(runs),
            "beyond_tolerance": sum(pool.beyond_tolerance(r) for r in runs),
            "landings": pool.landings(runs),
            "totals": pool.fallback_counts(runs),
            "rates": pool.rates(runs),
        }
        print(json.dumps(no_nan(out), allow_nan=False))
        return 0
    print(row)
    if args.totals:
        print(pool.totals(runs))
    if args.intervals:
        print(pool.intervals(runs))
    return 0


def no_nan(value: Any) -> Any:
    """``value`` with every NaN float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: no_nan(v) for k, v in value.items()}
    if isinstance(value, list):
        return [no_nan(v) for v in value]
    return value
