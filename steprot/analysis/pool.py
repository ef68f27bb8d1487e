"""Several ``steprot walk --crowd all --json`` outputs pooled into one row of the crowd tables.

Save each seed's output, then pool them (``steprot pool``)::

    for s in 701 702 703 704; do steprot walk --crowd all --seed $s --json > walk_$s.json; done
    steprot pool walk_70*.json --totals

:func:`crowd_summary` is also the ``summary`` of one batch's output.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from steprot.analysis.inputs import read_batch


def load_runs(paths: Sequence[str | Path]) -> list[dict[str, Any]]:
    """The ``runs`` of each batch output, concatenated.

    Raises:
        InputError: A file is missing, is not JSON, is not a batch output (no ``runs``), or
            has a walk without one of :data:`~steprot.analysis.inputs.RUN_KEYS`.
    """
    return [run for path in paths for run in read_batch(path)]


def _median(values: Iterable[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return statistics.median(finite) if finite else math.nan


def crowd_summary(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """What a batch of walks adds up to (the ``summary`` of ``walk --crowd all --json``).

    Keys: ``runs``, ``passed``, ``falls`` (walks that fell), ``foot_crossings`` (crossing
    events over all walks) and ``walks_with_crossings``, ``collision_free_share`` (walks with
    no pedestrian within ``D``), ``median_infeasible_share`` (infeasible QPs over QPs, the
    median walk), ``median_distance_m`` (CoM start to end), ``median_max_abs_yaw_deg``
    (rotation used), ``worst_step_position_error_m``, ``worst_step_yaw_error_deg``,
    ``median_stops``, ``median_standing_s``, ``median_cpu_realtime_factor``,
    ``infeasible_causes`` (each constraint family's infeasible QPs, summed) and
    ``relaxed_plans`` (MPC steps that executed a fallback's relaxed plan, summed),
    ``plans_without_pedestrians`` (those of them that kept no distance from the crowd) and
    ``stumble_steps`` (MPC steps that started from a stumble, summed).
    """
    n = len(runs)
    causes: dict[str, int] = {}
    for r in runs:
        for name, count in r.get("infeasible_causes", {}).items():
            causes[name] = causes.get(name, 0) + count
    return {
        "runs": n,
        "passed": sum(bool(r["passed"]) for r in runs),
        "falls": sum(bool(r["fell"]) for r in runs),
        "foot_crossings": sum(int(r["foot_crossings"]) for r in runs),
        "walks_with_crossings": sum(int(r["foot_crossings"]) > 0 for r in runs),
        "collision_free_share": (
            sum(int(r["pedestrian_collisions"]) == 0 for r in runs) / n if n else math.nan
        ),
        "median_infeasible_share": _median(
            r["infeasible_qps"] / r["qps"] if r["qps"] else 0.0 for r in runs
        ),
        "median_distance_m": _median(r["distance_m"] for r in runs),
        "median_max_abs_yaw_deg": _median(r["max_abs_yaw_deg"] for r in runs),
        "worst_step_position_error_m": max(
            (r["max_step_position_error_m"] for r in runs), default=0.0
        ),
        "worst_step_yaw_error_deg": max((r["max_step_yaw_error_deg"] for r in runs), default=0.0),
        "median_stops": _median(r["stops"] for r in runs),
        "median_standing_s": _median(r["standing_s"] for r in runs),
        "median_cpu_realtime_factor": _median(r["cpu_realtime_factor"] for r in runs),
        "infeasible_causes": dict(sorted(causes.items(), key=lambda kv: -kv[1])),
        "relaxed_plans": sum(int(r["relaxed_plans"]) for r in runs),
        # Saved outputs from before the last resort have no such key (inputs.OPTIONAL_RUN_KEYS).
        "plans_without_pedestrians": sum(int(r.get("plans_without_pedestrians", 0)) for r in runs),
        "stumble_steps": sum(int(r.get("stumble_steps", 0)) for r in runs),
        # The social-navigation figures (outputs from before them: counted as none).
        **_social_summary(runs),
    }


def _social_summary(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """CrowdNav's rates and the medians of the social-navigation figures."""
    n = len(runs)

    def rate(key: str) -> float:
        return sum(bool(r.get(key, False)) for r in runs) / n if n else math.nan

    def median_of(key: str) -> float:
        return _median(float(r[key]) for r in runs if r.get(key) is not None)

    return {
        "success_rate": rate("success"),
        "contact_rate": rate("contact"),
        "timeout_rate": rate("timeout"),
        "fall_rate": rate("fell"),
        "median_time_to_goal_s": median_of("time_to_goal_s"),
        "median_path_length_ratio": median_of("path_length_ratio"),
        "median_personal_space_s": median_of("personal_space_s"),
        "median_prediction_error_m": median_of("prediction_error_median_m"),
        "median_pedestrian_detour_m": median_of("pedestrian_detour_m"),
    }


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


def landings(runs: Sequence[dict[str, Any]]) -> dict[str, float] | None:
    """The median and worst landing of the walks that did not fall (``None``: all fell).

    Keys: ``median_position_error_mm``, ``median_yaw_error_deg``, ``worst_position_error_mm``,
    ``worst_yaw_error_deg`` (each walk counted by its worst landed step).
    """
    standing = [r for r in runs if not r["fell"]]
    if not standing:
        return None
    return {
        "median_position_error_mm": 1e3
        * statistics.median(r["max_step_position_error_m"] for r in standing),
        "median_yaw_error_deg": statistics.median(r["max_step_yaw_error_deg"] for r in standing),
        "worst_position_error_mm": 1e3 * max(r["max_step_position_error_m"] for r in standing),
        "worst_yaw_error_deg": max(r["max_step_yaw_error_deg"] for r in standing),
    }


def binomial_interval(count: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper–Pearson) interval of a proportion ``count / n``.

    The bounds are where the binomial tail beyond ``count`` holds ``(1 - level) / 2``:
    conservative, and right at counts of 0 or ``n``, where a normal approximation is not
    (3 falls in 325 walks: 0.19–2.67 %).

    Raises:
        ValueError: ``n`` is not positive, ``count`` is outside ``0..n`` or ``level`` is
            outside (0, 1).
    """
    if n < 1 or not 0 <= count <= n:
        raise ValueError(f"a proportion needs 0 <= count <= n and n >= 1, got {count}/{n}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    tail = (1.0 - level) / 2.0
    low = 0.0 if count == 0 else _solve(lambda p: _upper_tail(count, n, p) - tail)
    high = 1.0 if count == n else _solve(lambda p: tail - _lower_tail(count, n, p))
    return low, high


def _lower_tail(count: int, n: int, p: float) -> float:
    """P(X <= count) for X ~ Binomial(n, p), its terms in logarithms (n of thousands)."""
    if count < 0:
        return 0.0
    if p <= 0.0 or p >= 1.0:
        return 1.0 if p <= 0.0 or count >= n else 0.0
    log_p, log_q = math.log(p), math.log1p(-p)
    log_n = math.lgamma(n + 1)
    return sum(
        math.exp(log_n - math.lgamma(k + 1) - math.lgamma(n - k + 1) + k * log_p + (n - k) * log_q)
        for k in range(count + 1)
    )


def _upper_tail(count: int, n: int, p: float) -> float:
    """P(X >= count) for X ~ Binomial(n, p)."""
    return 1.0 - _lower_tail(count - 1, n, p)


def _solve(f: Callable[[float], float]) -> float:
    """The root in [0, 1] of ``f``, increasing, by bisection to 1e-10."""
    lo, hi = 0.0, 1.0
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


RATES = (
    "passed",
    "falls",
    "collision_free",
    "beyond_tolerance",
    "walks_with_crossings",
    "success",
    "contact",
)
"""The walk counts :func:`rates` gives a share and interval for."""


def rates(runs: Sequence[dict[str, Any]], level: float = 0.95) -> dict[str, dict[str, float]]:
    """Each of :data:`RATES` as ``{count, n, share, low, high}`` (exact 95 % interval).

    ``beyond_tolerance`` is counted over the completed walks that did not fall (its ``n``),
    the rest over every walk. A rate whose ``n`` is 0 is left out.
    """
    s = crowd_summary(runs)
    completed = [r for r in runs if r["outcome"] == "completed" and not r["fell"]]
    counts = {
        "passed": (s["passed"], len(runs)),
        "falls": (s["falls"], len(runs)),
        "collision_free": (
            sum(int(r["pedestrian_collisions"]) == 0 for r in runs),
            len(runs),
        ),
        "beyond_tolerance": (sum(beyond_tolerance(r) for r in completed), len(completed)),
        "walks_with_crossings": (s["walks_with_crossings"], len(runs)),
        "success": (sum(bool(r.get("success", False)) for r in runs), len(runs)),
        "contact": (sum(bool(r.get("contact", False)) for r in runs), len(runs)),
    }
    out: dict[str, dict[str, float]] = {}
    for name, (count, n) in counts.items():
        if n == 0:
            continue
        low, high = binomial_interval(count, n, level)
        out[name] = {"count": count, "n": n, "share": count / n, "low": low, "high": high}
    return out


def intervals(runs: Sequence[dict[str, Any]]) -> str:
    """:func:`rates` in words, as ``falls 3/325 = 0.9 % (95 % interval 0.2–2.7 %)``."""
    return "; ".join(
        f"{name.replace('_', ' ')} {r['count']}/{r['n']} = {100 * r['share']:.1f} % "
        f"(95 % interval {100 * r['low']:.1f}–{100 * r['high']:.1f} %)"
        for name, r in rates(runs).items()
    )


def pooled_row(label: str, runs: Sequence[dict[str, Any]]) -> str:
    """The markdown row of the crowd tables for ``runs``.

    Cells: walks passed, falls, walks with crossings, completed walks with a landed step
    beyond tolerance, collision-free share, median infeasible QP share, median distance [m],
    median largest |yaw| [deg], the median and worst landing of the walks that did not fall,
    and the median CPU real-time factor.
    """
    s = crowd_summary(runs)
    landed = landings(runs)
    if landed is None:
        landing = worst = "–"
    else:
        landing = (
            f"{landed['median_position_error_mm']:.1f} mm / {landed['median_yaw_error_deg']:.2f}°"
        )
        worst = f"{landed['worst_position_error_mm']:.1f} mm / {landed['worst_yaw_error_deg']:.2f}°"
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


def fallback_counts(runs: Sequence[dict[str, Any]]) -> dict[str, float]:
    """The fallback table's counts over ``runs``.

    Keys: ``stops`` (on both feet), ``standing_s``, ``relaxed_plans`` (MPC steps on a relaxed
    plan), ``plans_without_pedestrians`` (on the last resort's plan), ``pedestrian_collisions``,
    ``walks_within_0_5_m`` (walks in which a pedestrian came within 0.5 m) and
    ``stumble_steps`` (MPC steps that started from a stumble).
    """
    s = crowd_summary(runs)
    return {
        "stops": sum(int(r["stops"]) for r in runs),
        "standing_s": sum(float(r["standing_s"]) for r in runs),
        "relaxed_plans": s["relaxed_plans"],
        "plans_without_pedestrians": s["plans_without_pedestrians"],
        "pedestrian_collisions": sum(int(r["pedestrian_collisions"]) for r in runs),
        "walks_within_0_5_m": sum(float(r["min_pedestrian_distance_m"]) < 0.5 for r in runs),
        "stumble_steps": s["stumble_steps"],
    }


def totals(runs: Sequence[dict[str, Any]]) -> str:
    """The fallback table's counts over ``runs``, in words."""
    c = fallback_counts(runs)
    return (
        f"{c['stops']} stops on both feet ({c['standing_s']:.1f} s standing), "
        f"{c['relaxed_plans']} MPC steps on a relaxed plan ({c['plans_without_pedestrians']} "
        f"without pedestrians), {c['pedestrian_collisions']} pedestrian collisions, a "
        f"pedestrian within 0.5 m in {c['walks_within_0_5_m']} walks, "
        f"{c['stumble_steps']} MPC steps from a stumble"
    )
