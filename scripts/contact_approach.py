"""How a logged walk's closest approach to a pedestrian came about (what binds shallow contacts).

For each walk log (``steprot walk SCENE --seed S --crowd N --log RUN.npz``) it finds the MPC
tick at which the CoM came closest to a pedestrian and prints, one row per log:

- ``gap``: that distance minus the bodies' touching distance (``--touching``, Talos's 0.6 m
  disc plus a 0.3 m pedestrian) [m];
- ``fallback``: whether the plan executed into it was a relaxed one (the fallback's or the last
  resort's) and ``alone`` whether it was the plan without pedestrians;
- ``approach``: the pedestrian's speed towards the CoM over the period 0.3 s before [m/s], and
  ``stopped``: whether it had stopped approaching (≤ 0.05 m/s) over the last period;
- ``plan_min``: the least distance from the pedestrian that the plan made 0.3 s before allowed
  over its samples 1–5, the pedestrian predicted at its logged velocity [m];
- ``com_toward``: the CoM's velocity towards the pedestrian over the last period [m/s], and
  ``ref_away``: whether the navigator's reference then pointed away from it;
- ``plan_next``: the distance from the pedestrian of the last plan's first sample [m], and
  ``tracking``: how far the CoM ended from that sample [m].

A crowd's positions are logged at each MPC tick and walked at a constant velocity within a
period, so the difference of two ticks is the velocity the controller was given::

    steprot walk circle_crossing --seed 7301 --crowd 12 --log c.npz
    python scripts/contact_approach.py c.npz

docs/crowds.md ("What limits the ORCA rows") and docs/decisions.md quote it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping

import numpy as np

_LOOK_BACK = 3  # MPC ticks (0.3 s)
_SAMPLES = 5  # plan samples 1..5


def approach(log: Mapping[str, np.ndarray], touching: float) -> dict[str, float]:
    """The closest approach of one walk log, its arrays by name (module docstring)."""
    t, mpc_t = log["t"], log["mpc_t"]
    com = log["com"][np.clip(np.searchsorted(t, mpc_t), 0, len(t) - 1), :2]  # at each tick
    peds, plans = log["pedestrians"], log["mpc_com"]  # (T, K, 2), (T, N + 1, 2)
    period = float(np.diff(mpc_t).mean())
    dist = np.linalg.norm(peds - com[:, None, :], axis=2)
    k = int(np.argmin(dist.min(axis=1)))
    j = int(np.argmin(dist[k]))
    if k < _LOOK_BACK + 1:
        raise ValueError(f"the closest approach is at t = {mpc_t[k]:.1f} s, too early to look back")
    last, early = k - 1, k - _LOOK_BACK
    toward = (peds[last, j] - com[last]) / np.linalg.norm(peds[last, j] - com[last])

    def velocity(i: int) -> np.ndarray:
        return (peds[i + 1, j] - peds[i, j]) / period

    predicted = peds[early, j] + period * np.arange(plans.shape[1])[:, None] * velocity(early)
    return {
        "gap": float(dist[k, j] - touching),
        "fallback": float(bool(log["mpc_relaxed"][last])),
        "alone": float(bool(log["mpc_without_pedestrians"][last])),
        "approach": float(-velocity(early) @ toward),
        "stopped": float(-velocity(last) @ toward <= 0.05),
        "plan_min": float(np.linalg.norm(plans[early] - predicted, axis=1)[1 : _SAMPLES + 1].min()),
        "com_toward": float((com[k] - com[last]) / period @ toward),
        "ref_away": float(log["mpc_reference"][last] @ toward < 0.0),
        "plan_next": float(np.linalg.norm(plans[last][1] - peds[k, j])),
        "tracking": float(np.linalg.norm(com[k] - plans[last][1])),
    }


def main(argv: list[str] | None = None) -> int:
    """Print one row per log, then the ranges and counts over them."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", nargs="+", help="walk logs (steprot walk ... --log RUN.npz)")
    parser.add_argument(
        "--touching", type=float, default=0.9, help="the bodies' touching distance [m]"
    )
    args = parser.parse_args(argv)
    rows = []
    for path in args.logs:
        with np.load(path, allow_pickle=True) as log:
            rows.append(approach(log, args.touching))
        r = rows[-1]
        print(
            f"{path}: gap {r['gap'] * 1e3:+.0f} mm, fallback {r['fallback']:.0f}, alone "
            f"{r['alone']:.0f}, approach {r['approach']:+.2f} m/s, stopped {r['stopped']:.0f}, "
            f"plan_min {r['plan_min']:.3f} m, com_toward {r['com_toward']:+.2f} m/s, ref_away "
            f"{r['ref_away']:.0f}, plan_next {r['plan_next']:.3f} m, tracking "
            f"{r['tracking'] * 1e3:.0f} mm"
        )
    if len(rows) > 1:
        col = {key: np.array([r[key] for r in rows]) for key in rows[0]}
        n = len(rows)
        print(
            f"{n} logs: fallback {col['fallback'].sum():.0f}, alone {col['alone'].sum():.0f}, "
            f"approach {col['approach'].min():.2f}–{col['approach'].max():.2f} m/s, stopped "
            f"{col['stopped'].sum():.0f}, plan_min {col['plan_min'].min():.3f}–"
            f"{col['plan_min'].max():.3f} m, com_toward > 0 in {(col['com_toward'] > 0).sum()} "
            f"(up to {col['com_toward'].max():.2f} m/s), ref_away {col['ref_away'].sum():.0f}, "
            f"plan_next {col['plan_next'].min():.3f}–{col['plan_next'].max():.3f} m, tracking "
            f"{col['tracking'].min() * 1e3:.0f}–{col['tracking'].max() * 1e3:.0f} mm (median "
            f"{np.median(col['tracking']) * 1e3:.0f})"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
