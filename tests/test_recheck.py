"""Every label of a small campaign re-derived from its saved runs alone, with this file's own
geometry (nothing of steprot's but the file reader): outcome, event time, footprint overlaps."""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from steprot.campaign import Trajectory, run_campaign
from steprot.scenario import Grid, load_scenario


def _local(point: np.ndarray, centre: np.ndarray, yaw: float) -> tuple[float, float]:
    c, s = math.cos(yaw), math.sin(yaw)
    d = point - centre
    return c * d[0] + s * d[1], -s * d[0] + c * d[1]


def _corners(x: float, y: float, yaw: float, length: float, width: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[length, width], [-length, width], [-length, -width], [length, -width]]) / 2
    return np.array([x, y]) + local @ np.array([[c, s], [-s, c]])


def _depth(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest penetration of two convex quadrilaterals over their edge normals (0: apart)."""
    depth = math.inf
    for poly in (a, b):
        for k in range(4):
            edge = poly[(k + 1) % 4] - poly[k]
            n = np.array([edge[1], -edge[0]]) / math.hypot(*edge)
            pa, pb = a @ n, b @ n
            depth = min(depth, min(pa.max(), pb.max()) - max(pa.min(), pb.min()))
    return max(0.0, depth)


def relabel(t: Trajectory) -> tuple[str, float, int]:
    """(outcome, time of the event or the end, footprint overlaps) from the arrays alone."""
    tol = float(t["violation_tolerance"])
    (foot_l, foot_w), (big_l, big_w) = t["foot_size"], t["stride_size"]
    steps, support, times = t["footsteps"], t["support"], t["times"]
    dist = np.linalg.norm(t["pedestrians"] - t["com"][:, None, :], axis=2)
    for k in range(1, len(times)):
        x, y, yaw, side, _ = steps[support[k]]
        px, py = _local(t["cop"][k], np.array([x, y]), yaw)
        cx, cy = _local(t["com"][k], np.array([x, y]), yaw)
        violations = [abs(px) - foot_l / 2, abs(py) - foot_w / 2]
        if not t["resting"][k]:  # a resting sample: the CoP on the capture point, (15) only
            inward = -side * cy
            violations += [abs(cx) - big_l / 2, -inward, inward - big_w]
        if support[k] != support[k - 1]:  # a landing: leg crossing (2)
            x0, y0, yaw0, side0, _ = steps[support[k - 1]]
            lateral = _local(np.array([x, y]), np.array([x0, y0]), yaw0)[1]
            violations.append(float(t["foot_separation"]) + side0 * lateral)
        if max(violations) > tol:
            return "failure", float(times[k]), _overlaps(t)
        if dist.shape[1] and dist[k].min() < float(t["safety_distance"]) - tol:
            return "collision", float(times[k]), _overlaps(t)
    return "completed", float(times[-1]), _overlaps(t)


def _overlaps(t: Trajectory) -> int:
    (foot_l, foot_w), tol = t["foot_size"], float(t["violation_tolerance"])
    quads = [_corners(x, y, yaw, foot_l, foot_w) for x, y, yaw, _, _ in t["footsteps"]]
    return sum(_depth(a, b) > tol for a, b in zip(quads, quads[1:], strict=False))


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """3 crowds × Δθ {15, 45}° × I 1 × both methods, saved (scenario B, 12 s)."""
    scenario = dataclasses.replace(
        load_scenario("scenario_b"),
        duration=12.0,
        crowd_count=3,
        grid=Grid(("safe", "sqp"), (15.0, 45.0), (1,)),
    )
    out = tmp_path_factory.mktemp("recheck")
    run_campaign(scenario, out, workers=1, save_runs=True)
    return out


def test_every_label_follows_from_the_saved_runs(campaign: Path) -> None:
    with (campaign / "runs.csv").open() as f:
        rows = {
            (int(r["crowd_id"]), r["method"], float(r["dtheta_deg"])): r for r in csv.DictReader(f)
        }
    seen = {"failure": 0, "overlap": 0}
    for path in sorted((campaign / "trajectories").glob("*.npz")):
        t = Trajectory.load(path)
        outcome, end, overlaps = relabel(t)
        method, dtheta = str(t["method"]), math.degrees(float(t["dtheta"]))
        crowd = int(path.stem.split("crowd")[1][:2])
        row = rows[(crowd, method, round(dtheta, 6))]
        assert outcome == row["outcome"] == str(t["outcome"]), path.name
        assert end == pytest.approx(float(row["end_time_s"]))
        assert overlaps == int(row["footprint_overlaps"]) == int(t["footprint_overlaps"])
        assert (
            t["plan_offset"].shape == t["resting"].shape == t["fallback"].shape == t["times"].shape
        )
        assert np.all(t["fallback"][t["resting"]])  # resting only on an older plan
        lo, hi = t["step_intervals"].T
        yaws = t["footsteps"][:, 2]
        assert np.all((lo - 1e-9 <= yaws) & (yaws <= hi + 1e-9))  # each yaw in its interval
        seen["failure"] += outcome == "failure"
        seen["overlap"] += overlaps > 0
        if method == "safe":
            assert outcome != "failure" and overlaps == 0  # the paper's claim, and feet apart
    assert seen["failure"] > 0 and seen["overlap"] > 0  # the checks have something to find
