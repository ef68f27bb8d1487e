"""The Fig. 5 quantities per (method, Δθ, I, navigation), with 95 % Wilson score intervals.

- infeasible-iteration rate: infeasible QPs / all QPs, pooled over the group's runs;
- collision rate: runs that ended with the CoM within D of a pedestrian / runs;
- failure rate: runs that ended on a violated true constraint / runs;
- footprint-overlap rate: runs with at least one landing whose real sole intersects the
  previous foot's / runs (not part of the paper's label: a kinematic failure for a real
  robot that the paper's constraints (2) allow and the safe distance (5) rules out).

The Wilson interval treats its trials as independent. That holds for runs (distinct crowds),
not for the QPs of one run (consecutive QPs are correlated), so the interval of the
infeasible-iteration rate is narrower than its real uncertainty.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Any

from steprot.campaign.records import RunRecord

Z_95 = 1.959963984540054
"""Standard normal quantile of 0.975."""


def wilson_interval(successes: int, trials: int, *, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Args:
        successes: Number of events.
        trials: Number of trials (0 gives the uninformative ``(0, 1)``).
        z: Normal quantile (1.96 for 95 %).

    Returns:
        ``(low, high)``, within ``[0, 1]``.

    Raises:
        ValueError: ``successes`` outside ``0..trials``.
    """
    if not 0 <= successes <= trials:
        raise ValueError(f"successes = {successes} must lie in 0..trials = {trials}")
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    z2 = z * z
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    # Exact at the ends (avoids 1e-17 below 0 from round-off).
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


@dataclass(frozen=True)
class GroupSummary:
    """One row of the summary table: one (method, Δθ, I) over its crowds.

    Attributes:
        method: ``"safe"`` or ``"sqp"``.
        dtheta_deg: Δθ [deg].
        iterations: I.
        navigation: The navigator (``"none"``: the paper's runs).
        n: Runs.
        n_qps: QPs over the runs.
        n_infeasible: Infeasible QPs.
        infeasible_iteration_rate: ``n_infeasible / n_qps``.
        infeasible_iteration_ci_low, infeasible_iteration_ci_high: Its 95 % interval.
        collisions: Runs ended by a collision.
        previewed_collisions: Of those, the ones while executing a fallback plan.
        collision_rate: ``collisions / n``.
        collision_ci_low, collision_ci_high: Its 95 % interval.
        failures: Runs ended by a non-previewed failure.
        failure_rate: ``failures / n``.
        failure_ci_low, failure_ci_high: Its 95 % interval.
        completed: Runs that lasted the whole duration.
        plan_violation_runs: Runs in which some MPC plan (not necessarily its executed
            part) violated a true constraint beyond the tolerance.
        plan_violation_rate: ``plan_violation_runs / n``.
        footprint_overlap_runs: Runs with at least one footprint overlap.
        footprint_overlap_rate: ``footprint_overlap_runs / n``.
        footprint_overlap_ci_low, footprint_overlap_ci_high: Its 95 % interval.
        max_footprint_overlap_m: The deepest overlap over the runs [m].
    """

    method: str
    dtheta_deg: float
    iterations: int
    navigation: str
    n: int
    n_qps: int
    n_infeasible: int
    infeasible_iteration_rate: float
    infeasible_iteration_ci_low: float
    infeasible_iteration_ci_high: float
    collisions: int
    previewed_collisions: int
    collision_rate: float
    collision_ci_low: float
    collision_ci_high: float
    failures: int
    failure_rate: float
    failure_ci_low: float
    failure_ci_high: float
    completed: int
    plan_violation_runs: int
    plan_violation_rate: float
    footprint_overlap_runs: int
    footprint_overlap_rate: float
    footprint_overlap_ci_low: float
    footprint_overlap_ci_high: float
    max_footprint_overlap_m: float

    def row(self) -> dict[str, Any]:
        """Every column by name."""
        return asdict(self)


SUMMARY_COLUMNS: tuple[str, ...] = tuple(GroupSummary.__dataclass_fields__)


def summarise(records: Iterable[RunRecord]) -> list[GroupSummary]:
    """Group run records by (method, Δθ, I, navigation), the paper's groups first.

    Args:
        records: Run records, in any order.

    Returns:
        One :class:`GroupSummary` per grid point present.
    """
    groups: dict[tuple[bool, str, str, float, int], list[RunRecord]] = {}
    for r in records:
        k = r.key
        groups.setdefault(
            (k.navigation != "none", k.navigation, k.method, k.dtheta_deg, k.iterations), []
        ).append(r)
    out = []
    for (_, navigation, method, dtheta, iterations), runs in sorted(groups.items()):
        n = len(runs)
        n_qps = sum(r.n_qps for r in runs)
        n_inf = sum(r.n_infeasible for r in runs)
        coll = [r for r in runs if r.outcome == "collision"]
        fails = sum(r.outcome == "failure" for r in runs)
        inf_ci = wilson_interval(n_inf, n_qps)
        coll_ci = wilson_interval(len(coll), n)
        fail_ci = wilson_interval(fails, n)
        overlaps = sum(r.footprint_overlaps > 0 for r in runs)
        overlap_ci = wilson_interval(overlaps, n)
        out.append(
            GroupSummary(
                method=method,
                dtheta_deg=dtheta,
                iterations=iterations,
                navigation=navigation,
                n=n,
                n_qps=n_qps,
                n_infeasible=n_inf,
                infeasible_iteration_rate=n_inf / n_qps if n_qps else 0.0,
                infeasible_iteration_ci_low=inf_ci[0],
                infeasible_iteration_ci_high=inf_ci[1],
                collisions=len(coll),
                previewed_collisions=sum(r.fallback_at_end for r in coll),
                collision_rate=len(coll) / n,
                collision_ci_low=coll_ci[0],
                collision_ci_high=coll_ci[1],
                failures=fails,
                failure_rate=fails / n,
                failure_ci_low=fail_ci[0],
                failure_ci_high=fail_ci[1],
                completed=sum(r.outcome == "completed" for r in runs),
                plan_violation_runs=sum(r.n_violating_plans > 0 for r in runs),
                plan_violation_rate=sum(r.n_violating_plans > 0 for r in runs) / n,
                footprint_overlap_runs=overlaps,
                footprint_overlap_rate=overlaps / n,
                footprint_overlap_ci_low=overlap_ci[0],
                footprint_overlap_ci_high=overlap_ci[1],
                max_footprint_overlap_m=max(r.max_footprint_overlap_m for r in runs),
            )
        )
    return out


def json_summary(groups: Iterable[GroupSummary]) -> list[dict[str, Any]]:
    """The ``--json`` form: the Fig. 5 rates and their intervals per group."""
    return [
        {
            "method": g.method,
            "dtheta_deg": g.dtheta_deg,
            "iterations": g.iterations,
            "navigation": g.navigation,
            "n": g.n,
            "infeasible_iteration_rate": g.infeasible_iteration_rate,
            "collision_rate": g.collision_rate,
            "failure_rate": g.failure_rate,
            "footprint_overlap_rate": g.footprint_overlap_rate,
            "infeasible_iteration_ci": [
                g.infeasible_iteration_ci_low,
                g.infeasible_iteration_ci_high,
            ],
            "collision_ci": [g.collision_ci_low, g.collision_ci_high],
            "failure_ci": [g.failure_ci_low, g.failure_ci_high],
            "footprint_overlap_ci": [g.footprint_overlap_ci_low, g.footprint_overlap_ci_high],
        }
        for g in groups
    ]
